"""Dynamics in CoM coordinates, eq. (9): the identities of DESIGN.md §5, to round-off."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import IDENTITY_REL, N_RANDOM_STATES, random_state, rel_err
from reference import M_t, M_t_inv, g_t, skew

from hwbc_cli.control import dynamics

SEEDS = range(N_RANDOM_STATES)


def _dyn(robot, pin_data, seed):
    qpos, qvel = random_state(robot, seed)
    q, v = robot.state_map.to_pin(qpos, qvel)
    return q, v, dynamics.compute(robot, pin_data, q, v)


@pytest.mark.parametrize("seed", SEEDS)
def test_gravity_acts_only_on_com_coordinates(robot, pin_data, seed):
    q, _, d = _dyn(robot, pin_data, seed)
    expected = np.zeros(robot.model.nv)
    expected[2] = robot.mass * 9.81
    assert np.linalg.norm(g_t(robot, d, q) - expected) < IDENTITY_REL * robot.mass * 9.81


@pytest.mark.parametrize("seed", SEEDS)
def test_transform_inverse_and_inertia_inverse(robot, pin_data, seed):
    q, _, d = _dyn(robot, pin_data, seed)
    eye = np.eye(robot.model.nv)
    assert np.abs(d.T @ d.T_inv - eye).max() < IDENTITY_REL
    Mt = M_t(robot, d, q)
    assert np.abs(Mt @ M_t_inv(d) - eye).max() < 1e3 * IDENTITY_REL  # cond(M̃) ~ 1e3
    assert rel_err(Mt, Mt.T) < IDENTITY_REL


@pytest.mark.parametrize("seed", SEEDS)
def test_first_six_columns_of_every_jacobian_are_the_adjoint(robot, pin_data, seed):
    _, _, d = _dyn(robot, pin_data, seed)
    for name, J_t in d.J_t.items():
        adj = np.eye(6)
        adj[:3, 3:] = -skew(d.p[name] - d.x_c)
        assert np.abs(J_t[:, :6] - adj).max() < IDENTITY_REL, name


@pytest.mark.parametrize("seed", SEEDS)
def test_xi_applied_for_a_tiny_step_moves_frames_by_J_tilde_xi(robot, pin_data, seed):
    """Central differences on the manifold: q± = q ⊕ (±T⁻¹ ξ h); error O(h²) + round-off/h."""
    q, _, d = _dyn(robot, pin_data, seed)
    rng = np.random.default_rng(100 + seed)
    xi = rng.normal(size=robot.model.nv)
    v = d.T_inv @ xi
    h = 1e-6
    data = robot.model.createData()
    placements = {}
    for sign in (1, -1):
        qs = pin.integrate(robot.model, q, sign * h * v)
        pin.framesForwardKinematics(robot.model, data, qs)
        x_c = pin.centerOfMass(robot.model, data, qs)
        placements[sign] = (
            x_c,
            {n: data.oMf[f].copy() for n, f in robot.frame_ids.items()},
            data.oMi[1].copy(),
        )
    (c_p, f_p, b_p), (c_m, f_m, b_m) = placements[1], placements[-1]
    assert rel_err((c_p - c_m) / (2 * h), xi[:3]) < 1e-6
    omega_base = pin.log3(b_p.rotation @ b_m.rotation.T) / (2 * h)
    assert rel_err(omega_base, xi[3:6]) < 1e-6
    for name in robot.frame_ids:
        lin = (f_p[name].translation - f_m[name].translation) / (2 * h)
        ang = pin.log3(f_p[name].rotation @ f_m[name].rotation.T) / (2 * h)
        assert rel_err(np.concatenate([lin, ang]), d.J_t[name] @ xi) < 1e-6, name


def test_com_jacobian_base_block_is_the_base_rotation(robot, pin_data):
    """T⁻¹ in closed form rests on ∂ẋ_c/∂v_lin = R_base (pinocchio's v_lin is in the base frame)."""
    q, _, d = _dyn(robot, pin_data, 5)
    assert np.abs(d.T[:3, :3] - d.R_c).max() < IDENTITY_REL
