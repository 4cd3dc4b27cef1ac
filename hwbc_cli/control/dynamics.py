"""Dynamics in CoM coordinates, eq. (9) of the paper (DESIGN.md §5).

ξ = (ẋ_c, ω_c, θ̇) ∈ R^{6+n}: CoM velocity in W, angular velocity of the base (hip) frame in W,
joint velocities. With pinocchio's v (base twist in the base frame), ξ = T v with

    T = [ J_com ; [0 R 0] ; [0 0 I_n] ],

and M̃ = T⁻ᵀ M T⁻¹, g̃ = T⁻ᵀ g, M̃⁻¹ = T M⁻¹ Tᵀ, J̃_k = J_k T⁻¹, J_c = [I_6 0], J_pose = [0 I_n].
Frame Jacobians J_k are LOCAL_WORLD_ALIGNED: (linear velocity of the frame origin, angular
velocity), both in W axes. Placements follow pinocchio's oMf ("frame f in the world o").

The controller needs neither M̃ nor M̃⁻¹, nor M⁻¹: the hierarchy works with the sparse factor
M = Lᵀ D L of the joint-space inertia and the first six rows of T and T⁻¹ (hierarchy.py,
kernels.mass_factor), and M is formed (crba) only when the hierarchy asks for it: HRO never does. The explicit M̃, M̃⁻¹ and g̃ that the tests
check the identities with are in tests/reference.py.

Per tick the pinocchio passes are (`kinematics`) the joint Jacobians with the forward kinematics
(for the hierarchical variants: crba in the WORLD convention, which forms them on its way to M), the
frame placements and the CoM Jacobian (with the CoM). Everything after them is one compiled call,
kernels.tick_kernel, which reads pinocchio's storage in place (`PinocchioViews`) and writes a per-tick
buffer that the tick's ComDynamics are views of (`TickBuffer`). `compute` is the same arithmetic for
one configuration, as separate kernels, for readers and tests.
"""

from __future__ import annotations

import ctypes
import time
import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from hwbc_cli.control import kernels
from hwbc_cli.model.robot import Robot


def dof_parents(model: pin.Model) -> np.ndarray:
    """(nv,) int64: each velocity's parent velocity in the kinematic tree (−1 for the root): the
    previous dof of its joint, or the last dof of the parent joint. The sparsity of M's factor."""
    parent = np.full(model.nv, -1, dtype=np.int64)
    for j in range(1, model.njoints):
        i0, p = model.idx_vs[j], model.parents[j]
        parent[i0] = model.idx_vs[p] + model.nvs[p] - 1 if p > 0 else -1
        parent[i0 + 1 : i0 + model.nvs[j]] = np.arange(i0, i0 + model.nvs[j] - 1)
    return parent


class PinocchioViews:
    """numpy views of one pin.Data's storage that the tick's kernel reads, made once per Data:
    oMf as an (nframes, 12) array (per frame the rotation column-major, then the translation: the
    layout of pinocchio's SE3 in its std::vector, checked here), the joint Jacobians data.J and the
    CoM data.com[0]; and the model's dof parents. If the layout check fails (another pinocchio
    build), oMf is copied frame by frame each tick instead (`placements`)."""

    def __init__(self, model: pin.Model, data: pin.Data, frame_ids: np.ndarray) -> None:
        self.frame_ids = frame_ids
        self.J = data.J
        self.com = data.com[0]
        self.parent = dof_parents(model)
        self.oMf: np.ndarray | None = None
        nf = model.nframes
        r0, r1, t0 = data.oMf[0].rotation, data.oMf[min(1, nf - 1)].rotation, data.oMf[0].translation
        base = r0.ctypes.data
        if (
            nf > 1
            and r1.ctypes.data - base == 96
            and t0.ctypes.data - base == 72
            and r0.strides == (8, 24)
            and not r0.flags["OWNDATA"]
        ):
            raw = np.frombuffer((ctypes.c_double * (12 * nf)).from_address(base), dtype=float).reshape(nf, 12)
            fid = int(frame_ids[-1])
            if np.array_equal(
                raw[fid, :9].reshape(3, 3, order="F"), data.oMf[fid].rotation
            ) and np.array_equal(raw[fid, 9:], data.oMf[fid].translation):
                self.oMf = raw

    def placements(self, data: pin.Data) -> np.ndarray:
        """oMf of data (this Data) as (nframes, 12): the view, or a copy of the frames the tick reads."""
        if self.oMf is not None:
            return self.oMf
        oMf = data.oMf
        raw = np.zeros((len(oMf), 12))
        for fid in self.frame_ids:
            raw[fid, :9] = oMf[fid].rotation.ravel(order="F")
            raw[fid, 9:] = oMf[fid].translation
        return raw


