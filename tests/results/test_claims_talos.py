"""The paper's claims on Talos (issue 14): the same five scenario files, run with `--robot talos`.

Talos is a published model nobody here wrote (robots/talos/, generated from example-robot-data's
URDF). Each claim is asserted as the simulation shows it, its ratio within a margin of the value
measured when this was written (2026-12-16, results/talos/); two claims do not hold on Talos and are
asserted as not holding, with the reason (README, "TORO and Talos").
"""

from __future__ import annotations

import pytest
from claim_runs import PAPER_FILES, ROOT, assert_reproduces, run_folder

from hwbc_cli.results.compare import compare

pytestmark = pytest.mark.slow

# (scenario, the claim's quantity and statistic) → (verdict, ratio low, ratio high): measured ratio in the comment
EXPECTED = {
    ("com_rotation", "hand_r_pos_err", "rms", "int_over_com+hro"): ("held", 0.5, 0.95),  # 0.790
    ("com_rotation", "hand_r_pos_err", "rms", "int_over_com"): ("held", 0.75, 1.2),  # 0.884 (vs hro)
    ("com_step", "hand_r_pos_err", "peak", "int_over_com"): (
        "held",
        0.05,
        0.3,
    ),  # 0.152 (0.137 before issue 37)
    ("com_step", "hand_r_rot_err", "peak", "int_over_com"): (
        "held",
        0.03,
        0.25,
    ),  # 0.061 (0.092 before issue 37)
    ("com_step", "hand_r_pos_err", "peak", "com_over_int"): ("held", 1.1, 1.8),  # 1.15 (1.34 before issue 37)
    # NOT held: the plant's 5 N·m Coulomb friction is 28 % of Talos's elbow limit (TORO: 12.5 %); it
    # holds ~3 mm of CoM error in every variant while 2.06 kg moves CoM-over-Int's CoM only ~11 mm
    # (without plant friction: 0.019, held)
    ("hand_loads", "com_pos_err", "steady_state", "hro+int_over_com"): ("NOT held", 0.25, 0.45),  # 0.324
    ("hand_step", "com_pos_err", "peak", "com_over_int"): ("held", 0.0, 0.05),  # 0.00668
    ("hand_trajectory", "com_pos_err", "rms", "com_over_int"): ("held", 0.5, 0.95),  # 0.781
    # NOT held: CoM-over-Int keeps the CoM frame's orientation markedly better than the two variants
    # that put the hands first (rms 0.0115 vs 0.0207 / 0.0180 rad)
    ("hand_trajectory", "com_rot_err", "rms", "hro+int_over_com+com_over_int"): (
        "NOT held",
        1.55,
        2.5,
    ),  # 1.60 (1.80 before issue 37)
}


@pytest.fixture(scope="module")
def talos(tmp_path_factory):
    out = tmp_path_factory.mktemp("talos")
    records, summary = run_folder(PAPER_FILES, out, robot="talos")
    _, _, verdicts = compare(out)
    return records, summary, verdicts


def test_every_talos_run_stands_clear_of_its_joint_limits(talos):
    records, _, _ = talos
    assert len(records) == 15
    assert [
        (r.scenario, r.variant, r.status, r.joint_limits)
        for r in records
        if r.status != "ok" or r.joint_limits
    ] == []


def test_the_claims_on_talos(talos):
    _, _, verdicts = talos
    seen = {}
    for vd in verdicts:
        key = (vd.scenario, vd.claim.quantity, vd.claim.statistic, "+".join(sorted(vd.claim.subject)))
        seen[key] = (vd.label, vd.ratio)
    expected = {(s, q, st, "+".join(sorted(sub.split("+")))): e for (s, q, st, sub), e in EXPECTED.items()}
    assert set(seen) == set(expected)
    for key, (label, low, high) in expected.items():
        got_label, ratio = seen[key]
        assert got_label == label and low < ratio < high, (key, got_label, ratio)


def test_fresh_talos_runs_reproduce_the_committed_results(talos):
    _, fresh, _ = talos
    assert_reproduces(ROOT / "results" / "talos", fresh)
