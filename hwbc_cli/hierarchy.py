"""Null-space projectors and the task mapping Ξ for a variant (eq. 3, 10, Table I, eq. 21).

All quantities are in CoM coordinates ξ (dynamics.py). Only F_bal is unknown to the QP, so the
other columns of Ξ are applied to their known wrenches: r_k = N_k J_kᵀ F_k, with each projector
applied to its vector (N w = w − J_augᵀ Λ J_aug M̃⁻¹ w, Λ = (J_aug M̃⁻¹ J_augᵀ)⁻¹ by Cholesky).

A variant is data: the order of the interaction ("int") and CoM ("com") tasks on levels 2 and 3,
and whether the levels are decoupled by dynamically consistent projectors (the paper's
hierarchy) or not (HRO: N_2 = N_3 = I, N_4 = 0, the posture added after the QP through N_null).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.blas import dtrsm as _trsm
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dpotrs as _potrs

from .errors import HwbcError
from .params import VARIANTS


@dataclass(frozen=True)
class Variant:
    name: str
    label: str  # the paper's legend name
    order: tuple[str, str]  # tasks on levels 2 and 3
    projected: bool  # True: eq. (3) projectors; False: HRO (eq. 20/21)


REGISTRY: dict[str, Variant] = {
    "int_over_com": Variant("int_over_com", "Hierarchy (Int. over CoM)", ("int", "com"), True),
    "com_over_int": Variant("com_over_int", "Hierarchy (CoM over Int.)", ("com", "int"), True),
    "hro": Variant("hro", "HRO-approach", ("int", "com"), False),
}
assert tuple(REGISTRY) == VARIANTS


def get_variant(name: str) -> Variant:
    if name not in REGISTRY:
        raise HwbcError(f"unknown variant '{name}' (valid: {', '.join(REGISTRY)})")
    return REGISTRY[name]


def projector(J_aug: np.ndarray, M_t_inv: np.ndarray) -> np.ndarray:
    """Explicit N = I − J_augᵀ (J_aug M̃⁻¹ J_augᵀ)⁻¹ J_aug M̃⁻¹, eq. (3). (6+n, 6+n); for tests."""
    JMi = J_aug @ M_t_inv
    return np.eye(M_t_inv.shape[0]) - J_aug.T @ np.linalg.inv(JMi @ J_aug.T) @ JMi


def null_projector_joint(J_theta: np.ndarray) -> np.ndarray:
    """N_null of eq. (21): I − J_θ⁺ J_θ, the orthogonal projector onto the joint motions that move
    no balancing or interaction frame (J_θ: joint columns of [J_bal; J_int] in CoM coordinates).
    It is symmetric, so N_null J_θᵀ = 0: the added torque exerts no static wrench on those frames."""
    n = J_theta.shape[1]
    return np.eye(n) - J_theta.T @ np.linalg.solve(J_theta @ J_theta.T, J_theta)


def task_columns(
    variant: Variant,
    J_bal: np.ndarray,
    J: dict[str, np.ndarray],
    F: dict[str, np.ndarray],
    M_t_inv: np.ndarray,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The known columns of Ξ F (eq. 10) and the torque added after the QP (eq. 21).

    J, F: task Jacobians/wrenches keyed "int", "com", "pose" (J["pose"] = [0 I]).
    Returns r = {k: N_k J_kᵀ F_k} (each (6+n,)) and tau_after (n,): zero for the hierarchical
    variants; −N_null τ_pose for HRO (the sign makes the posture a spring toward θ^d, see the
    README's deviations: the paper prints +).

    One factorization serves every level: J_aug,i is a leading row block of
    J_all = [J_bal; J_2; J_3], so Λ_i⁻¹ = J_aug,i M̃⁻¹ J_aug,iᵀ is a leading principal block of
    J_all M̃⁻¹ J_allᵀ = L Lᵀ and its Cholesky factor is the leading block L_i of L. Forward
    substitution with L gives L_i⁻¹ b for every level at once; zeroing the rows below m_i and
    back-substituting with Lᵀ gives Λ_i (J_aug,i M̃⁻¹ w_i) padded with zeros.
    """
    n = M_t_inv.shape[0] - 6
    w = [J[k].T @ F[k] for k in variant.order]
    if not variant.projected:
        J_theta = np.vstack([J_bal, J["int"]])[:, 6:]
        tau = F["pose"]
        c, info = _potrf(J_theta @ J_theta.T, lower=1)
        y, info2 = _potrs(c, J_theta @ tau, lower=1)
        if info or info2:
            raise np.linalg.LinAlgError("J_θ J_θᵀ is not positive definite (HRO null space)")
        return dict(zip(variant.order, w, strict=True)), J_theta.T @ y - tau
    k2, k3 = variant.order
    J_all = np.concatenate([J_bal, J[k2], J[k3]])
    m_1, m_2 = len(J_bal), len(J_bal) + len(J[k2])  # rows of J_aug on levels 2 and 3
    W = np.empty((6 + n, 3))
    W[:, 0], W[:, 1] = w
    W[:6, 2] = 0.0
    W[6:, 2] = F["pose"]  # J_poseᵀ τ_pose
    P = J_all @ M_t_inv
    L, info = _potrf(P @ J_all.T, lower=1, clean=0)
    if info:
        raise np.linalg.LinAlgError("J_aug M̃⁻¹ J_augᵀ is not positive definite")
    # potrf succeeded, so L has a positive diagonal: plain triangular solves (trsm) suffice.
    Z = _trsm(1.0, L, P @ W, lower=1)
    Z[m_1:, 0] = 0.0
    Z[m_2:, 1] = 0.0
    Y = _trsm(1.0, L, Z, lower=1, trans_a=1, overwrite_b=1)
    R = W - J_all.T @ Y
    return {k2: R[:, 0], k3: R[:, 1], "pose": R[:, 2]}, np.zeros(n)
