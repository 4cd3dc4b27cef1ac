"""Task compliances (DESIGN.md §6): the rotational moment is the gradient of its potential."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from reference import cartesian_wrench, posture_torque, quat_of, rotation_moment


def _potential(R, R_d, L):
    x, y, z, _ = quat_of(R_d.T @ R)
    eps = np.array([x, y, z])
    return 2.0 * eps @ (L * eps)


def _random_rotation(rng, max_angle=np.pi):
    axis = rng.normal(size=3)
    return pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0, max_angle))


@pytest.mark.parametrize("seed", range(8))
def test_rotation_moment_is_the_gradient_of_the_potential(seed):
    """dV along a body-frame rotation δ: V(R Exp(h e_i)) − V(R Exp(−h e_i)) = 2h (Rᵀ m_W)_i + O(h³)."""
    rng = np.random.default_rng(seed)
    R_d = _random_rotation(rng)
    R = R_d @ _random_rotation(rng, 2.5)  # errors up to 2.5 rad (η > 0 stays away from the branch cut)
    L = rng.uniform(10, 200, 3)
    m_b = R.T @ rotation_moment(R, R_d, L)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        dV = (_potential(R @ pin.exp3(e), R_d, L) - _potential(R @ pin.exp3(-e), R_d, L)) / (2 * h)
        assert dV == pytest.approx(m_b[i], rel=1e-6, abs=1e-6)


def test_small_error_moment_is_stiffness_times_angle_and_restoring():
    L = np.array([200.0, 100.0, 50.0])
    phi = np.array([1e-4, -2e-4, 3e-4])
    m_w = rotation_moment(pin.exp3(phi), np.eye(3), L)
    np.testing.assert_allclose(m_w, L * phi, rtol=1e-3)  # m ≈ L φ: applied as −m, it restores


def test_quaternion_matches_pinocchio_including_near_pi():
    rng = np.random.default_rng(1)
    for angle in [0.0, 1e-9, 0.5, 2.0, np.pi - 1e-3, np.pi - 1e-8]:
        R = pin.exp3(angle * (v := rng.normal(size=3)) / np.linalg.norm(v))
        c = pin.Quaternion(R).coeffs()
        c = c if c[3] >= 0 else -c
        mine = np.array(quat_of(R))
        assert min(np.abs(mine - c).max(), np.abs(mine + c).max()) < 1e-12, angle
        assert mine[3] >= 0.0


def test_translational_part_and_damping_signs():
    K, D = np.array([600.0, 600.0, 600.0]), np.array([10.0, 10.0, 10.0])
    L, B = np.array([10.0, 10.0, 10.0]), np.array([1.0, 2.0, 3.0])
    R = pin.exp3(np.array([0.0, 0.0, 0.7]))
    twist = np.array([0.1, 0.0, -0.2, 0.0, 0.0, 0.5])
    F = cartesian_wrench(np.array([0.01, 0.0, 0.0]), R, twist, np.zeros(3), R, K, D, L, B)
    np.testing.assert_allclose(F[:3], [6.0 + 1.0, 0.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(F[3:], R @ (B * (R.T @ twist[3:])), atol=1e-12)  # no error: damping only
    tau = posture_torque(np.array([0.2]), np.array([0.5]), np.array([0.1]), 10.0, 1.0)
    np.testing.assert_allclose(tau, [1.5])
