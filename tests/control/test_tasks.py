"""Task compliances (DESIGN.md §6): the rotational moment is the gradient of its potential."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state
from reference import arm_damping_floor, cartesian_wrench, posture_torque, quat_of, rotation_moment

from hwbc_cli.control import dynamics, kernels
from hwbc_cli.control.params import ControllerParams
from hwbc_cli.control.tasks import Tasks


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


# -- the interaction task's arm damping floor (docs/DESIGN.md §6, issue 37) -------------------------


def _floor_matrix(J_h, R, gains, floor):
    """ΔD of kernels.arm_damping_floor as a matrix: the kernel is linear in the twist."""
    out = np.zeros((6, 6))
    for a in range(6):
        kernels.arm_damping_floor(
            J_h,
            np.arange(6, J_h.shape[1]),
            R,
            np.eye(6)[a],
            gains,
            floor,
            np.eye(6),
            True,
            np.empty((6, 7 + J_h.shape[1])),
            out[:, a],
        )
    return out


@pytest.mark.parametrize("seed", range(12))
def test_arm_damping_floor_lifts_every_joint_direction_to_the_floor_and_no_more(robot, seed):
    """For each hand, with J_θ = U Σ Vᵀ (the hand's joint columns) and D_i Table II's damping:
    ΔD ⪰ 0; the joint damping σ_k² u_kᵀ (D_i + ΔD) u_k along each v_k is max(σ_k² u_kᵀ D_i u_k, δ);
    where Table II already gives δ, ΔD leaves D_i alone (ΔD u_k = 0); δ = 0 adds nothing."""
    q, v = robot.state_map.to_pin(*random_state(robot, seed))
    if seed == 0:
        q = robot.q_stand.copy()
    d = dynamics.compute(robot, robot.model.createData(), q, v)
    params = ControllerParams()
    tasks = Tasks(params, robot.mass, len(robot.contacts), robot.hands)
    delta = tasks.arm_floor
    assert delta == params.gains.D_pose  # the rule: a = 1
    g = params.gains
    lifted = 0
    for i, _ in enumerate(robot.hands):
        k = len(robot.contacts) + i
        J_h, R = d.J_stack[6 * k : 6 * k + 6], d.H[k, :3, :3]
        D_i = np.zeros((6, 6))
        D_i[:3, :3], D_i[3:, 3:] = np.diag(g.D_hand), R @ np.diag(g.B_hand) @ R.T
        dD = _floor_matrix(J_h, R, tasks.hand_gains, delta)
        assert np.abs(dD - dD.T).max() <= 1e-12 * np.abs(dD).max(initial=1.0)
        assert np.linalg.eigvalsh(dD).min() >= -1e-9 * np.abs(dD).max(initial=1.0)
        U, sig, _ = np.linalg.svd(J_h[:, 6:])
        assert sig.min() >= 0.01  # above the division guard σ_g at these states
        for kk in range(6):
            u, s2 = U[:, kk], sig[kk] ** 2
            table = s2 * u @ D_i @ u
            got = s2 * u @ (D_i + dD) @ u
            assert got == pytest.approx(max(table, delta), rel=1e-9)
            if table >= delta:
                assert np.linalg.norm(dD @ u) <= 1e-9 * delta / s2
            else:
                lifted += 1
        assert not _floor_matrix(J_h, R, tasks.hand_gains, 0.0).any()
    if seed == 0:  # at the stance each arm has directions below the floor: it acts
        assert lifted >= 2


def test_arm_damping_floor_warm_started_along_a_path_stays_the_oracles(robot):
    """The tick warm-starts each hand's eigenvectors from the last tick's and re-orthonormalizes them
    every ARM_RENORM_TICKS ticks: along 3000 small steps of a joint path, ΔD ẋ equals the SVD
    oracle's (tests/reference.py) to round-off (1e-12) at every step, as it does cold."""
    params = ControllerParams()
    g = params.gains
    tasks = Tasks(params, robot.mass, len(robot.contacts), robot.hands)
    k = len(robot.contacts)  # the first hand
    rng = np.random.default_rng(0)
    q_dot = rng.normal(size=robot.model.nv) * 0.3  # rad/s, 1 ms steps: 0.9 rad over the path
    q_dot[:6] = 0.0
    twist = rng.normal(size=6)
    data = robot.model.createData()
    U, work, worst = np.eye(6), np.empty((6, 7 + robot.model.nv)), 0.0
    for step in range(3000):
        q = pin.integrate(robot.model, robot.q_stand, q_dot * 1e-3 * step)
        d = dynamics.compute(robot, data, q, np.zeros(robot.model.nv))
        J_h, R = d.J_stack[6 * k : 6 * k + 6], d.H[k, :3, :3]
        out = np.zeros(6)
        renorm = step % kernels.ARM_RENORM_TICKS == 0
        kernels.arm_damping_floor(
            J_h, np.arange(6, J_h.shape[1]), R, twist, tasks.hand_gains, tasks.arm_floor, U, renorm, work, out
        )
        D_i = np.zeros((6, 6))
        D_i[:3, :3], D_i[3:, 3:] = np.diag(g.D_hand), R @ np.diag(g.B_hand) @ R.T
        want = arm_damping_floor(J_h[:, 6:], D_i, tasks.arm_floor) @ twist
        worst = max(worst, np.linalg.norm(out - want) / np.linalg.norm(want))
    assert worst < 1e-12
    assert (
        np.abs(U.T @ U - np.eye(6)).max() < 1e-13
    )  # measured 4.7e-14, 63 ticks after a re-orthonormalization
