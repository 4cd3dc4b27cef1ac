"""The time series logs the plant's full state: every logged instant can be reconstructed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
from helpers import ROOT

from hwbc_cli.experiment.loop import STATE_BASE, simulate
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.model.robot import load_robot


def test_the_logged_state_reproduces_the_logged_com_and_hand_poses(tmp_path):
    """From each row's base pose and joint angles alone, pinocchio gives the row's CoM and right-hand
    position (the controller saw the same state: sensing is off) to round-off."""
    s = load_scenario(ROOT / "scenarios" / "com_step.yaml")
    s = dataclasses.replace(s, duration=1.2, settle_time=0.2)
    out = simulate(s, "int_over_com")
    assert out.status == "ok"
    ts = out.timeseries
    robot = load_robot("toro")
    joints = [f"q_{j}" for j in robot.joint_names]
    assert set(STATE_BASE + joints + [f"dq_{j}" for j in robot.joint_names]) <= set(ts.columns)
    data = robot.model.createData()
    fid = robot.frame_ids["hand_r"]
    for _, row in ts.iloc[::40].iterrows():
        q = np.concatenate([row[STATE_BASE[:7]].to_numpy(float), row[joints].to_numpy(float)])
        assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12
        com = pin.centerOfMass(robot.model, data, q)
        pin.framesForwardKinematics(robot.model, data, q)
        np.testing.assert_allclose(com, row[["com_x", "com_y", "com_z"]].to_numpy(float), atol=1e-12)
        hand = data.oMf[fid].translation
        np.testing.assert_allclose(
            hand, row[["hand_r_x", "hand_r_y", "hand_r_z"]].to_numpy(float), atol=1e-12
        )
    # the logged velocities are the logged angles' rate: central differences at 200 Hz agree to a
    # few % of the largest speed (the error of a central difference, dt²/6 · q⃛: measured 1.0-1.1 %)
    dt = float(ts["t"].iloc[1] - ts["t"].iloc[0])
    for j in ("r_knee_y", "l_hip_y", "r_shoulder_y"):
        q_j, dq_j = ts[f"q_{j}"].to_numpy(), ts[f"dq_{j}"].to_numpy()
        central = (q_j[2:] - q_j[:-2]) / (2 * dt)
        scale = np.abs(dq_j).max()
        assert scale > 1e-3, j  # the step moves every one of these joints
        assert np.abs(central - dq_j[1:-1]).max() < 0.05 * scale, (
            j,
            np.abs(central - dq_j[1:-1]).max() / scale,
        )
