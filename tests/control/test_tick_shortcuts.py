"""The shortcuts of the fast tick (closed-form T⁻¹, M̃⁻¹ from six rows, stacked views) against their plain forms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import N_RANDOM_STATES, random_state

from hwbc_cli.control import dynamics, kernels

SEEDS = range(N_RANDOM_STATES)


@pytest.mark.parametrize("seed", SEEDS)
def test_structured_inverse_inertia_and_transform(robot, seed):
    """T⁻¹ (closed form) equals inv(T); the per-frame views are the stacks."""
    qpos, qvel = random_state(robot, seed)
    q, v = robot.state_map.to_pin(qpos, qvel)
    data = robot.model.createData()
    d = dynamics.compute(robot, data, q, v)
    assert np.abs(d.T_inv - np.linalg.inv(d.T)).max() < 1e-12
    for i, name in enumerate(d.frames):  # the stacked views are the per-frame quantities
        assert np.shares_memory(d.R[name], d.R_stack) and np.array_equal(d.R[name], d.R_stack[i])
        assert np.array_equal(d.J_t[name], d.J_t_stack[6 * i : 6 * i + 6])
        assert np.array_equal(d.p[name], data.oMf[robot.frame_ids[name]].translation)
        assert np.array_equal(d.R[name], data.oMf[robot.frame_ids[name]].rotation)


@pytest.mark.parametrize("seed", SEEDS)
def test_frame_jacobians_and_base_rotation_are_pinocchios(robot, seed):
    """The kernel's LWA frame Jacobians (from the joint Jacobians and the supporting columns) and
    base rotation (from q's quaternion) equal getFrameJacobian and oMi[1] to round-off."""
    q, _ = robot.state_map.to_pin(*random_state(robot, seed))
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    H = np.array([data.oMf[f].homogeneous for f in robot.frame_ids.values()])
    J = kernels.frame_jacobians(data.J, H, robot.frame_support)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    ref = np.concatenate([pin.getFrameJacobian(model, data, f, lwa) for f in robot.frame_ids.values()])
    assert np.abs(J - ref).max() <= 1e-14 * np.abs(ref).max()
    assert np.array_equal(J == 0.0, ref == 0.0) or np.abs(J[ref == 0.0]).max() < 1e-15
    assert np.abs(kernels.base_rotation(q[3:7]) - data.oMi[1].rotation).max() < 1e-15
