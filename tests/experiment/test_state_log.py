"""The time series logs the plant's full state: every logged instant can be reconstructed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest
from helpers import ROOT

from hwbc_cli.experiment.loop import STATE_BASE, simulate
from hwbc_cli.experiment.quantities import log3_into, rotation_error
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.model.robot import Robot, load_robot


def _short_run(name: str, duration: float) -> tuple[pd.DataFrame, Robot, list[str]]:
    """The time series of scenarios/<name>.yaml shortened to `duration` s after 0.2 s settling
    (int_over_com), the robot, the joint-angle columns."""
    s = dataclasses.replace(
        load_scenario(ROOT / "scenarios" / f"{name}.yaml"), duration=duration, settle_time=0.2
    )
    out = simulate(s, "int_over_com")
    assert out.status == "ok" and out.timeseries is not None
    robot = load_robot("toro")
    return out.timeseries, robot, [f"q_{j}" for j in robot.joint_names]


def test_the_logged_state_reproduces_the_logged_com_and_hand_poses(tmp_path):
    """From each row's base pose and joint angles alone, pinocchio gives the row's CoM and right-hand
    position (the controller saw the same state: sensing is off) to round-off."""
    ts, robot, joints = _short_run("com_step", 1.2)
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


def test_the_logged_orientations_and_errors_follow_from_the_logged_poses():
    """The compiled row (experiment/quantities.pose_columns): each role's logged rotation vector is
    pinocchio's log3 of the orientation the logged state gives, and the logged errors are the
    position distance and ‖log₃(R_dᵀ R)‖ of the logged reference and actual poses, to round-off."""
    ts, robot, joints = _short_run("hand_trajectory", 1.5)
    data = robot.model.createData()
    moved = 0.0
    for _, row in ts.iloc[::25].iterrows():
        q = np.concatenate([row[STATE_BASE[:7]].to_numpy(float), row[joints].to_numpy(float)])
        pin.framesForwardKinematics(robot.model, data, q)
        for h in robot.hands:
            R = data.oMf[robot.frame_ids[h]].rotation
            logged = row[[f"{h}_rx", f"{h}_ry", f"{h}_rz"]].to_numpy(float)
            np.testing.assert_allclose(logged, pin.log3(R), atol=1e-12)
        for f in ("com", *robot.hands):
            p, p_d = (row[[f"{pre}{f}_{a}" for a in "xyz"]].to_numpy(float) for pre in ("", "ref_"))
            r, r_d = (row[[f"{pre}{f}_r{a}" for a in "xyz"]].to_numpy(float) for pre in ("", "ref_"))
            assert row[f"{f}_pos_err"] == pytest.approx(np.linalg.norm(p - p_d), rel=1e-12, abs=1e-15)
            expected = rotation_error(pin.exp3(r), pin.exp3(r_d))
            assert row[f"{f}_rot_err"] == pytest.approx(expected, rel=1e-9, abs=1e-13)
            moved = max(moved, row[f"{f}_rot_err"])
    assert moved > 1e-3  # the hand trajectory turns the hand: the orientation columns are exercised


@pytest.mark.parametrize("angle", [0.0, 1e-10, 1e-7, 3e-6, 1e-5, 1e-3, 0.5, 2.0, 3.1, np.pi - 1e-4, np.pi])
def test_compiled_log3_equals_pinocchios(angle):
    """log3_into against pin.log3 over its branches (series near 0, acos, the axis near π), about
    random axes and with a rotation off orthonormality by 1e-12 (pinocchio renormalizes first)."""
    rng = np.random.default_rng(int(angle * 1e6))
    out = np.zeros(4)
    for _ in range(200):
        axis = rng.normal(size=3)
        R = pin.exp3(axis / np.linalg.norm(axis) * angle) + 1e-12 * rng.normal(size=(3, 3))
        log3_into(out, 1, R)
        # near π the log is ill-conditioned: R's 1e-12 noise moves it by ~1e-12 / (π − θ) there
        np.testing.assert_allclose(out[1:], pin.log3(R), rtol=0, atol=1e-13 if angle < 3 else 1e-9)
    assert out[0] == 0.0  # nothing written before the offset
