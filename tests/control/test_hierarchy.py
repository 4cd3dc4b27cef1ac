"""Projectors and Ξ (eq. 3, 10, 21): identities at seeded random states."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import IDENTITY_REL, N_RANDOM_STATES, random_state
from reference import M_t_inv, null_projector_joint, projector

from hwbc_cli.control import dynamics
from hwbc_cli.control.hierarchy import task_columns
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
