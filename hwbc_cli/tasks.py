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


def _body_moment(R: np.ndarray, R_d: np.ndarray, L: np.ndarray) -> list[float]:
    """m_b = 2 (η I − [ε]×) L ε, written out on floats (np.cross costs ~15 µs on 3-vectors)."""
    x, y, z, eta = pin.Quaternion(R_d.T @ R).coeffs().tolist()  # of R_dᵀ R: coeffs (x, y, z, w)
    if eta < 0.0:
        x, y, z, eta = -x, -y, -z, -eta
    l_x, l_y, l_z = L.tolist()
    a, b, c = l_x * x, l_y * y, l_z * z  # L ε
    return [2.0 * (eta * a - y * c + z * b), 2.0 * (eta * b - z * a + x * c), 2.0 * (eta * c - x * b + y * a)]


def rotation_moment(R: np.ndarray, R_d: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Gradient of V = 2 εᵀ L ε as a moment in W. R, R_d: (3,3); L: (3,) diagonal in the frame's axes."""
    return R @ np.array(_body_moment(R, R_d, L))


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
    F = np.empty(6)
    F[:3] = K * (p - p_d) + D * twist[:3]
    F[3:] = R @ (np.array(_body_moment(R, R_d, L)) + B * (twist[3:] @ R))  # R (m_b + B Rᵀ ω)
    return F


def posture_torque(
    theta: np.ndarray, theta_dot: np.ndarray, theta_d: np.ndarray, K: float, D: float
) -> np.ndarray:
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇ (a restoring joint torque; applied as −τ_pose)."""
    return K * (theta - theta_d) + D * theta_dot
