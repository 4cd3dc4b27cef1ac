"""A sweep point's summary rows are the rows `hwbc run` writes for the same resolved scenario, column
for column (issue 26: the sweep worker made its own rows without the push's end, so every sweep
point's com_recovery_time was empty and results/sweeps/push_limit/report.md said "held 0/3 (inf)")."""

from __future__ import annotations

import pandas as pd
from helpers import ROOT, hwbc

# push_recovery shortened as sweeps/push_limit.yaml runs it; one point: a push every variant survives
SWEEP = """name: one
scenarios: [scenarios/push_recovery.yaml]
variants: [hro, int_over_com]
set: {settle_time: 0.5, duration: 2.5}
axes:
  - {path: 'pushes[0].impulse', name: impulse_scale, scale: true, values: [0.5]}
"""


def test_a_sweep_point_and_a_run_of_its_scenario_give_equal_summary_rows(tmp_path):
    (tmp_path / "sw.yaml").write_text(SWEEP)
    res = hwbc(
        "sweep",
        str(tmp_path / "sw.yaml"),
        "--out",
        str(tmp_path / "sweep"),
        "--workers",
        "2",
        "--quiet",
        cwd=ROOT,
    )
    assert res.returncode == 0, res.stderr
    records = sorted((tmp_path / "sweep" / "points").glob("*/*/summary.csv"))
    assert len(records) == 2
    swept = pd.concat([pd.read_csv(p, dtype={"joint_limits": str}) for p in records], ignore_index=True)

    impulse = pd.read_json(records[0].parent / "run.json", typ="series")["scenario"]["pushes"][0]["impulse"]
    args = ["--set", "settle_time=0.5", "--set", "duration=2.5", "--set", f"pushes[0].impulse={impulse}"]
    run = hwbc("run", "scenarios/push_recovery.yaml", "--variant", "hro", "--variant", "int_over_com", *args,
               "--out", str(tmp_path / "run"), "-q", cwd=ROOT)  # fmt: skip
    assert run.returncode == 0, run.stderr
    ran = pd.read_csv(tmp_path / "run" / "push_recovery" / "summary.csv", dtype={"joint_limits": str})

    key = ["variant", "quantity"]
    swept, ran = (df.sort_values(key).reset_index(drop=True) for df in (swept, ran))
    assert list(swept.columns) == list(ran.columns)
    pd.testing.assert_frame_equal(swept, ran)  # every column, every value (both written with %.9g)
    recovery = ran[ran["quantity"] == "com_recovery_time"]["peak"]
    assert len(recovery) == 2 and recovery.notna().all() and (recovery > 0).all()
