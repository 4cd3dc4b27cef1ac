"""Test oracles: the explicit formulas the library's fast paths are checked against.

Nothing in hwbc_cli imports this module. Each function is the textbook form of what the controller
computes another way (factorized, compiled, applied to vectors instead of formed as matrices).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hwbc_cli.control import kernels
from hwbc_cli.control.dynamics import ComDynamics
from hwbc_cli.control.tasks import gain_rows
from hwbc_cli.control.wrench_qp import WrenchProblem, WrenchQP, WrenchSolution
from hwbc_cli.model.robot import Robot

# -- dynamics (DESIGN.md §5) -------------------------------------------------------------------------


def M_t_inv(d: ComDynamics) -> np.ndarray:
    """M̃⁻¹ = T M⁻¹ Tᵀ."""
    return d.T @ d.M_inv @ d.T.T


def mass_matrix(robot: Robot, q: np.ndarray) -> np.ndarray:
    """M in pinocchio coordinates (both triangles)."""
    M = pin.crba(robot.model, robot.model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def M_t(robot: Robot, d: ComDynamics, q: np.ndarray) -> np.ndarray:
    """M̃ = T⁻ᵀ M T⁻¹."""
    return d.T_inv.T @ mass_matrix(robot, q) @ d.T_inv


def g_t(robot: Robot, d: ComDynamics, q: np.ndarray) -> np.ndarray:
    """g̃ = T⁻ᵀ g."""
    return d.T_inv.T @ pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)


# -- hierarchy (eq. 3, 21) ---------------------------------------------------------------------------


def projector(J_aug: np.ndarray, M_t_inv: np.ndarray) -> np.ndarray:
    """Explicit N = I − J_augᵀ (J_aug M̃⁻¹ J_augᵀ)⁻¹ J_aug M̃⁻¹, eq. (3). (6+n, 6+n)."""
    JMi = J_aug @ M_t_inv
    return np.eye(M_t_inv.shape[0]) - J_aug.T @ np.linalg.inv(JMi @ J_aug.T) @ JMi


def null_projector_joint(J_theta: np.ndarray) -> np.ndarray:
    """N_null of eq. (21): I − J_θ⁺ J_θ, the orthogonal projector onto the joint motions that move
    no balancing or interaction frame (J_θ: joint columns of [J_bal; J_int] in CoM coordinates).
    It is symmetric, so N_null J_θᵀ = 0: the added torque exerts no static wrench on those frames."""
    n = J_theta.shape[1]
    return np.eye(n) - J_theta.T @ np.linalg.solve(J_theta @ J_theta.T, J_theta)


def regularized_projector(J_aug: np.ndarray, M_t_inv: np.ndarray, rows: np.ndarray, lam: float) -> np.ndarray:
    """Explicit N_reg = I − J_augᵀ (J_aug M̃⁻¹ J_augᵀ + E)⁻¹ J_aug M̃⁻¹, E = λ · diag(J_aug M̃⁻¹ J_augᵀ)
    on `rows` (the interaction task's) and 0 elsewhere: the projector of the posture damping
    (ControllerParams.posture_damping_reg; λ = 0 is `projector`)."""
    JMi = J_aug @ M_t_inv
    S = JMi @ J_aug.T
    E = np.zeros(len(S))
    E[rows] = lam * np.diag(S)[rows]
    return np.eye(M_t_inv.shape[0]) - J_aug.T @ np.linalg.inv(S + np.diag(E)) @ JMi


def regularized_null_projector_joint(J_theta: np.ndarray, rows: np.ndarray, lam: float) -> np.ndarray:
    """HRO's N_null,reg = I − J_θᵀ (J_θ J_θᵀ + E)⁻¹ J_θ, E = λ · diag(J_θ J_θᵀ) on `rows` (the
    interaction task's): the joint-space projector of the posture damping (λ = 0: N_null)."""
    S = J_theta @ J_theta.T
    E = np.zeros(len(S))
    E[rows] = lam * np.diag(S)[rows]
    return np.eye(J_theta.shape[1]) - J_theta.T @ np.linalg.inv(S + np.diag(E)) @ J_theta


# -- tasks (DESIGN.md §6) ----------------------------------------------------------------------------


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def quat_of(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, η ≥ 0) of a rotation matrix."""
    return kernels.quat_of(np.asarray(R, dtype=float))  # type: ignore[no-any-return]


def cartesian_wrench(p, R, twist, p_d, R_d, K, D, L, B) -> np.ndarray:
    """Cartesian compliance F = (K (p − p_d) + D ṗ ; R m_b + R B Rᵀ ω), in W (the controller's kernel)."""
    out = np.empty(6)
    kernels.cartesian_wrench(p, R, twist, p_d, R_d, gain_rows(K, D, L, B), out)
    return out


def rotation_moment(R: np.ndarray, R_d: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Gradient of V = 2 εᵀ L ε as a moment in W. R, R_d: (3,3); L: (3,) diagonal in the frame's axes."""
    zero = np.zeros(3)
    return cartesian_wrench(zero, R, np.zeros(6), zero, R_d, zero, zero, L, zero)[3:]


def posture_torque(theta, theta_dot, theta_d, K: float, D: float) -> np.ndarray:
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇."""
    return kernels.posture_torque(theta, theta_dot, theta_d, K, D)  # type: ignore[no-any-return]


def arm_damping_floor(
    J_theta: np.ndarray, D_i: np.ndarray, floor: float, sigma_guard: float = 0.01
) -> np.ndarray:
    """ΔD_i of the interaction task's arm damping floor (docs/DESIGN.md §6) from the SVD of the hand's
    joint Jacobian J_θ = U Σ Vᵀ (6 × n): ΔD = U diag(e) Uᵀ, e_k = max(0, δ / max(σ_k, σ_g)² − u_kᵀ D_i u_k);
    D_i (6 × 6) the hand's Table II damping diag(D, R B Rᵀ)."""
    U, sig, _ = np.linalg.svd(J_theta, full_matrices=True)
    sig = np.concatenate([sig, np.zeros(6 - len(sig))])
    d = np.einsum("ak,ab,bk->k", U, D_i, U)
    e = np.maximum(0.0, floor / np.maximum(sig, sigma_guard) ** 2 - d)
    return (U * e) @ U.T


# -- wrench QP ---------------------------------------------------------------------------------------

TORO_CONTACTS = dict(mu=0.4, f_min=50.0, x_min=-0.07, x_max=0.13, y_min=-0.045, y_max=0.045)
_CACHE: dict[tuple, WrenchQP] = {}


def solve(
    problem: WrenchProblem,
    backend: str = "qpoases",
    friction: str = "pyramid",
    soft_order: tuple[str, ...] | None = None,
    soft_weight_base: float | None = None,
) -> WrenchSolution:
    """The staged solver of eq. (11)-(17) cold on one problem (a WrenchQP per size, cached)."""
    key = (problem.n_contacts, problem.n_joints, tuple(sorted(problem.r_tasks)), backend, friction,
           soft_order, soft_weight_base)  # fmt: skip
    if key not in _CACHE:
        _CACHE[key] = WrenchQP(*key[:3], backend, friction, soft_order, soft_weight_base)
    return _CACHE[key].solve(problem)