# id(data) → (weak reference to data, its views). Not a WeakKeyDictionary: pin.Data's == compares
# the whole workspace (~100 µs). The views do not keep data alive (eigenpy's views have no base):
# the entry goes when data does.
_VIEWS: dict[int, tuple[weakref.ref[pin.Data], PinocchioViews]] = {}


def views(robot: Robot, data: pin.Data) -> PinocchioViews:
    """The PinocchioViews of data (made on first use)."""
    key = id(data)
    entry = _VIEWS.get(key)
    if entry is not None and entry[0]() is data:
        return entry[1]
    fids = np.array(list(robot.frame_ids.values()), dtype=np.int64)
    v = PinocchioViews(robot.model, data, fids)
    _VIEWS[key] = (weakref.ref(data, lambda _, key=key, table=_VIEWS: table.pop(key, None)), v)  # type: ignore[misc]
    return v


@dataclass(eq=False)
class ComDynamics:
    """One configuration's quantities in CoM coordinates. Frame dicts are keyed like robot.frame_ids."""

    x_c: np.ndarray  # (3,) CoM position in W
    R_c: np.ndarray  # (3,3) orientation of frame C (= base orientation) in W
    xi: np.ndarray  # (6+n,) ξ = T v
    T6: np.ndarray  # (6, 6+n): the first six rows of T (T is I below them)
    T_inv6: np.ndarray  # (6, 6+n): the first six rows of T⁻¹ (likewise)
    frames: tuple[str, ...]  # row-block order of the stacks below
    H: np.ndarray  # (len(frames), 4, 4): the frame placements oMf (origin and orientation in W)
    twists: np.ndarray  # (6 · len(frames),): the frame twists (v, ω) in W axes, stacked
    J_t_stack: np.ndarray  # (6 · len(frames), 6+n): the J̃_k stacked
    J_stack: np.ndarray  # the same frames' Jacobians J_k in pinocchio coordinates (J̃_k = J_k T⁻¹)
    robot: Robot
    data: pin.Data  # pinocchio workspace for M_factor (crba recomputes its kinematics from q)
    q: np.ndarray
    parent: np.ndarray  # (nv,) dof parents (dof_parents)

    @cached_property
    def T(self) -> np.ndarray:
        """T (6+n, 6+n)."""
        T = np.eye(len(self.xi))
        T[:6] = self.T6
        return T

    @cached_property
    def T_inv(self) -> np.ndarray:
        """T⁻¹ (6+n, 6+n)."""
        T_inv = np.eye(len(self.xi))
        T_inv[:6] = self.T_inv6
        return T_inv

    def mass_matrix(self) -> np.ndarray:
        """M at q from crba: its upper triangle is what kernels.mass_factor reads. A view of data's
        storage, valid until data's next crba (kernels.hierarchy_columns factors it at once)."""
        return pin.crba(self.robot.model, self.data, self.q)

    @cached_property
    def M_factor(self) -> np.ndarray:
        """M = Lᵀ D L (kernels.mass_factor: D on the diagonal, L below; empty if M is not positive
        definite), as the hierarchy forms it."""
        return kernels.mass_factor(self.mass_matrix(), self.parent)

    @cached_property
    def M_inv(self) -> np.ndarray:
        """M⁻¹ in pinocchio coordinates, from M_factor (the tick never forms it)."""
        return kernels.mass_inverse(self.M_factor, self.parent)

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


