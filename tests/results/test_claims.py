"""The paper's claims (DESIGN.md §2) on full-length runs of the five paper scenarios.

Each threshold is written next to the value measured when it was set (2026-12-13, this repo's
results/). Ratios keep a safety margin of roughly 2x from the measurement where the claim allows it;
a claim the simulation does not show is asserted as the simulation shows it, with the reason
(README, "Deviations from the paper").
"""

from __future__ import annotations

import pytest
from claim_runs import PAPER_FILES, ROOT, assert_reproduces, run_folder, value

pytestmark = pytest.mark.slow

VARIANTS = ("int_over_com", "com_over_int", "hro")


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    records, summary = run_folder(PAPER_FILES, tmp_path_factory.mktemp("paper"))
    return records, summary


def v(summary, scenario, variant, quantity, stat):
    return value(summary, scenario, variant, quantity, stat)


def test_no_paper_run_falls(paper):
    records, _ = paper
    assert len(records) == 15
    assert [(r.scenario, r.variant, r.status) for r in records if r.status != "ok"] == []


def test_com_step_int_over_com_protects_the_hand(paper):
    """Fig. 3: Int-over-CoM's hand errors are significantly smaller than HRO's and CoM-over-Int's."""
    _, s = paper
    # measured 0.133, 0.0686 (before issue 37, λ = 0.01: 0.176, 0.246)
    for q, k_max in (("hand_r_pos_err", 0.3), ("hand_r_rot_err", 0.4)):
        ioc = v(s, "com_step", "int_over_com", q, "peak")
        others = min(v(s, "com_step", x, q, "peak") for x in ("hro", "com_over_int"))
        assert ioc / others < k_max, q
    assert v(s, "com_step", "int_over_com", "hand_r_pos_err", "peak") < 2.5e-3  # measured 0.935e-3 m
    assert v(s, "com_step", "hro", "hand_r_pos_err", "peak") < 1.5e-2  # measured 7.0e-3 m


def test_com_step_com_over_int_a_bit_worse_than_hro(paper):
    """Fig. 3: CoM-over-Int is worse than HRO, but comparable."""
    _, s = paper
    ratio = v(s, "com_step", "com_over_int", "hand_r_pos_err", "peak") / v(
        s, "com_step", "hro", "hand_r_pos_err", "peak"
    )
    assert 1.0 < ratio < 1.5  # measured 1.07


def test_com_rotation_com_over_int_worst_and_int_over_com_like_hro(paper):
    """Fig. 4 (experiment, here with joint friction on the plant): Int-over-CoM ≈ HRO, both better than CoM-over-Int."""
    _, s = paper
    coi = v(s, "com_rotation", "com_over_int", "hand_r_pos_err", "rms")
    ioc = v(s, "com_rotation", "int_over_com", "hand_r_pos_err", "rms")
    hro = v(s, "com_rotation", "hro", "hand_r_pos_err", "rms")
    assert max(ioc, hro) / coi < 0.9  # measured 0.751
    assert 0.8 < ioc / hro < 1.25  # measured 1.02


def test_hand_step_com_over_int_protects_the_com(paper):
    """Fig. 5: CoM-over-Int shows a significantly smaller CoM error than the other two."""
    _, s = paper
    coi = v(s, "hand_step", "com_over_int", "com_pos_err", "peak")
    others = min(v(s, "hand_step", x, "com_pos_err", "peak") for x in ("hro", "int_over_com"))
    assert coi / others < 0.05  # measured 0.0087
    assert others < 0.02  # measured 6.4e-3 m


def test_hand_trajectory_com_over_int_best_in_com_position(paper):
    """Fig. 6: CoM-over-Int performs best regarding the CoM position error. With 5 N·m of Coulomb
    friction on the plant the difference shrinks (viscous damping only: ratio 0.23)."""
    _, s = paper
    coi = v(s, "hand_trajectory", "com_over_int", "com_pos_err", "rms")
    others = min(v(s, "hand_trajectory", x, "com_pos_err", "rms") for x in ("hro", "int_over_com"))
    assert coi / others < 0.95  # measured 0.913 (0.865 before issue 37)


def test_hand_trajectory_orientation_about_equal_with_joint_friction(paper):
    """Fig. 6 claims about equal CoM-frame orientation errors for all three, explained by joint
    friction dominating the hands' inertial effect on the torso. With 5 N·m of Coulomb friction on
    every plant joint that is what the simulation shows (max/min 1.18); with viscous damping only
    CoM-over-Int had half the others' error (2.0, README "Deviations from the paper")."""
    _, s = paper
    errs = [v(s, "hand_trajectory", x, "com_rot_err", "rms") for x in VARIANTS]
    assert max(errs) / min(errs) < 1.4  # measured 1.16
    assert min(errs) == v(s, "hand_trajectory", "com_over_int", "com_rot_err", "rms")  # still the best


def test_hand_loads_only_com_over_int_has_a_steady_state_error(paper):
    """Fig. 7: HRO and Int-over-CoM have negligible steady-state CoM error, CoM-over-Int a large one.
    Coulomb friction (5 N·m) leaves HRO and Int-over-CoM a stiction error of ~5 mm (viscous damping
    only: 3e-7 m), still a seventh of CoM-over-Int's."""
    _, s = paper
    coi = v(s, "hand_loads", "com_over_int", "com_pos_err", "steady_state")
    worst = max(v(s, "hand_loads", x, "com_pos_err", "steady_state") for x in ("hro", "int_over_com"))
    assert worst / coi < 0.2  # measured 0.147
    assert worst < 8e-3  # measured 5.1e-3 m
    assert 0.02 < coi < 0.09  # measured 0.035 m
    assert v(s, "hand_loads", "com_over_int", "com_rot_err", "steady_state") > 0.005  # measured 0.0107 rad


def test_fresh_run_reproduces_the_committed_results(paper):
    """Drift guard: regenerating results/ is a deliberate act (make reproduce-figures, reviewed, committed)."""
    _, fresh = paper
    assert_reproduces(ROOT / "results", fresh)
