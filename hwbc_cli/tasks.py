"""Task wrenches (DESIGN.md §6): compliances giving F_int, F_c and τ_pose.

Every task wrench is a restoring wrench F = ∂V/∂x + D ẋ; the control action is −Jᵀ F (eq. 7).
Wrenches are (force; moment) in W axes. The rotational compliance is potential-based on the
unit quaternion (η, ε) of R_dᵀ R (η ≥ 0): V = 2 εᵀ L ε, whose gradient moment in the body frame
is m_b = 2 (η I − [ε]×) L ε, so L (and the damping B) are expressed in the frame's own axes;
for small errors m_b ≈ L φ with φ = log₃(R_dᵀ R).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_moment(R: np.ndarray, R_d: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Gradient of V = 2 εᵀ L ε as a moment in W. R, R_d: (3,3); L: (3,) diagonal in the frame's axes."""
    quat = pin.Quaternion(R_d.T @ R)  # coeffs (x, y, z, w)
    c = quat.coeffs()
    eta, eps = c[3], c[:3].copy()
    if eta < 0.0:
        eta, eps = -eta, -eps
    m_b = 2.0 * (eta * (L * eps) - np.cross(eps, L * eps))
    return R @ m_b


def cartesian_wrench(
    p: np.ndarray,
    R: np.ndarray,
    twist: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    K: np.ndarray,
    D: np.ndarray,
    L: np.ndarray,
    B: np.ndarray,
) -> np.ndarray:
    """Cartesian compliance F = (K (p − p_d) + D ṗ ; ∂V_rot + R B Rᵀ ω), in W. K, D in W axes, L, B in R's axes.

    twist = (ṗ, ω) in W axes (LOCAL_WORLD_ALIGNED).
    """
    f = K * (p - p_d) + D * twist[:3]
    m = rotation_moment(R, R_d, L) + R @ (B * (R.T @ twist[3:]))
    return np.concatenate([f, m])


def posture_torque(
    theta: np.ndarray, theta_dot: np.ndarray, theta_d: np.ndarray, K: float, D: float
) -> np.ndarray:
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇ (a restoring joint torque; applied as −τ_pose)."""
    return K * (theta - theta_d) + D * theta_dot
