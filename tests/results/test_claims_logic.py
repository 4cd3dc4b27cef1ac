"""claims.evaluate on synthetic summaries with known ratios."""

from __future__ import annotations

import math

import pandas as pd

from hwbc_cli.results.claims import CLAIMS, evaluate


def _summary(values: dict[str, float], scenario: str, quantity: str, stat: str) -> pd.DataFrame:
    rows = [{"scenario": scenario, "variant": v, "quantity": quantity, "unit": "m",
             "peak": x, "rms": x, "steady_state": x} for v, x in values.items()]  # fmt: skip
    return pd.DataFrame(rows)


def test_ratio_is_largest_subject_over_smallest_other_and_bounds_decide():
    claim = CLAIMS[0]  # com_step: int_over_com vs min(hro, com_over_int), holds if <= 0.5
    s = _summary(
        {"int_over_com": 1.0, "hro": 4.0, "com_over_int": 5.0}, claim.scenario, claim.quantity, claim.stat
    )
    verdict = evaluate(claim, s)
    assert verdict.ratio == 0.25 and verdict.held
    s = _summary(
        {"int_over_com": 3.0, "hro": 4.0, "com_over_int": 5.0}, claim.scenario, claim.quantity, claim.stat
    )
    assert evaluate(claim, s).held is False and evaluate(claim, s).ratio == 0.75


def test_a_missing_variant_is_not_run_not_a_verdict():
    claim = CLAIMS[0]
    s = _summary({"int_over_com": 1.0, "hro": 4.0}, claim.scenario, claim.quantity, claim.stat)
    verdict = evaluate(claim, s)
    assert verdict.held is None and math.isnan(verdict.ratio) and verdict.label == "not run"


def test_about_equal_for_all_uses_max_over_min():
    claim = next(c for c in CLAIMS if c.scenario == "hand_trajectory" and c.quantity == "com_rot_err")
    s = _summary(
        {"int_over_com": 3.0, "hro": 2.9, "com_over_int": 1.5}, claim.scenario, claim.quantity, claim.stat
    )
    verdict = evaluate(claim, s)
    assert verdict.ratio == 2.0 and verdict.held is False
