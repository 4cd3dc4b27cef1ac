"""Projectors and Ξ (eq. 3, 10, 21): identities at seeded random states; the posture damping's
regularized projector (ControllerParams.posture_damping_reg): dissipative, zero at rest, exact at λ = 0."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import IDENTITY_REL, N_RANDOM_STATES, random_state, rel_err
from reference import M_t_inv, null_projector_joint, projector, regularized_null_projector_joint

from hwbc_cli.control import dynamics
from hwbc_cli.control.controller import Controller, Reference
from hwbc_cli.control.hierarchy import task_columns
from hwbc_cli.control.params import ControllerParams
from hwbc_cli.control.variants import REGISTRY, get_variant
from hwbc_cli.errors import HwbcError

SEEDS = range(N_RANDOM_STATES)


def _setup(robot, pin_data, seed):
    qpos, qvel = random_state(robot, seed)
    q, v = robot.state_map.to_pin(qpos, qvel)
    d = dynamics.compute(robot, pin_data, q, v)
    n = robot.n
    J_bal = np.vstack([d.J_t[f] for f in robot.contacts.names])
    J = {
        "int": np.vstack([d.J_t[h] for h in robot.hands]),
        "com": np.hstack([np.eye(6), np.zeros((6, n))]),
        "pose": np.hstack([np.zeros((n, 6)), np.eye(n)]),
    }
    rng = np.random.default_rng(seed)
    F = {"int": rng.normal(size=12) * 20, "com": rng.normal(size=6) * 50, "pose": rng.normal(size=n)}
    return d, J_bal, J, F


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["int_over_com", "com_over_int"])
def test_every_level_is_dynamically_consistent(robot, pin_data, seed, name):
    """J_aug,i−1 M̃⁻¹ N_i = 0 for levels 2, 3, 4."""
    d, J_bal, J, _ = _setup(robot, pin_data, seed)
    J_aug = J_bal
    for k in (*get_variant(name).order, "pose"):
        N = projector(J_aug, M_t_inv(d))
        scale = np.linalg.norm(J_aug @ M_t_inv(d))
        assert np.abs(J_aug @ M_t_inv(d) @ N).max() < IDENTITY_REL * scale * 1e2, k  # cond(Λ⁻¹) ~ 1e2
        assert np.abs(N @ N - N).max() < 1e-8
        J_aug = np.vstack([J_aug, J[k]])


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["int_over_com", "com_over_int"])
def test_task_columns_equal_the_explicit_projectors(robot, pin_data, seed, name):
    """task_columns applies every N_i to its vector with one shared factorization: it must equal
    N_i J_iᵀ F_i with the explicit projectors of eq. (3), level by level."""
    d, J_bal, J, F = _setup(robot, pin_data, seed)
    variant = get_variant(name)
    r, tau_after = task_columns(variant, d, len(J_bal), F)
    J_aug = J_bal
    for k in (*variant.order, "pose"):
        w = J[k].T @ F[k]
        slow = projector(J_aug, M_t_inv(d)) @ w
        assert np.linalg.norm(r[k] - slow) < IDENTITY_REL * 1e2 * np.linalg.norm(w), k
        J_aug = np.vstack([J_aug, J[k]])
    assert not tau_after.any()


@pytest.mark.parametrize("seed", SEEDS)
def test_hro_null_projector_annihilates_balancing_and_interaction(robot, pin_data, seed):
    d, J_bal, J, F = _setup(robot, pin_data, seed)
    J_theta = np.vstack([J_bal, J["int"]])[:, 6:]
    N = null_projector_joint(J_theta)
    assert np.abs(J_theta @ N).max() < IDENTITY_REL * 1e2
    assert np.abs(N @ J_theta.T).max() < IDENTITY_REL * 1e2
    assert np.abs(N @ N - N).max() < IDENTITY_REL * 1e2
    r, tau_after = task_columns(get_variant("hro"), d, len(J_bal), F)
    assert set(r) == {"int", "com"}  # N_4 = 0: the posture is not a column of Ξ
    np.testing.assert_allclose(r["int"], J["int"].T @ F["int"], rtol=0, atol=1e-12)  # N_2 = I
    np.testing.assert_allclose(r["com"], J["com"].T @ F["com"], rtol=0, atol=1e-12)  # N_3 = I
    np.testing.assert_allclose(tau_after, -N @ F["pose"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS[:4])
@pytest.mark.parametrize("name", list(REGISTRY))
def test_posture_column_does_positive_work_toward_the_desired_posture(robot, pin_data, seed, name):
    """Sign test (DESIGN.md §7): along a motion that keeps every higher-priority task still and
    reduces θ − θ^d, the posture's generalized force does positive work (it is a spring, not an
    anti-spring)."""
    d, J_bal, J, F = _setup(robot, pin_data, seed)
    variant = get_variant(name)
    n = robot.n
    F["pose"] = 10.0 * np.random.default_rng(seed).normal(size=n)  # τ_pose = K (θ − θ^d)
    r, tau_after = task_columns(variant, d, len(J_bal), F)
    u_pose = -r["pose"] if variant.projected else np.concatenate([np.zeros(6), tau_after])
    higher = np.vstack([J_bal, J["int"], J["com"]]) if variant.projected else np.vstack([J_bal, J["int"]])
    if not variant.projected:  # HRO's N_null is a joint-space projector: motions with the base still
        higher = np.vstack([higher, np.hstack([np.eye(6), np.zeros((6, n))])])
    P = np.eye(robot.model.nv) - np.linalg.pinv(higher) @ higher  # motions the higher tasks allow
    xi = P @ (-J["pose"].T @ F["pose"])  # toward θ^d
    assert np.linalg.norm(higher @ xi) < 1e-8 * np.linalg.norm(xi)
    assert u_pose @ xi > 1e-6 * np.linalg.norm(u_pose) * np.linalg.norm(xi)


def test_unknown_variant_lists_the_valid_ones():
    with pytest.raises(HwbcError, match="int_over_com, com_over_int, hro"):
        get_variant("int-over-com")


# -- the posture damping's regularized projector (ControllerParams.posture_damping_reg) -------------

LAM = 0.01  # the option's old default (issue 37 made 0 the default)


def _damping_only(F, tau_damp):
    """The task wrenches with the posture torque all damping part (stiffness part zero)."""
    return {**F, "pose": np.zeros_like(tau_damp), "pose_damping": tau_damp}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["int_over_com", "com_over_int"])
def test_projected_damping_column_dissipates(robot, pin_data, seed, name):
    """The damping column r_D = N_4,reg J_poseᵀ D θ̇ (control action −r_D):
    - along every motion ξ the higher-priority tasks allow (their rows J ξ = 0), its power is
      −ξᵀ r_D = −D |θ̇|² (θ̇ = ξ's joints), the same as the exact projector's;
    - for any θ̇, the joint acceleration it alone produces, θ̈ = −J_pose M̃⁻¹ r_D, decelerates:
      θ̇ᵀ θ̈ ≤ 0, and at least as much as with the exact N_4 (the regularization only adds damping,
      along the interaction task's range where N_4 removes it)."""
    d, J_bal, J, F = _setup(robot, pin_data, seed)
    variant = get_variant(name)
    D = ControllerParams().gains.D_pose
    Mi = M_t_inv(d)
    higher = np.vstack([J_bal, *(J[k] for k in variant.order)])
    P = np.eye(robot.model.nv) - np.linalg.pinv(higher) @ higher
    xi = P @ np.random.default_rng(seed).normal(size=robot.model.nv)
    assert np.linalg.norm(higher @ xi) < 1e-8 * np.linalg.norm(xi)
    r, _ = task_columns(variant, d, len(J_bal), _damping_only(F, D * xi[6:]), LAM)
    power = -xi @ r["pose"]
    assert power < 0
    assert abs(power + D * xi[6:] @ xi[6:]) < IDENTITY_REL * 1e2 * D * xi[6:] @ xi[6:]

    theta_dot = d.xi[6:]  # a general joint velocity: every task moves
    r_reg, _ = task_columns(variant, d, len(J_bal), _damping_only(F, D * theta_dot), LAM)
    r_exact, _ = task_columns(variant, d, len(J_bal), _damping_only(F, D * theta_dot), 0.0)
    dec_reg = theta_dot @ (-J["pose"] @ Mi @ r_reg["pose"])
    dec_exact = theta_dot @ (-J["pose"] @ Mi @ r_exact["pose"])
    tol = IDENTITY_REL * 1e2 * abs(D * theta_dot @ J["pose"] @ Mi @ J["pose"].T @ theta_dot)
    assert dec_exact <= tol
    assert dec_reg <= dec_exact + tol
    assert dec_reg < dec_exact - 1e3 * tol  # the regularization acts (it damps the interaction range)


@pytest.mark.parametrize("seed", SEEDS)
def test_hro_damping_torque_dissipates(robot, pin_data, seed):
    """HRO's damping part −N_null,reg D θ̇: θ̇ᵀ τ_D ≤ θ̇ᵀ (−N_null D θ̇) ≤ 0 for any θ̇
    (J_θᵀ (J_θ J_θᵀ + E)⁻¹ J_θ ≤ J_θᵀ (J_θ J_θᵀ)⁻¹ J_θ ≤ I for E ≥ 0)."""
    d, J_bal, J, F = _setup(robot, pin_data, seed)
    D = ControllerParams().gains.D_pose
    theta_dot = d.xi[6:]
    hro = get_variant("hro")
    _, tau_reg = task_columns(hro, d, len(J_bal), _damping_only(F, D * theta_dot), LAM)
    _, tau_exact = task_columns(hro, d, len(J_bal), _damping_only(F, D * theta_dot), 0.0)
    tol = IDENTITY_REL * 1e2 * D * theta_dot @ theta_dot
    assert theta_dot @ tau_exact <= tol
    assert theta_dot @ tau_reg <= theta_dot @ tau_exact + tol
    assert theta_dot @ tau_reg < theta_dot @ tau_exact - 1e3 * tol
    J_theta = np.vstack([J_bal, J["int"]])[:, 6:]
    n_bal = len(J_bal)
    N_reg = regularized_null_projector_joint(J_theta, np.arange(n_bal, n_bal + len(J["int"])), LAM)
    assert rel_err(tau_reg, -N_reg @ (D * theta_dot)) < IDENTITY_REL


@pytest.mark.parametrize("seed", SEEDS[:4])
@pytest.mark.parametrize("name", list(REGISTRY))
def test_damping_column_vanishes_at_rest(robot, pin_data, seed, name):
    """θ̇ = 0: the columns with the regularized damping projector are the paper's (λ = 0)."""
    d, J_bal, _, F = _setup(robot, pin_data, seed)
    variant = get_variant(name)
    F = {**F, "pose_damping": np.zeros(robot.n)}
    r_reg, tau_reg = task_columns(variant, d, len(J_bal), F, LAM)
    r_exact, tau_exact = task_columns(variant, d, len(J_bal), F, 0.0)
    assert set(r_reg) == set(r_exact)
    for k in r_exact:
        np.testing.assert_allclose(r_reg[k], r_exact[k], rtol=1e-14, atol=0, err_msg=k)
    np.testing.assert_allclose(tau_reg, tau_exact, rtol=1e-14, atol=0)


def _tick_columns(robot, name, reg, q, v):
    """Tick a controller with posture_damping_reg = reg; return (its r, tau_after, τ, dynamics, reference)."""
    ctrl = Controller(robot, name, ControllerParams(posture_damping_reg=reg))
    ref = ctrl.capture_reference(q)
    ref = Reference(ref.x_c, ref.R_c, ref.hands, ref.theta + 0.05)  # a nonzero posture stiffness part
    res = ctrl.tick(q, v, ref)
    _, r, _, tau_after = ctrl.qp_inputs()
    return r, tau_after, res.tau, res.dyn, ref


@pytest.mark.parametrize("name", list(REGISTRY))
def test_tick_without_regularization_is_the_papers_exact_projection(robot, name):
    """posture_damping_reg = 0: the tick projects the whole τ_pose = K_pose (θ − θ^d) + D_pose θ̇
    with the exact N_4 (eq. 3), or N_null (eq. 21) for HRO."""
    rng = np.random.default_rng(3)
    q = robot.q_stand.copy()
    q[7:] += rng.uniform(-0.05, 0.05, robot.n)
    v = 0.3 * rng.normal(size=robot.model.nv)
    r, tau_after, _, d, ref = _tick_columns(robot, name, 0.0, q, v)
    g = ControllerParams().gains
    tau_pose = g.K_pose * (q[7:] - ref.theta) + g.D_pose * v[6:]
    variant = get_variant(name)
    J_bal = d.J_t_stack[: 6 * len(robot.contacts)]
    J_int = d.J_t_stack[len(J_bal) :]
    J_com = np.eye(6, robot.model.nv)
    if variant.projected:
        J_aug = np.vstack([J_bal, *({"int": J_int, "com": J_com}[k] for k in variant.order)])
        slow = projector(J_aug, M_t_inv(d)) @ np.concatenate([np.zeros(6), tau_pose])
        assert rel_err(r["pose"], slow) < 1e-10
    else:
        slow = -null_projector_joint(np.vstack([J_bal, J_int])[:, 6:]) @ tau_pose
        assert rel_err(tau_after, slow) < 1e-10
    _, _, tau_default, _, _ = _tick_columns(robot, name, LAM, q, v)
    _, _, tau_paper, _, _ = _tick_columns(robot, name, 0.0, q, v)
    assert rel_err(tau_default, tau_paper) > 1e-6  # moving: the regularized damping differs


@pytest.mark.parametrize("name", list(REGISTRY))
def test_tick_at_rest_is_unchanged_by_the_regularization(robot, name):
    """θ̇ = 0 (the whole state at rest): the regularized controller's τ (λ = 0.01) is the exact one's (λ = 0)."""
    rng = np.random.default_rng(4)
    q = robot.q_stand.copy()
    q[7:] += rng.uniform(-0.05, 0.05, robot.n)
    v = np.zeros(robot.model.nv)
    _, _, tau_default, _, _ = _tick_columns(robot, name, LAM, q, v)
    _, _, tau_paper, _, _ = _tick_columns(robot, name, 0.0, q, v)
    assert rel_err(tau_default, tau_paper) < 1e-12
