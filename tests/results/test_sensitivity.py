"""The robust orderings do not hinge on one amplitude or axis: one variation per claim family
(tests/scenarios/), asserted with thresholds set from the values measured on 2026-12-13 (in comments)."""

from __future__ import annotations

import pytest
from claim_runs import ROOT, run_folder, value

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def sens_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sens")
    records, summary = run_folder(ROOT / "tests" / "scenarios", out)
    assert [(r.scenario, r.variant, r.status) for r in records if r.status != "ok"] == []
    return out, summary


@pytest.fixture(scope="module")
def sens(sens_run):
    return sens_run[1]


@pytest.fixture(scope="module")
def sens_folder(sens_run):
    return sens_run[0]


def ratio(s, scenario, quantity, stat, subject, others):
    num = max(value(s, scenario, x, quantity, stat) for x in subject)
    return num / min(value(s, scenario, x, quantity, stat) for x in others)


def test_lateral_com_step_int_over_com_still_protects_the_hand(sens):
    assert (
        ratio(sens, "com_step_lateral", "hand_r_pos_err", "peak", ["int_over_com"], ["hro", "com_over_int"])
        < 0.35
    )  # 0.162
    assert (
        ratio(sens, "com_step_lateral", "hand_r_rot_err", "peak", ["int_over_com"], ["hro", "com_over_int"])
        < 0.4
    )  # 0.279 (0.053 with the stance before 2026-12-16 and no posture-damping regularization)
    assert (
        1.0 < ratio(sens, "com_step_lateral", "hand_r_pos_err", "peak", ["com_over_int"], ["hro"]) < 2.0
    )  # 1.30


def test_pitch_rotation_com_over_int_still_worst(sens):
    assert (
        ratio(sens, "com_rotation_pitch", "hand_r_pos_err", "rms", ["int_over_com", "hro"], ["com_over_int"])
        < 0.85
    )  # 0.66
    assert (
        0.8 < ratio(sens, "com_rotation_pitch", "hand_r_pos_err", "rms", ["int_over_com"], ["hro"]) < 1.25
    )  # 0.93


def test_downward_hand_step_com_over_int_still_protects_the_com(sens):
    assert (
        ratio(sens, "hand_step_down", "com_pos_err", "peak", ["com_over_int"], ["hro", "int_over_com"]) < 0.05
    )  # 0.0148


def test_slower_smaller_hand_trajectory_com_over_int_still_best(sens):
    assert (
        ratio(sens, "hand_trajectory_slow", "com_pos_err", "rms", ["com_over_int"], ["hro", "int_over_com"])
        < 0.3
    )  # 0.124


def test_asymmetric_lighter_load_only_com_over_int_keeps_an_error(sens):
    assert (
        ratio(
            sens, "hand_loads_asym", "com_pos_err", "steady_state", ["hro", "int_over_com"], ["com_over_int"]
        )
        < 5e-3
    )  # 7.0e-4
    assert value(sens, "hand_loads_asym", "com_over_int", "com_pos_err", "steady_state") > 5e-3  # 0.0142 m


def test_the_variations_carry_the_papers_claims_and_compare_judges_them(sens_folder):
    """Each variation carries its original's claims (claims are data): `hwbc compare` judges them
    like the paper scenarios'. All hold except Fig. 6's equal CoM orientation, which does not hold
    on the original either (README, "Deviations from the paper")."""
    from hwbc_cli.results.compare import compare

    _, _, verdicts = compare(sens_folder)
    labels = {(vd.scenario, vd.claim.text): vd.label for vd in verdicts}
    assert len(labels) == 10
    not_held = [k for k, label in labels.items() if label != "held"]
    assert not_held == [("hand_trajectory_slow", "CoM-frame orientation error about equal for all three")], (
        labels
    )


def test_the_loaded_com_step_reaches_its_reference_off_the_joint_stops(sens, sens_folder):
    """5 kg at each hand and a +5 cm CoM step, frictionless: Int-over-CoM and HRO end within 1 mm of
    the CoM reference (measured 0.077 mm), no joint within 0.02 rad of a stop (every run)."""
    for v in ("int_over_com", "hro"):
        assert value(sens, "com_step_loaded", v, "com_pos_err", "steady_state") < 1e-3
    rows = sens[sens.scenario == "com_step_loaded"]
    assert (rows["joint_limits"] == "").all() and (rows["status"] == "ok").all()
