"""Task wrenches (DESIGN.md §6): compliances giving F_int, F_c and τ_pose.

Every task wrench is a restoring wrench F = ∂V/∂x + D ẋ; the control action is −Jᵀ F (eq. 7).
Wrenches are (force; moment) in W axes. The rotational compliance is potential-based on the
unit quaternion (η, ε) of R_dᵀ R (η ≥ 0): V = 2 εᵀ L ε, whose gradient moment in the body frame
is m_b = 2 (η I − [ε]×) L ε, so L (and the damping B) are expressed in the frame's own axes;
for small errors m_b ≈ L φ with φ = log₃(R_dᵀ R).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import kernels


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def quat_of(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, η ≥ 0) of a rotation matrix (Shepperd: divide by the largest term)."""
    return kernels.quat_of(np.asarray(R, dtype=float))  # type: ignore[no-any-return]


def rotation_moment(R: np.ndarray, R_d: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Gradient of V = 2 εᵀ L ε as a moment in W. R, R_d: (3,3); L: (3,) diagonal in the frame's axes."""
    zero = np.zeros(3)
    return cartesian_wrench(zero, R, np.zeros(6), zero, R_d, zero, zero, L, zero)[3:]


def gain_rows(K: ArrayLike, D: ArrayLike, L: ArrayLike, B: ArrayLike) -> np.ndarray:
    """The compliance gains as the (4, 3) array the kernel takes: rows K, D, L, B."""
    return np.array([K, D, L, B], dtype=float).reshape(4, 3)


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

    twist = (ṗ, ω) in W axes (LOCAL_WORLD_ALIGNED). The rotational part is R m_b with
    m_b = 2 (η I − [ε]×) L ε (compiled: kernels.cartesian_wrench; the controller calls it directly
    with its gains kept as `gain_rows`).
    """
    out = np.empty(6)
    kernels.cartesian_wrench(p, R, twist, p_d, R_d, gain_rows(K, D, L, B), out)
    return out


def posture_torque(
    theta: np.ndarray, theta_dot: np.ndarray, theta_d: np.ndarray, K: float, D: float
) -> np.ndarray:
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇ (a restoring joint torque; applied as −τ_pose)."""
    return kernels.posture_torque(theta, theta_dot, theta_d, K, D)  # type: ignore[no-any-return]
