"""claims.evaluate on synthetic summaries with known ratios and run statuses."""

from __future__ import annotations

import math

import pandas as pd

from hwbc_cli.experiment.scenario import Claim
from hwbc_cli.results.claims import evaluate

# com_step's first claim: int_over_com vs min(hro, com_over_int), holds if <= 0.5
CLAIM = Claim("Int-over-CoM significantly smaller", "hand_r_pos_err", "peak", ("int_over_com",), ("hro", "com_over_int"), 0.0, 0.5)  # fmt: skip
EQUAL = Claim("about equal for all three", "com_rot_err", "rms", ("hro", "int_over_com", "com_over_int"),
              ("hro", "int_over_com", "com_over_int"), 0.0, 1.5)  # fmt: skip


def _summary(values, quantity, status=None, limits=None) -> pd.DataFrame:  # type: ignore[no-untyped-def]
    rows = [{"scenario": "s", "variant": v, "quantity": quantity, "unit": "m", "peak": x, "rms": x,
             "steady_state": x, "status": (status or {}).get(v, "ok"), "joint_limits": (limits or {}).get(v, "")}
            for v, x in values.items()]  # fmt: skip
    return pd.DataFrame(rows)


def test_ratio_is_largest_subject_over_smallest_other_and_bounds_decide():
    s = _summary({"int_over_com": 1.0, "hro": 4.0, "com_over_int": 5.0}, CLAIM.quantity)
    verdict = evaluate("s", CLAIM, s)
    assert verdict.ratio == 0.25 and verdict.held and verdict.label == "held"
    s = _summary({"int_over_com": 3.0, "hro": 4.0, "com_over_int": 5.0}, CLAIM.quantity)
    assert evaluate("s", CLAIM, s).held is False and evaluate("s", CLAIM, s).ratio == 0.75


def test_a_missing_variant_is_not_run_not_a_verdict():
    s = _summary({"int_over_com": 1.0, "hro": 4.0}, CLAIM.quantity)
    verdict = evaluate("s", CLAIM, s)
    assert verdict.held is None and math.isnan(verdict.ratio) and verdict.label == "not run"


def test_about_equal_for_all_uses_max_over_min():
    s = _summary({"int_over_com": 3.0, "hro": 2.9, "com_over_int": 1.5}, EQUAL.quantity)
    verdict = evaluate("s", EQUAL, s)
    assert verdict.ratio == 2.0 and verdict.held is False


def test_a_claim_on_a_fallen_run_is_invalid_never_held():
    """Two of three runs fell: the ratio would say `held` (the fallen runs' errors are large), but a
    fallen run says nothing about accuracy."""
    values = {"int_over_com": 1.0, "hro": 40.0, "com_over_int": 50.0}
    s = _summary(values, CLAIM.quantity, status={"hro": "fell", "com_over_int": "fell"})
    verdict = evaluate("s", CLAIM, s)
    assert verdict.held is None and verdict.label == "invalid (hro fell, com_over_int fell)"
    s = _summary(values, CLAIM.quantity, limits={"int_over_com": "r_knee_y+l_knee_y"})
    assert evaluate("s", CLAIM, s).label == "invalid (int_over_com at joint limit r_knee_y+l_knee_y)"
    s = _summary(values, CLAIM.quantity, status={"com_over_int": "error"})
    assert evaluate("s", CLAIM, s).label.startswith("invalid")
    other = Claim(
        "x", CLAIM.quantity, "peak", ("int_over_com",), ("hro",), 0.0, 0.5
    )  # com_over_int not involved
    assert (
        evaluate("s", other, _summary(values, CLAIM.quantity, status={"com_over_int": "fell"})).held is True
    )
