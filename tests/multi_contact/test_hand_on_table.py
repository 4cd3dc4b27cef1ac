"""Static multi-contact in closed loop (scenarios/multi_contact/): with the right hand on a table, every
variant holds the CoM 3 cm beyond TORO's toes to a few mm, and the commanded wrenches of all three
contacts are what the plant measures; without the hand contact the same reference is refused by the
QP (relaxed ticks) and the robot falls."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT

from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.experiment.loop import Outcome, simulate
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.model.constants import GRAVITY

pytestmark = pytest.mark.slow
FOLDER = ROOT / "scenarios" / "multi_contact"
TOE = 0.13  # m: TORO's soles reach x = +0.13 m ahead of the ankles (robot.yaml), the ankles at x = 0
X_HAND = 0.434  # m: the contact point at the standing pose (hand frame x 0.474, point x -0.04)
WINDOW = 2.0  # s: the steady state, the scenario's last two seconds (the CoM holds from t = 5 s)
# Steady-state |commanded − measured| bounds, about 3x the worst measured (HRO: 0.67 N on the hand's
# f_x, 0.07 N·m; the hierarchical variants 0.12 N): what is left is the robot's residual motion
# (a CoM error < 1.5 mm) through the soft contacts. A contact model error shows far above them: the
# hand's force measured at a point off by the pad's 15 mm would be a 2 N·m moment.
FORCE_TOL, MOMENT_TOL = 2.0, 0.5
_RUNS: dict[tuple[str, str], Outcome] = {}


def run(name: str, variant: str) -> Outcome:
    if (name, variant) not in _RUNS:
        _RUNS[name, variant] = simulate(load_scenario(FOLDER / f"{name}.yaml"), variant)
    return _RUNS[name, variant]


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_hand_contact_holds_the_com_beyond_the_toes(variant: str) -> None:
    out = run("hand_on_table", variant)
    assert out.status == "ok", out.reason
    assert out.qp_status == {"optimal": out.tick_s.size}  # never relaxed: feasible with the hand
    df = out.timeseries
    ss = df[df.t >= df.t.max() - WINDOW]
    assert ss.com_pos_err.max() < 3e-3  # measured 1.2-1.4 mm (mean 0.5-0.6 mm)
    assert ss.com_x.min() > TOE + 0.02  # the CoM stands 3 cm beyond the toes
    # statics: the hand carries at least what the soles' CoP (at most at the toes) leaves
    x_c = ss.com_x.mean()
    assert ss.F_meas_hand_r_fz.mean() > 76.4 * GRAVITY * (x_c - TOE) / (X_HAND - TOE)


@pytest.mark.parametrize("variant", VARIANTS)
def test_commanded_and_measured_wrenches_agree_on_all_three_contacts(variant: str) -> None:
    df = run("hand_on_table", variant).timeseries
    ss = df[df.t >= df.t.max() - WINDOW]
    for c in ("sole_r", "sole_l", "hand_r"):
        cmd = ss[[f"F_cmd_{c}_{w}" for w in ("fx", "fy", "fz", "mx", "my", "mz")]].to_numpy()
        meas = ss[[f"F_meas_{c}_{w}" for w in ("fx", "fy", "fz", "mx", "my", "mz")]].to_numpy()
        err = np.abs(cmd - meas).max(axis=0)
        assert err[:3].max() < FORCE_TOL and err[3:].max() < MOMENT_TOL, (c, err)
    # a point contact: no moments commanded, none measured at its origin (the pad's lowest point)
    assert np.abs(ss[["F_cmd_hand_r_mx", "F_cmd_hand_r_my", "F_cmd_hand_r_mz"]].to_numpy()).max() < 1e-3
    assert ss.F_cmd_hand_r_fz.min() > 50.0  # the hand really carries load (f_min 10 N, F_bal^d 20 N)


def test_without_the_hand_contact_the_qp_relaxes_and_the_robot_falls() -> None:
    out = run("hand_on_table_no_hand", "int_over_com")
    assert out.status == "fell" and "lifted" in out.reason, out.reason
    assert out.qp_status.get("relaxed", 0) > 0
    assert (out.timeseries.relaxed.fillna("").astype(str) != "").any()
    assert "F_cmd_hand_r_fz" not in out.timeseries  # ψ = 2: the soles only
