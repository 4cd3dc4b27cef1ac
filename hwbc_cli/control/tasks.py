"""Task wrenches (DESIGN.md §6): compliances giving F_int, F_c and τ_pose.

Every task wrench is a restoring wrench F = ∂V/∂x + D ẋ; the control action is −Jᵀ F (eq. 7).
Wrenches are (force; moment) in W axes. The rotational compliance is potential-based on the
unit quaternion (η, ε) of R_dᵀ R (η ≥ 0): V = 2 εᵀ L ε, whose gradient moment in the body frame
is m_b = 2 (η I − [ε]×) L ε, so L (and the damping B) are expressed in the frame's own axes;
for small errors m_b ≈ L φ with φ = log₃(R_dᵀ R). The arithmetic is kernels.cartesian_wrench and
kernels.posture_torque_parts; tests/reference.py holds them as plain numpy for the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hwbc_cli.control import kernels
from hwbc_cli.control.dynamics import ComDynamics
from hwbc_cli.control.params import ControllerParams, com_damping


@dataclass
class Reference:
    """Desired poses at one instant: CoM frame C, each interaction frame (by role), the posture."""

    x_c: np.ndarray
    R_c: np.ndarray
    hands: dict[str, tuple[np.ndarray, np.ndarray]]  # role → (p_d, R_d)
    theta: np.ndarray


def gain_rows(K: ArrayLike, D: ArrayLike, L: ArrayLike, B: ArrayLike) -> np.ndarray:
    """The compliance gains as the (4, 3) array the kernel takes: rows K, D, L, B."""
    return np.array([K, D, L, B], dtype=float).reshape(4, 3)


class Tasks:
    """F_int (the interaction frames stacked), F_c and τ_pose of one tick, τ_pose in two parts:
    the stiffness part K_pose (θ − θ^d) and the damping part D_pose θ̇ (τ_pose is their sum). The
    hierarchy projects them differently if ControllerParams.posture_damping_reg > 0 (hierarchy.py).
    F_int includes the arm damping floor (ControllerParams.arm_damping_floor, docs/DESIGN.md §6).

    The interaction frames are the rows of the ComDynamics stacks after the first n_bal frames,
    in the order of `hands` (roles)."""

    def __init__(self, params: ControllerParams, mass: float, n_bal: int, hands: tuple[str, ...]) -> None:
        g = params.gains
        self.hand_gains = gain_rows(g.K_hand, g.D_hand, g.L_hand, g.B_hand)
        self.com_gains = gain_rows(g.K_c, com_damping(params, mass), g.L_c, g.B_c)
        self.pose_gains = (float(g.K_pose), float(g.D_pose))
        # δ of the interaction task's arm damping floor (docs/DESIGN.md §6): arm_damping_floor · D_pose
        self.arm_floor = float(params.arm_damping_floor) * float(g.D_pose)
        self.n_bal, self.hands = n_bal, hands

    def wrenches(
        self, d: ComDynamics, ref: Reference, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(F_int, F_c, τ_pose,K, τ_pose,D): τ_pose,K = K_pose (θ − θ^d), τ_pose,D = D_pose θ̇."""
        F_int = np.empty(6 * len(self.hands))
        H, tw = d.H, d.twists
        for i, role in enumerate(self.hands):
            k = self.n_bal + i
            p_d, R_d = ref.hands[role]
            kernels.cartesian_wrench(
                H[k, :3, 3], H[k, :3, :3], tw[6 * k : 6 * k + 6], p_d, R_d, self.hand_gains,
                F_int[6 * i : 6 * i + 6],
            )  # fmt: skip
            kernels.arm_damping_floor(
                d.J_stack[6 * k : 6 * k + 6], np.arange(6, d.J_stack.shape[1]), H[k, :3, :3],
                tw[6 * k : 6 * k + 6], self.hand_gains, self.arm_floor, np.eye(6), True,
                np.empty((6, 7 + d.J_stack.shape[1])), F_int[6 * i : 6 * i + 6],
            )  # fmt: skip
        F_c = np.empty(6)
        kernels.cartesian_wrench(d.x_c, d.R_c, d.xi[:6], ref.x_c, ref.R_c, self.com_gains, F_c)
        tau_stiff, tau_damp = kernels.posture_torque_parts(q[7:], v[6:], ref.theta, *self.pose_gains)
        return F_int, F_c, tau_stiff, tau_damp
