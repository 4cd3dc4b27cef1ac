"""Null-space projectors and the task mapping Ξ for a variant (eq. 3, 10, Table I, eq. 21).

All quantities are in CoM coordinates ξ (dynamics.py). Only F_bal is unknown to the QP, so the
other columns of Ξ are applied to their known wrenches: r_k = N_k J_kᵀ F_k, with each projector
applied to its vector (N w = w − J_augᵀ Λ J_aug M̃⁻¹ w, Λ = (J_aug M̃⁻¹ J_augᵀ)⁻¹ by Cholesky).

A variant is data (variants.py): the order of the interaction ("int") and CoM ("com") tasks on levels 2 and 3,
and whether the levels are decoupled by dynamically consistent projectors (the paper's
hierarchy) or not (HRO: N_2 = N_3 = I, N_4 = 0, the posture added after the QP through N_null).
"""

from __future__ import annotations

import numpy as np

from hwbc_cli.control import kernels
from hwbc_cli.control.dynamics import ComDynamics
from hwbc_cli.control.variants import Variant


def task_columns(
    variant: Variant, d: ComDynamics, n_bal: int, F: dict[str, np.ndarray], damping_reg: float = 0.0
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The known columns of Ξ F (eq. 10) and the torque added after the QP (eq. 21).

    d: the configuration's dynamics; its frames are the balancing frames (the first n_bal rows of
    d.J_t_stack), then the interaction frames. F: the task wrenches keyed "int", "com", "pose", and
    optionally "pose_damping": the posture torque is F["pose"] + F["pose_damping"], of which
    F["pose"] (the controller's stiffness part K_pose (θ − θ^d)) goes through the paper's exact
    projector and F["pose_damping"] (D_pose θ̇) through the projector regularized in the
    interaction rows by damping_reg = λ (ControllerParams.posture_damping_reg; 0: exact too).
    Returns r = {k: N_k J_kᵀ F_k} (each (6+n,)) and tau_after (n,): zero for the hierarchical
    variants; −N_null τ_pose for HRO (the sign makes the posture a spring toward θ^d, see the
    README's deviations: the paper prints +). N_null = I − J_θ⁺ J_θ, the orthogonal projector onto
    the joint motions that move no balancing or interaction frame (kernels.null_space_torque).

    One factorization serves every level: J_aug,i is a leading row block of
    J_all = [J_bal; J_2; J_3], so Λ_i⁻¹ = J_aug,i M̃⁻¹ J_aug,iᵀ is a leading principal block of
    J_all M̃⁻¹ J_allᵀ = L Lᵀ and its Cholesky factor is the leading block L_i of L. Forward
    substitution with L gives L_i⁻¹ b for every level at once; zeroing the rows below m_i and
    back-substituting with Lᵀ gives Λ_i (J_aug,i M̃⁻¹ w_i) padded with zeros. The products are
    formed in pinocchio's coordinates, K M⁻¹ Kᵀ = J̃ M̃⁻¹ J̃ᵀ, from the sparse factor M = Lᵀ D L
    (d.M_factor), so neither M̃⁻¹ nor M⁻¹ is formed (kernels.hierarchy_columns).

    The damping part (λ > 0): r["pose"] = N_4 J_poseᵀ F["pose"] + N_4,reg J_poseᵀ F["pose_damping"],
    N_4,reg = I − J_allᵀ (J_all M̃⁻¹ J_allᵀ + E)⁻¹ J_all M̃⁻¹ with E = λ · diag(J_all M̃⁻¹ J_allᵀ) on
    the interaction rows and 0 on the balancing and CoM rows (one more Cholesky factor, of E + L Lᵀ).
    It is exact with respect to those rows and lets the posture damping act, weakened, along the
    interaction task's range, where the exact N_4 removes it: the arms' weak directions (σ_min of the
    arm Jacobian ~0.05-0.15) get almost no damping from the hand task (∝ σ_min²) and, on a
    frictionless plant, resonate (ControllerParams.posture_damping_reg). For HRO, likewise:
    tau_after = −N_null F["pose"] − N_null,reg F["pose_damping"], N_null,reg = I − J_θᵀ (J_θ J_θᵀ + E)⁻¹ J_θ.
    Both regularized projections are dissipative: θ̇ᵀ N_null,reg θ̇ ≥ 0, and uᵀ M̃⁻¹ N_4,reg u ≥ 0
    (E ≥ 0 makes the subtracted term smaller than the exact projector's); tests/control/test_hierarchy.py.
    """
    n = len(d.xi) - 6
    n_int = len(F["int"])
    lam = float(damping_reg)
    tau_damp = F["pose_damping"] if "pose_damping" in F else np.zeros(n)
    if not variant.projected:
        J_t = d.J_t_stack[: n_bal + n_int]
        tau_after, ok = kernels.null_space_torque(J_t, F["pose"], tau_damp, n_bal, n_bal + n_int, lam)
        if not ok:
            raise np.linalg.LinAlgError("J_θ J_θᵀ is not positive definite (HRO null space)")
        w_com = np.zeros(6 + n)
        w_com[:6] = F["com"]  # J_c = [I 0]
        return {"int": J_t[n_bal:].T @ F["int"], "com": w_com}, tau_after
    k2, k3 = variant.order
    # J̃_k = K_k T⁻¹ with K_int the interaction frames' rows of d.J_stack and K_com = T₆
    R, ok = kernels.hierarchy_columns(
        d.J_stack, n_bal, n_int, k2 == "int", d.T6, d.T_inv6, d.mass_matrix(), d.parent, F[k2], F[k3],
        F["pose"], tau_damp, lam,
    )  # fmt: skip
    if not ok:
        raise np.linalg.LinAlgError("M or J_aug M̃⁻¹ J_augᵀ is not positive definite")
    return {k2: R[:, 0], k3: R[:, 1], "pose": R[:, 2]}, np.zeros(n)
