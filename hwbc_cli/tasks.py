"""Task wrenches (DESIGN.md §6): compliances giving F_int, F_c and τ_pose.

Every task wrench is a restoring wrench F = ∂V/∂x + D ẋ; the control action is −Jᵀ F (eq. 7).
Wrenches are (force; moment) in W axes. The rotational compliance is potential-based on the
unit quaternion (η, ε) of R_dᵀ R (η ≥ 0): V = 2 εᵀ L ε, whose gradient moment in the body frame
is m_b = 2 (η I − [ε]×) L ε, so L (and the damping B) are expressed in the frame's own axes;
for small errors m_b ≈ L φ with φ = log₃(R_dᵀ R).
"""

from __future__ import annotations

import math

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


def _quat_of(e: list[list[float]]) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, η ≥ 0) of a rotation matrix (Shepperd: divide by the largest term)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = e
    tr = m00 + m11 + m22
    if tr >= max(m00, m11, m22):
        w = 0.5 * math.sqrt(1.0 + tr)
        f = 0.25 / w
        x, y, z = (m21 - m12) * f, (m02 - m20) * f, (m10 - m01) * f
    elif m00 >= m11 and m00 >= m22:
        x = 0.5 * math.sqrt(1.0 + m00 - m11 - m22)
        f = 0.25 / x
        w, y, z = (m21 - m12) * f, (m01 + m10) * f, (m02 + m20) * f
    elif m11 >= m22:
        y = 0.5 * math.sqrt(1.0 - m00 + m11 - m22)
        f = 0.25 / y
        w, x, z = (m02 - m20) * f, (m01 + m10) * f, (m12 + m21) * f
    else:
        z = 0.5 * math.sqrt(1.0 - m00 - m11 + m22)
        f = 0.25 / z
        w, x, y = (m10 - m01) * f, (m02 + m20) * f, (m12 + m21) * f
    return (x, y, z, w) if w >= 0.0 else (-x, -y, -z, -w)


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

    twist = (ṗ, ω) in W axes (LOCAL_WORLD_ALIGNED). Written out on floats: on 3-vectors every numpy
    call costs more than the arithmetic (this runs three times per controller tick).
    """
    r = R.tolist()
    e = (R_d.T @ R).tolist()
    x, y, z, eta = _quat_of(e)
    l_x, l_y, l_z = L.tolist()
    a, b, c = l_x * x, l_y * y, l_z * z  # L ε
    m = [2.0 * (eta * a - y * c + z * b), 2.0 * (eta * b - z * a + x * c), 2.0 * (eta * c - x * b + y * a)]
    v_x, v_y, v_z, w_x, w_y, w_z = twist.tolist()
    B_l = B.tolist()
    for i in range(3):  # m_b + B Rᵀ ω
        m[i] += B_l[i] * (r[0][i] * w_x + r[1][i] * w_y + r[2][i] * w_z)
    dp = (p - p_d).tolist()
    K_l, D_l = K.tolist(), D.tolist()
    return np.array([
        K_l[0] * dp[0] + D_l[0] * v_x,
        K_l[1] * dp[1] + D_l[1] * v_y,
        K_l[2] * dp[2] + D_l[2] * v_z,
        r[0][0] * m[0] + r[0][1] * m[1] + r[0][2] * m[2],
        r[1][0] * m[0] + r[1][1] * m[1] + r[1][2] * m[2],
        r[2][0] * m[0] + r[2][1] * m[1] + r[2][2] * m[2],
    ])  # fmt: skip


def posture_torque(
    theta: np.ndarray, theta_dot: np.ndarray, theta_d: np.ndarray, K: float, D: float
) -> np.ndarray:
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇ (a restoring joint torque; applied as −τ_pose)."""
    return K * (theta - theta_d) + D * theta_dot
