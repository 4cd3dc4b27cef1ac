"""Dynamics in CoM coordinates, eq. (9) of the paper (DESIGN.md §5).

ξ = (ẋ_c, ω_c, θ̇) ∈ R^{6+n}: CoM velocity in W, angular velocity of the base (hip) frame in W,
joint velocities. With pinocchio's v (base twist in the base frame), ξ = T v with

    T = [ J_com ; [0 R 0] ; [0 0 I_n] ],

and M̃ = T⁻ᵀ M T⁻¹, g̃ = T⁻ᵀ g, M̃⁻¹ = T M⁻¹ Tᵀ, J̃_k = J_k T⁻¹, J_c = [I_6 0], J_pose = [0 I_n].
Frame Jacobians J_k are LOCAL_WORLD_ALIGNED: (linear velocity of the frame origin, angular
velocity), both in W axes. Placements follow pinocchio's oMf ("frame f in the world o").

The controller needs neither M̃ nor M̃⁻¹: the hierarchy works with M⁻¹ and T (hierarchy.py). The
explicit M̃, M̃⁻¹ and g̃ that the tests check the identities with are in tests/reference.py.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from hwbc_cli.control import kernels
from hwbc_cli.model.robot import Robot


@dataclass(eq=False)
class ComDynamics:
    """One configuration's quantities in CoM coordinates. Frame dicts are keyed like robot.frame_ids."""

    x_c: np.ndarray  # (3,) CoM position in W
    R_c: np.ndarray  # (3,3) orientation of frame C (= base orientation) in W
    xi: np.ndarray  # (6+n,) ξ = T v
    T: np.ndarray
    T_inv: np.ndarray
    M_inv: np.ndarray  # M⁻¹ in pinocchio coordinates
    frames: tuple[str, ...]  # row-block order of the stacks below
    H: np.ndarray  # (len(frames), 4, 4): the frame placements oMf (origin and orientation in W)
    twists: np.ndarray  # (6 · len(frames),): the frame twists (v, ω) in W axes, stacked
    J_t_stack: np.ndarray  # (6 · len(frames), 6+n): the J̃_k stacked
    J_stack: np.ndarray  # the same frames' Jacobians J_k in pinocchio coordinates (J̃_k = J_k T⁻¹)

    # Per-frame views of the stacks, keyed by frame name (formed on first use: the controller
    # indexes the stacks, the runner reads p and R at its sample rate).
    @cached_property
    def p(self) -> dict[str, np.ndarray]:
        """Frame origin in W."""
        return dict(zip(self.frames, self.H[:, :3, 3], strict=True))

    @cached_property
    def R(self) -> dict[str, np.ndarray]:
        """Frame orientation in W (views of R_stack)."""
        return dict(zip(self.frames, self.R_stack, strict=True))

    @cached_property
    def twist(self) -> dict[str, np.ndarray]:
        """(v, ω) of the frame origin in W axes."""
        return dict(zip(self.frames, self.twists.reshape(-1, 6), strict=True))

    @cached_property
    def J_t(self) -> dict[str, np.ndarray]:
        """J̃_k (6, 6+n), views of J_t_stack."""
        return dict(zip(self.frames, self.J_t_stack.reshape(len(self.frames), 6, -1), strict=True))

    @property
    def R_stack(self) -> np.ndarray:
        """(len(frames), 3, 3): the frame orientations stacked (a view of H)."""
        return self.H[:, :3, :3]


def compute(
    robot: Robot, data: pin.Data, q: np.ndarray, v: np.ndarray, timing: dict[str, float] | None = None
) -> ComDynamics:
    """All CoM-coordinate quantities at (q, v), for the robot's frames (robot.frame_ids: the
    contacts, then the hands; keyed by contact name and role).

    timing, if given, receives the seconds spent in pinocchio ("pinocchio") and after ("com_coords").
    """
    t0 = time.perf_counter()
    model = robot.model
    pin.computeJointJacobians(model, data, q)  # forward kinematics + joint Jacobians
    pin.updateFramePlacements(model, data)
    J_com = pin.jacobianCenterOfMass(model, data, False)  # uses the kinematics above
    x_c = data.com[0].copy()
    # pinocchio ≥ 3 fills both triangles of M⁻¹ (tests/control/test_fast_path.py checks it).
    M_inv = pin.computeMinverse(model, data, q)
    frame_ids = robot.frame_ids
    oMf = data.oMf
    H = np.array([oMf[fid].homogeneous for fid in frame_ids.values()])  # (k, 4, 4) oMf
    J_joint = data.J
    t1 = time.perf_counter()

    J, R_base, T, T_inv, J_t_stack, twists, xi = kernels.com_coordinates(
        J_joint, H, robot.frame_support, J_com, q, v
    )
    d = ComDynamics(
        x_c=x_c, R_c=R_base, xi=xi, T=T, T_inv=T_inv, M_inv=M_inv, frames=tuple(frame_ids), H=H,
        twists=twists, J_t_stack=J_t_stack, J_stack=J,
    )  # fmt: skip
    if timing is not None:
        timing["pinocchio"], timing["com_coords"] = t1 - t0, time.perf_counter() - t1
    return d
