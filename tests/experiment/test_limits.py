"""Joint limits are seen and reported everywhere a user looks: run.json, stderr, summary.csv, compare."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
from helpers import hwbc, short_scenario

from hwbc_cli.experiment.limits import JointLimitMonitor


def test_the_monitor_counts_time_within_the_margin_and_the_closest_approach():
    mon = JointLimitMonitor(("a", "b"), np.array([[-1.0, 1.0], [0.0, np.inf]]), dt=0.001, margin=0.1)
    for k in range(10):
        mon.update(k * 0.001, np.array([0.95 if k >= 4 else 0.0, 0.5]))
    rep = mon.report()
    assert rep["touched"] == {"a": {"side": "upper", "first_t": 0.004, "duration_s": 0.006}}
    assert rep["closest_rad"] == {"a": 0.05, "b": 0.5}
    assert mon.warning() == "joints within 0.1 rad of their limits: a (upper, from t = 0.00 s for 0.01 s)"


def test_a_run_that_straightens_the_knees_is_flagged_and_its_claims_invalid(tmp_path):
    """A 12 cm CoM rise asks for more than the stance has (~8 cm): the knees reach their stop. The
    run still ends `ok` (it stands), but every place a user looks says so, and the claim is invalid."""
    path = short_scenario(
        tmp_path, **{"offset: [0.0, 0.0, 0.05]": "offset: [0.0, 0.0, 0.12]", "duration: 1.5": "duration: 2.5"}
    )
    out = tmp_path / "out"
    res = hwbc("run", str(path), "--out", str(out))
    assert res.returncode == 0, res.stderr
    for v in ("int_over_com", "com_over_int", "hro"):
        info = json.loads((out / "com_step" / v / "run.json").read_text())
        assert info["status"] == "ok"
        touched = info["joint_limits"]["touched"]
        assert {"r_knee_y", "l_knee_y"} <= set(touched), touched
        assert touched["r_knee_y"]["side"] == "lower" and 1.0 < touched["r_knee_y"]["first_t"] < 2.5
        assert f"warning: com_step/{v}: joints within 0.02 rad of their limits: " in res.stderr
    summary = pd.read_csv(out / "com_step" / "summary.csv")
    assert all("r_knee_y" in s for s in summary["joint_limits"])
    cmp = hwbc("compare", str(out), "--format", "md")
    assert cmp.returncode == 0, cmp.stderr
    ioc = summary[(summary.variant == "int_over_com") & (summary.quantity == "hand_r_pos_err")]["peak"].iloc[
        0
    ]
    assert f"{ioc:.3g} (joint limit: r_knee_y+l_knee_y)" in cmp.stdout
    assert "| invalid (int_over_com at joint limit r_knee_y+l_knee_y, " in cmp.stdout
    assert "| held |" not in cmp.stdout
