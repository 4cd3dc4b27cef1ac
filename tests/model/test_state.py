"""The two engines agree on the same robot file after the state mapping (DESIGN.md §4), for every
robot of robots/ (TORO, written here; Talos, generated from a published URDF)."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import N_RANDOM_STATES, ROUNDOFF_REL, random_state, rel_err

from hwbc_cli.model.robot import Robot, available_robots, load_robot
from hwbc_cli.model.state import quat_wxyz_to_xyzw, quat_xyzw_to_wxyz

SEEDS = range(N_RANDOM_STATES)


@pytest.fixture(scope="module", params=available_robots())
def robot(request) -> Robot:
    """Every robot of robots/ in turn (overrides conftest's TORO-only fixture in this module; its
    mj_data and pin_data follow)."""
    return load_robot(request.param)


def test_every_robot_is_checked():
    assert {"toro", "talos"} <= set(available_robots())


def _both(robot, mj_data, pin_data, seed):
    qpos, qvel = random_state(robot, seed)
    mj_data.qpos[:] = qpos
    mj_data.qvel[:] = qvel
    mujoco.mj_forward(robot.mj_model, mj_data)
    q, v = robot.state_map.to_pin(qpos, qvel)
    pin.forwardKinematics(robot.model, pin_data, q, v)
    pin.computeJointJacobians(robot.model, pin_data, q)
    pin.updateFramePlacements(robot.model, pin_data)
    return qpos, qvel, q, v


def test_quaternion_conversion_round_trips_and_matches_rotation():
    rng = np.random.default_rng(0)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    assert np.array_equal(quat_xyzw_to_wxyz(quat_wxyz_to_xyzw(quat)), quat)
    R_mj = np.empty(9)
    mujoco.mju_quat2Mat(R_mj, quat)
    R_pin = pin.Quaternion(quat_wxyz_to_xyzw(quat)).toRotationMatrix()
    np.testing.assert_allclose(R_pin, R_mj.reshape(3, 3), atol=1e-15)


def test_state_map_round_trips(robot):
    qpos, qvel = random_state(robot, 3)
    q, v = robot.state_map.to_pin(qpos, qvel)
    qpos2, qvel2 = qpos.copy(), np.zeros_like(qvel)
    robot.state_map.to_mj(q, v, qpos2, qvel2)
    np.testing.assert_allclose(qpos2, qpos, atol=1e-15)
    np.testing.assert_allclose(qvel2, qvel, atol=1e-14)


def test_total_mass_agrees(robot):
    assert abs(robot.mass - float(np.sum(robot.mj_model.body_mass))) <= ROUNDOFF_REL * robot.mass


@pytest.mark.parametrize("seed", SEEDS)
def test_com_frames_and_jacobians_agree(robot, mj_data, pin_data, seed):
    qpos, _, q, _ = _both(robot, mj_data, pin_data, seed)
    com = pin.centerOfMass(robot.model, pin_data, q)
    assert rel_err(com, mj_data.subtree_com[0]) < ROUNDOFF_REL
    S = robot.state_map.velocity_map(qpos)
    dofs = robot.state_map.mj_dofs
    for name, fid in robot.frame_ids.items():
        sid = robot.site_ids[name]
        oMf = pin_data.oMf[fid]
        assert rel_err(oMf.translation, mj_data.site_xpos[sid]) < ROUNDOFF_REL
        assert rel_err(oMf.rotation, mj_data.site_xmat[sid].reshape(3, 3)) < ROUNDOFF_REL
        jacp = np.zeros((3, robot.mj_model.nv))
        jacr = np.zeros((3, robot.mj_model.nv))
        mujoco.mj_jacSite(robot.mj_model, mj_data, jacp, jacr, sid)
        J_pin = pin.getFrameJacobian(robot.model, pin_data, fid, pin.LOCAL_WORLD_ALIGNED)
        J_mj = np.vstack([jacp, jacr])[:, dofs]
        assert rel_err(J_pin @ S, J_mj) < ROUNDOFF_REL


@pytest.mark.parametrize("seed", SEEDS)
def test_mass_matrix_gravity_and_bias_agree(robot, mj_data, pin_data, seed):
    qpos, qvel, q, v = _both(robot, mj_data, pin_data, seed)
    m = robot.mj_model
    S = robot.state_map.velocity_map(qpos)
    dofs = robot.state_map.mj_dofs
    M_mj = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, mj_data, M_mj)
    M_pin = pin.crba(robot.model, pin_data, q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    assert rel_err(S.T @ M_pin @ S, M_mj[np.ix_(dofs, dofs)]) < ROUNDOFF_REL
    # Bias: MuJoCo's generalized forces are Sᵀ of pinocchio's, plus the term from Ṡ:
    # b_mj = Sᵀ (b_pin + M_pin Ṡ qvel), Ṡ qvel = (−ω × v_lin, 0, 0) in the base frame.
    b_pin = pin.nonLinearEffects(robot.model, pin_data, q, v)
    Sdot_qvel = np.zeros(robot.model.nv)
    Sdot_qvel[:3] = -np.cross(v[3:6], v[:3])
    assert rel_err(S.T @ (b_pin + M_pin @ Sdot_qvel), mj_data.qfrc_bias[dofs]) < ROUNDOFF_REL
    g_pin = pin.computeGeneralizedGravity(robot.model, pin_data, q)
    mj_data.qvel[:] = 0.0
    mujoco.mj_forward(m, mj_data)
    assert rel_err(S.T @ g_pin, mj_data.qfrc_bias[dofs]) < ROUNDOFF_REL