def kinematics(
    robot: Robot, data: pin.Data, q: np.ndarray, with_M: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """The pinocchio passes every tick reads, into data: forward kinematics with the joint Jacobians,
    the frame placements, the CoM and its Jacobian; with_M, also M. Returns (J_com, M or None).

    With M it is one pass: crba in the WORLD convention computes the placements and the joint
    Jacobians on its way (the same data.J, bit for bit, as computeJointJacobians) and M from them,
    instead of computeJointJacobians and a LOCAL crba that runs the kinematics again (~2 µs less)."""
    model = robot.model
    M = None
    if with_M:
        M = pin.crba(model, data, q, pin.Convention.WORLD)  # also forward kinematics + joint Jacobians
    else:
        pin.computeJointJacobians(model, data, q)  # forward kinematics + joint Jacobians
    pin.updateFramePlacements(model, data)
    return pin.jacobianCenterOfMass(model, data, False), M  # uses the kinematics above; also data.com


class TickBuffer:
    """The layout of kernels.tick_kernel's per-tick buffer for one robot and contact set, and the
    ComDynamics of a filled buffer (views of it, made when asked for: the runner reads them at its
    sample rate, the controller not at all)."""

    def __init__(self, robot: Robot, n_contacts: int, n_int: int) -> None:
        self.robot, self.nv, self.k = robot, robot.model.nv, len(robot.frame_ids)
        self.frames = tuple(robot.frame_ids)
        self.off = kernels.tick_layout(self.nv, self.k, n_int, 6 * n_contacts)
        self.size = int(self.off[-1])
        o = [int(x) for x in self.off]
        self.F_bal, self.tau = slice(o[14], o[15]), slice(o[15], o[16])
        self.frame_index = {f: i for i, f in enumerate(self.frames)}
        self._o = o

    def poses(self, buf: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_c, R_c, H) of a filled buffer, views: what a logger reads, without a ComDynamics
        (H[frame_index[name]] is a frame's placement)."""
        o, k = self._o, self.k
        return buf[o[0] : o[1]], buf[o[1] : o[2]].reshape(3, 3), buf[o[5] : o[6]].reshape(k, 4, 4)

    def dynamics(self, buf: np.ndarray, data: pin.Data, q: np.ndarray, parent: np.ndarray) -> ComDynamics:
        """The ComDynamics of a filled buffer (views of it) at q (kept by the caller)."""
        o, nv, k = self._o, self.nv, self.k
        x_c, R_c, H = self.poses(buf)
        return ComDynamics(
            x_c=x_c, R_c=R_c, xi=buf[o[2] : o[3]],
            T6=buf[o[3] : o[4]].reshape(6, nv), T_inv6=buf[o[4] : o[5]].reshape(6, nv), frames=self.frames,
            H=H, twists=buf[o[6] : o[7]],
            J_stack=buf[o[7] : o[8]].reshape(6 * k, nv), J_t_stack=buf[o[8] : o[9]].reshape(6 * k, nv),
            robot=self.robot, data=data, q=q, parent=parent,
        )  # fmt: skip

    def parts(self, buf: np.ndarray) -> dict[str, np.ndarray]:
        """The task wrenches and torques of a filled buffer (views): F_int, F_c, τ_pose,K, τ_pose,D, τ_after."""
        o = self._o
        names = ("F_int", "F_c", "tau_stiff", "tau_damp", "tau_after")
        return {name: buf[o[9 + i] : o[10 + i]] for i, name in enumerate(names)}


def compute(
    robot: Robot, data: pin.Data, q: np.ndarray, v: np.ndarray, timing: dict[str, float] | None = None
) -> ComDynamics:
    """All CoM-coordinate quantities at (q, v), for the robot's frames (robot.frame_ids: the
    contacts, then the hands; keyed by contact name and role). M's factor is formed on first use.

    timing, if given, receives the seconds spent in pinocchio ("pinocchio") and after ("com_coords").
    """
    t0 = time.perf_counter()
    pv = views(robot, data)
    J_com, _ = kinematics(robot, data, q)
    t1 = time.perf_counter()
    H, J, x_c, R_base, T6, T_inv6, J_t_stack, twists, xi = kernels.com_coordinates(
        pv.J, pv.placements(data), pv.frame_ids, robot.frame_support, J_com, pv.com, q, v
    )
    d = ComDynamics(
        x_c=x_c, R_c=R_base, xi=xi, T6=T6, T_inv6=T_inv6, frames=tuple(robot.frame_ids), H=H,
        twists=twists, J_t_stack=J_t_stack, J_stack=J, robot=robot, data=data, q=q.copy(), parent=pv.parent,
    )  # fmt: skip
    if timing is not None:
        timing["pinocchio"], timing["com_coords"] = t1 - t0, time.perf_counter() - t1
    return d
