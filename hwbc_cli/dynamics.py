"""Dynamics in CoM coordinates, eq. (9) of the paper (DESIGN.md §5).

ξ = (ẋ_c, ω_c, θ̇) ∈ R^{6+n}: CoM velocity in W, angular velocity of the base (hip) frame in W,
joint velocities. With pinocchio's v (base twist in the base frame), ξ = T v with

    T = [ J_com ; [0 R 0] ; [0 0 I_n] ],

and M̃ = T⁻ᵀ M T⁻¹, g̃ = T⁻ᵀ g, M̃⁻¹ = T M⁻¹ Tᵀ, J̃_k = J_k T⁻¹, J_c = [I_6 0], J_pose = [0 I_n].
Frame Jacobians J_k are LOCAL_WORLD_ALIGNED: (linear velocity of the frame origin, angular
velocity), both in W axes. Placements follow pinocchio's oMf ("frame f in the world o").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .robot import Robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass
class ComDynamics:
    """One configuration's quantities in CoM coordinates. Frame dicts are keyed by frame name."""

    x_c: np.ndarray  # (3,) CoM position in W
    R_c: np.ndarray  # (3,3) orientation of frame C (= base orientation) in W
    xi: np.ndarray  # (6+n,) ξ = T v
    T: np.ndarray
    T_inv: np.ndarray
    M_t: np.ndarray  # M̃
    M_t_inv: np.ndarray  # M̃⁻¹
    g_t: np.ndarray  # g̃
    p: dict[str, np.ndarray]  # frame origin in W
    R: dict[str, np.ndarray]  # frame orientation in W
    J_t: dict[str, np.ndarray]  # J̃_k (6, 6+n)
    twist: dict[str, np.ndarray]  # (v, ω) of the frame in W axes


def com_transform(J_com: np.ndarray, R_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T and T⁻¹ (closed form). J_com: (3, 6+n), R_base: base orientation in W."""
    nv = J_com.shape[1]
    T = np.eye(nv)
    T[:3] = J_com
    T[3:6, :6] = 0.0
    T[3:6, 3:6] = R_base
    # ẋ_c = A_l v_lin + A_a ω_b + A_θ θ̇ with A_l = R_base (CoM moves with the base translation).
    A_l_inv = np.linalg.inv(J_com[:, :3])
    T_inv = np.eye(nv)
    T_inv[:3, :3] = A_l_inv
    T_inv[:3, 3:6] = -A_l_inv @ J_com[:, 3:6] @ R_base.T
    T_inv[:3, 6:] = -A_l_inv @ J_com[:, 6:]
    T_inv[3:6, 3:6] = R_base.T
    return T, T_inv


def compute(robot: Robot, data: pin.Data, q: np.ndarray, v: np.ndarray) -> ComDynamics:
    """All CoM-coordinate quantities at (q, v), for the robot's sole and hand frames."""
    model = robot.model
    pin.forwardKinematics(model, data, q, v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J_com = pin.jacobianCenterOfMass(model, data, q, False)
    x_c = data.com[0].copy()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    M_inv = pin.computeMinverse(model, data, q)
    M_inv = np.triu(M_inv) + np.triu(M_inv, 1).T
    g = pin.computeGeneralizedGravity(model, data, q)

    R_base = data.oMi[1].rotation.copy()
    T, T_inv = com_transform(J_com, R_base)
    M_t = T_inv.T @ M @ T_inv
    M_t_inv = T @ M_inv @ T.T
    g_t = T_inv.T @ g

    p, R, J_t, twist = {}, {}, {}, {}
    for name, fid in robot.frame_ids.items():
        oMf = data.oMf[fid]
        p[name] = oMf.translation.copy()
        R[name] = oMf.rotation.copy()
        J = pin.getFrameJacobian(model, data, fid, LWA)
        J_t[name] = J @ T_inv
        twist[name] = J @ v
    return ComDynamics(
        x_c=x_c, R_c=R_base, xi=T @ v, T=T, T_inv=T_inv, M_t=M_t, M_t_inv=M_t_inv, g_t=g_t,
        p=p, R=R, J_t=J_t, twist=twist,
    )  # fmt: skip
