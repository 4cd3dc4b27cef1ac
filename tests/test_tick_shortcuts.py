"""The shortcuts of the fast tick (closed-form T⁻¹, M̃⁻¹ from six rows, stacked views) against their plain forms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import N_RANDOM_STATES, random_state

from hwbc_cli import dynamics

SEEDS = range(N_RANDOM_STATES)


@pytest.mark.parametrize("seed", SEEDS)
def test_structured_inverse_inertia_and_transform(robot, seed):
    """M̃⁻¹ from the first six rows only equals T M⁻¹ Tᵀ; T⁻¹ (closed form) equals inv(T)."""
    qpos, qvel = random_state(robot, seed)
    q, v = robot.state_map.to_pin(qpos, qvel)
    data = robot.model.createData()
    d = dynamics.compute(robot, data, q, v)
    M_inv = pin.computeMinverse(robot.model, robot.model.createData(), q)
    full = d.T @ M_inv @ d.T.T
    assert np.abs(d.M_t_inv - full).max() <= 1e-13 * np.abs(full).max()
    assert np.abs(d.T_inv - np.linalg.inv(d.T)).max() < 1e-12
    assert np.abs(d.M_t_inv - d.M_t_inv.T).max() <= 1e-13 * np.abs(full).max()
    for i, name in enumerate(d.frames):  # the stacked views are the per-frame quantities
        assert np.shares_memory(d.R[name], d.R_stack) and np.array_equal(d.R[name], d.R_stack[i])
        assert np.array_equal(d.J_t[name], d.J_t_stack[6 * i : 6 * i + 6])
        assert np.array_equal(d.p[name], data.oMf[robot.frame_ids[name]].translation)
        assert np.array_equal(d.R[name], data.oMf[robot.frame_ids[name]].rotation)
