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

from . import kernels
from .dynamics import ComDynamics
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
    variant: Variant, d: ComDynamics, n_bal: int, F: dict[str, np.ndarray]
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The known columns of Ξ F (eq. 10) and the torque added after the QP (eq. 21).

    d: the configuration's dynamics; its frames are the balancing frames (the first n_bal rows of
    d.J_t_stack), then the interaction frames. F: the task wrenches keyed "int", "com", "pose".
    Returns r = {k: N_k J_kᵀ F_k} (each (6+n,)) and tau_after (n,): zero for the hierarchical
    variants; −N_null τ_pose for HRO (the sign makes the posture a spring toward θ^d, see the
    README's deviations: the paper prints +).

    One factorization serves every level: J_aug,i is a leading row block of
    J_all = [J_bal; J_2; J_3], so Λ_i⁻¹ = J_aug,i M̃⁻¹ J_aug,iᵀ is a leading principal block of
    J_all M̃⁻¹ J_allᵀ = L Lᵀ and its Cholesky factor is the leading block L_i of L. Forward
    substitution with L gives L_i⁻¹ b for every level at once; zeroing the rows below m_i and
    back-substituting with Lᵀ gives Λ_i (J_aug,i M̃⁻¹ w_i) padded with zeros. The products are
    formed in pinocchio's coordinates, K M⁻¹ Kᵀ = J̃ M̃⁻¹ J̃ᵀ, so M̃⁻¹ is never formed
    (kernels.hierarchy_columns).
    """
    n = d.T.shape[0] - 6
    n_int = len(F["int"])
    if not variant.projected:
        J_t = d.J_t_stack[: n_bal + n_int]
        tau_after, ok = kernels.null_space_torque(J_t, F["pose"])
        if not ok:
            raise np.linalg.LinAlgError("J_θ J_θᵀ is not positive definite (HRO null space)")
        w_com = np.zeros(6 + n)
        w_com[:6] = F["com"]  # J_c = [I 0]
        return {"int": J_t[n_bal:].T @ F["int"], "com": w_com}, tau_after
    K = {"int": d.J_stack[n_bal : n_bal + n_int], "com": d.T[:6]}  # J̃_k = K_k T⁻¹
    k2, k3 = variant.order
    K_all = np.concatenate([d.J_stack[:n_bal], K[k2], K[k3]])
    m_1, m_2 = n_bal, n_bal + len(K[k2])  # rows of J_aug on levels 2 and 3
    R, ok = kernels.hierarchy_columns(K_all, m_1, m_2, d.M_inv, d.T_inv, F[k2], F[k3], F["pose"])
    if not ok:
        raise np.linalg.LinAlgError("J_aug M̃⁻¹ J_augᵀ is not positive definite")
    return {k2: R[:, 0], k3: R[:, 1], "pose": R[:, 2]}, np.zeros(n)
