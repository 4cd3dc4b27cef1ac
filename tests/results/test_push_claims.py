"""scenarios/push_recovery.yaml's claims (README "Pushes") on full runs on both robots.

Each threshold is written next to the value measured when it was set (issue 17). The claims are
expectations from Table I's coupling, not the paper's words; where the simulation does not show one
it is asserted as the simulation shows it, and `hwbc compare` reports it NOT held.
"""

from __future__ import annotations

import pytest
from claim_runs import ROOT, run_folder, value

from hwbc_cli.results.compare import compare

pytestmark = pytest.mark.slow
OTHERS = {"int_over_com": ("hro", "com_over_int"), "com_over_int": ("hro", "int_over_com")}


@pytest.fixture(scope="module", params=["toro", "talos"])
def pushed(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"push-{request.param}")
    records, summary = run_folder([ROOT / "scenarios" / "push_recovery.yaml"], out, robot=request.param)
    _, _, verdicts = compare(out)
    return request.param, records, summary, verdicts


def ratio(s, subject: str, quantity: str, stat: str) -> float:
    v = lambda x: value(s, "push_recovery", x, quantity, stat)  # noqa: E731
    return v(subject) / min(v(x) for x in OTHERS[subject])


def test_every_variant_recovers(pushed):
    _, records, s, _ = pushed
    assert [(r.variant, r.status) for r in records] == [
        (v, "ok") for v in ("int_over_com", "com_over_int", "hro")
    ]
    for v in ("int_over_com", "com_over_int", "hro"):
        assert value(s, "push_recovery", v, "com_recovery_time", "peak") < 3.0  # measured 1.3 .. 2.3 s
        assert value(s, "push_recovery", v, "cop_excursion", "peak") < 0.85  # measured 0.45 .. 0.71


def test_int_over_com_keeps_the_hands_still(pushed):
    """Measured 0.487 (TORO, held; 0.505, NOT held, before issue 37's arm damping floor) and 0.342
    (Talos, held; 0.376 before)."""
    robot, _, s, _ = pushed
    assert ratio(s, "int_over_com", "hand_r_pos_err", "peak") < {"toro": 0.6, "talos": 0.5}[robot]


def test_com_over_int_recovers_the_com_fastest_but_not_with_a_smaller_peak(pushed):
    """The recovery time is CoM-over-Int's (0.890 TORO, 0.583 Talos); the peak CoM error is the
    push's, the same for all three within 1.5 % (0.987 TORO, 0.986 Talos: both held since issue 37;
    before it 0.995 and 1.003, NOT held on Talos: a coin toss)."""
    _, _, s, _ = pushed
    assert ratio(s, "com_over_int", "com_recovery_time", "peak") < 0.95
    assert 0.97 < ratio(s, "com_over_int", "com_pos_err", "peak") < 1.03


def test_hro_like_int_over_com_in_the_com(pushed):
    """Same task order: HRO's CoM error rms within 2 % of Int-over-CoM's (1.004 TORO, 1.016 Talos)."""
    _, _, s, _ = pushed
    r = value(s, "push_recovery", "hro", "com_pos_err", "rms") / value(
        s, "push_recovery", "int_over_com", "com_pos_err", "rms"
    )
    assert 0.9 < r < 1.1


def test_the_verdicts_as_measured(pushed):
    robot, _, _, verdicts = pushed
    expected = {
        "toro": ["held", "held", "held", "held"],  # before issue 37: the hands' claim NOT held (0.505)
        "talos": ["held", "held", "held", "held"],  # before issue 37: the CoM peak's NOT held (1.003)
    }[robot]
    assert [vd.label for vd in verdicts] == expected
