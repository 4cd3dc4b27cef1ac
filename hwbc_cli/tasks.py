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
    gains = (K.tolist(), D.tolist(), L.tolist(), B.tolist())
    return np.array(wrench_floats(p, R, twist, p_d, R_d, gains))


def wrench_floats(
    p: np.ndarray,
    R: np.ndarray,
    twist: np.ndarray,
    p_d: np.ndarray,
    R_d: np.ndarray,
    gains: tuple[list[float], list[float], list[float], list[float]],
) -> list[float]:
    """`cartesian_wrench` as 6 floats, the gains (K, D, L, B) given as lists (the controller keeps them)."""
    r = R.tolist()
    x, y, z, eta = _quat_of((R_d.T @ R).tolist())
    K_l, D_l, (l_x, l_y, l_z), B_l = gains
    a, b, c = l_x * x, l_y * y, l_z * z  # L ε
    v_x, v_y, v_z, w_x, w_y, w_z = twist.tolist()
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r
    m_0 = 2.0 * (eta * a - y * c + z * b) + B_l[0] * (r00 * w_x + r10 * w_y + r20 * w_z)  # m_b + B Rᵀ ω
    m_1 = 2.0 * (eta * b - z * a + x * c) + B_l[1] * (r01 * w_x + r11 * w_y + r21 * w_z)
    m_2 = 2.0 * (eta * c - x * b + y * a) + B_l[2] * (r02 * w_x + r12 * w_y + r22 * w_z)
    p_x, p_y, p_z = p.tolist()
    d_x, d_y, d_z = p_d.tolist()
    return [
        K_l[0] * (p_x - d_x) + D_l[0] * v_x,
        K_l[1] * (p_y - d_y) + D_l[1] * v_y,
        K_l[2] * (p_z - d_z) + D_l[2] * v_z,
        r00 * m_0 + r01 * m_1 + r02 * m_2,
        r10 * m_0 + r11 * m_1 + r12 * m_2,
        r20 * m_0 + r21 * m_1 + r22 * m_2,
    ]


def posture_torque(
    theta: np.ndarray, theta_dot: np.ndarray, theta_d: np.ndarray, K: float, D: float
) -> np.ndarray:
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇ (a restoring joint torque; applied as −τ_pose)."""
    return K * (theta - theta_d) + D * theta_dot
