"""MuJoCo plant (DESIGN.md §9): torque control at 1 kHz, disturbances on the plant only, measured
contact wrenches in the contact frames, and fall detection that ends a run with a reason.

The controller never reads this module's data except through the state mapping (model/state.py).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from numba import njit

from hwbc_cli.errors import SimulationError
from hwbc_cli.model.constants import CONTROL_DT
from hwbc_cli.model.contacts import ContactSet
from hwbc_cli.model.robot import Robot
from hwbc_cli.plant.disturbances import Disturbance
from hwbc_cli.plant.falls import FallCheck, FallLimits
from hwbc_cli.plant.interface import Sensor, TorqueChannel, apply_model_error
from hwbc_cli.plant.params import PlantParams


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _all_finite(x):  # pragma: no cover (compiled)
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _scatter(out, idx, x):  # pragma: no cover (compiled)
    """out[idx] = x: compiled, the tick's actuator write costs no fancy-index assignment."""
    for i in range(x.shape[0]):
        out[idx[i]] = x[i]


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _body_wrenches(
    out, sites, bodies, roots, cfrc_ext, subtree_com, xfrc, xipos, site_xpos, site_xmat
):  # pragma: no cover (compiled)
    """Plant.contact_wrenches from MuJoCo's arrays after mj_rnePostConstraint: per contact k the
    external force on its body (cfrc_ext: torque about the root's subtree CoM c, force; in W) less
    what the plant applies (xfrc_applied: force, torque at the body's CoM), as (force; moment about
    the site's origin o) in the site's frame: m_o = m_c + (c − o) × f, then Rᵀ. The operations of
    the reference in plain floats, in its order."""
    for k in range(sites.shape[0]):
        s, b = sites[k], bodies[k]
        tx, ty, tz = cfrc_ext[b, 0], cfrc_ext[b, 1], cfrc_ext[b, 2]
        fx, fy, fz = cfrc_ext[b, 3], cfrc_ext[b, 4], cfrc_ext[b, 5]
        cx, cy, cz = subtree_com[roots[k], 0], subtree_com[roots[k], 1], subtree_com[roots[k], 2]
        ax, ay, az, ux, uy, uz = xfrc[b, 0], xfrc[b, 1], xfrc[b, 2], xfrc[b, 3], xfrc[b, 4], xfrc[b, 5]
        if ax != 0.0 or ay != 0.0 or az != 0.0 or ux != 0.0 or uy != 0.0 or uz != 0.0:
            rx, ry, rz = xipos[b, 0] - cx, xipos[b, 1] - cy, xipos[b, 2] - cz
            fx, fy, fz = fx - ax, fy - ay, fz - az
            tx, ty, tz = (
                tx - ux - (ry * az - rz * ay),
                ty - uy - (rz * ax - rx * az),
                tz - uz - (rx * ay - ry * ax),
            )
        rx, ry, rz = cx - site_xpos[s, 0], cy - site_xpos[s, 1], cz - site_xpos[s, 2]
        mx, my, mz = tx + (ry * fz - rz * fy), ty + (rz * fx - rx * fz), tz + (rx * fy - ry * fx)
        r = site_xmat[s]  # row-major R: W ← site
        o = 6 * k
        out[o + 0] = r[0] * fx + r[3] * fy + r[6] * fz
        out[o + 1] = r[1] * fx + r[4] * fy + r[7] * fz
        out[o + 2] = r[2] * fx + r[5] * fy + r[8] * fz
        out[o + 3] = r[0] * mx + r[3] * my + r[6] * mz
        out[o + 4] = r[1] * mx + r[4] * my + r[7] * mz
        out[o + 5] = r[2] * mx + r[5] * my + r[8] * mz


class Plant:
    """One MuJoCo simulation of a robot's scene. Time t = 0 at reset()."""

    def __init__(
        self,
        robot: Robot,
        disturbances: Sequence[Disturbance] = (),
        plant: PlantParams | None = None,
        control_dt: float = CONTROL_DT,
        contacts: ContactSet | None = None,
        fall_limits: FallLimits | None = None,
    ) -> None:
        """disturbances: on the plant only (plant/disturbances.py). plant: joint friction of the
        simulated robot. contacts: whose wrenches are measured, and of those the ones on the floor
        (Contact.floor) must stay there (default: the robot's contact set)."""
        self.robot = robot
        self.model = copy.deepcopy(robot.mj_model)  # plant-only changes stay out of the robot
        plant = plant or PlantParams()
        self.params = plant
        dofs = robot.state_map.dof_idx
        self.model.dof_damping[dofs] = plant.joint_damping
        self.model.dof_frictionloss[dofs] = plant.joint_friction
        self.model.dof_armature[dofs] += plant.joint_armature
        apply_model_error(self.model, plant.model_error)
        self.data = mujoco.MjData(self.model)
        self.disturbances = tuple(disturbances)
        self._apply = [d.bind(self.model, robot.site_ids) for d in self.disturbances]
        self.substeps = max(1, round(control_dt / self.model.opt.timestep))
        self.contacts = contacts or robot.contacts
        sites = [robot.site_ids[c] for c in self.contacts.names]
        self._contact_sites = sites
        self._contact_bodies = [int(self.model.site_bodyid[s]) for s in sites]
        self._slot_of_body = {body: k for k, body in enumerate(self._contact_bodies)}
        # connect and weld equalities push on bodies, so MuJoCo's external body force includes them;
        # joint and tendon ones act in joint space
        cartesian = (int(mujoco.mjtEq.mjEQ_CONNECT), int(mujoco.mjtEq.mjEQ_WELD))
        self._cartesian_equality = bool(np.isin(self.model.eq_type, cartesian).any())
        self._geom_body = self.model.geom_bodyid.tolist()
        self._c6 = np.zeros(6)  # mj_contactForce's output
        self._sites = np.array(sites, dtype=np.int64)
        self._bodies = np.array(self._contact_bodies, dtype=np.int64)
        self._roots = np.array(self.model.body_rootid[self._bodies], dtype=np.int64)  # their subtree CoMs
        # only the contacts on the floor must stay there: a hand lifting off its support is no fall
        floor = [(c.name, s) for c, s in zip(self.contacts, sites, strict=True) if c.floor]
        self.falls = FallCheck(fall_limits or FallLimits(), robot.state_map.free_qpos, floor)
        self._torque = TorqueChannel(plant.torque, len(dofs), control_dt)
        self._tau_shape = (len(robot.state_map.act_idx),)
        # views of self.data's arrays for the per-tick calls (the bindings make a new view per access)
        self._ctrl, self._qpos, self._qvel = self.data.ctrl, self.data.qpos, self.data.qvel
        d = self.data
        self._wrench_arrays = (d.cfrc_ext, d.subtree_com, d.xfrc_applied, d.xipos, d.site_xpos, d.site_xmat)
        self._act_idx = np.ascontiguousarray(robot.state_map.act_idx, dtype=np.int64)
        self._ideal_sensors = not plant.sensing.active
        self._sensor = Sensor(plant.sensing, robot.state_map)
        self._t0 = 0.0

    @property
    def t(self) -> float:
        return float(self.data.time) - self._t0

    def reset(self, qpos: np.ndarray, qvel: np.ndarray, t0: float = 0.0) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self._t0 = float(self.data.time) - t0
        self.falls.start(self.data)

    @property
    def qpos(self) -> np.ndarray:
        """data.qpos, a live view (made once: each access of the bindings' attribute makes a new one)."""
        return self._qpos

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The true (qpos, qvel)."""
        return self.data.qpos.copy(), self.data.qvel.copy()

    def measured_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) as the controller's sensors report it (plant.sensing; the true state if off)."""
        return self._sensor(self.data.qpos.copy(), self.data.qvel.copy())

    def measured_pin_state(self) -> tuple[np.ndarray, np.ndarray]:
        """measured_state in pinocchio's (q, v) (new arrays): the control loop's read, without the
        copies of qpos and qvel when the sensors are ideal (to_pin gathers into new arrays anyway)."""
        qpos, qvel = (self._qpos, self._qvel) if self._ideal_sensors else self.measured_state()
        return self.robot.state_map.to_pin(qpos, qvel)

    def step(self, tau: np.ndarray) -> None:
        """Apply joint torques (pinocchio joint order) for one control period.

        A non-finite torque never reaches MuJoCo: SimulationError, and the plant is left untouched."""
        tau = np.asarray(tau, dtype=float)
        # checked before the torque channel, which keeps state (lag, delay) that a bad τ would spoil
        if tau.shape != self._tau_shape or not _all_finite(tau):
            bad = [
                j for j, x in zip(self.robot.joint_names, np.ravel(tau), strict=False) if not np.isfinite(x)
            ]
            raise SimulationError(
                f"refused joint torques at t = {self.t:.3f} s: "
                + (f"non-finite for {', '.join(bad)}" if bad else f"shape {tau.shape}")
            )
        _scatter(self._ctrl, self._act_idx, self._torque(tau) if self._torque.active else tau)
        if self._apply:  # loads and pushes add to xfrc_applied; nothing else writes it
            self.data.xfrc_applied[:] = 0.0
            t = self.t
            for apply in self._apply:
                apply(self.data, t)
        for _ in range(self.substeps):
            mujoco.mj_step(self.model, self.data)

    def contact_wrenches(self) -> np.ndarray:
        """Measured wrench of the environment on each contact, (force; moment) in its contact frame
        at the frame's origin. Stacked in the order of the contact set: (6ψ,).

        From MuJoCo's external force on each contact body (mj_rnePostConstraint: one C call, all
        contacts of the body summed) less what the plant applies itself (xfrc_applied, a load on a
        foot); with connect or weld equalities, which that force would include, contact by contact
        (`contact_wrenches_by_contact`, equal to round-off). One compiled pass (`_body_wrenches`) over
        views of MuJoCo's arrays made once: this runs for every logged row."""
        if self._cartesian_equality:
            return self.contact_wrenches_by_contact()
        mujoco.mj_rnePostConstraint(self.model, self.data)  # cfrc_ext: (torque about c, force) in W
        out = np.empty(6 * len(self._contact_sites))
        _body_wrenches(out, self._sites, self._bodies, self._roots, *self._wrench_arrays)
        return out

    def contact_wrenches_by_contact(self) -> np.ndarray:
        """contact_wrenches summed contact by contact (mj_contactForce of each contact touching a
        contact body): the reference, and the way with equality constraints."""
        m, d = self.model, self.data
        n = d.ncon
        acc = [[0.0] * 6 for _ in self._contact_sites]  # per contact: force, moment about W's origin
        if n:
            con, c6, slot = d.contact, self._c6, self._slot_of_body
            geoms, frames, points = con.geom[:n].tolist(), con.frame[:n].tolist(), con.pos[:n].tolist()
            for i in range(n):
                s1, s2 = slot.get(self._geom_body[geoms[i][0]]), slot.get(self._geom_body[geoms[i][1]])
                if s1 is None and s2 is None:
                    continue
                mujoco.mj_contactForce(m, d, i, c6)
                c0, c1, c2 = c6[:3].tolist()  # Python floats: numpy scalars cost ~10x per operation
                r = frames[i]  # rows: the contact axes in W; the force of geom1 on geom2 is rᵀ c
                fx, fy, fz = (
                    c0 * r[0] + c1 * r[3] + c2 * r[6],
                    c0 * r[1] + c1 * r[4] + c2 * r[7],
                    c0 * r[2] + c1 * r[5] + c2 * r[8],
                )
                px, py, pz = points[i]
                w = (fx, fy, fz, py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx)
                for k, sign in ((s2, 1.0), (s1, -1.0)):  # on geom2's body +f, on geom1's body -f
                    if k is not None:
                        a = acc[k]
                        for j in range(6):
                            a[j] += sign * w[j]
        out = np.zeros(6 * len(acc))
        for k, (site, a) in enumerate(zip(self._contact_sites, acc, strict=True)):
            if any(a):
                out[6 * k : 6 * k + 6] = self._in_site_frame(site, a, (0.0, 0.0, 0.0))
        return out

    def _in_site_frame(self, site: int, w: Sequence[float], point: Sequence[float]) -> tuple[float, ...]:
        """A wrench (force; moment about `point`), both in W, as (force; moment about the site's
        origin) in the site's frame: m_o = m_p + (p − o) × f, then Rᵀ. Plain floats."""
        fx, fy, fz, tx, ty, tz = w
        ox, oy, oz = self.data.site_xpos[site].tolist()
        rx, ry, rz = point[0] - ox, point[1] - oy, point[2] - oz
        mx, my, mz = tx + (ry * fz - rz * fy), ty + (rz * fx - rx * fz), tz + (rx * fy - ry * fx)
        r = self.data.site_xmat[site].tolist()  # row-major R: W ← site; out = Rᵀ w
        return (
            r[0] * fx + r[3] * fy + r[6] * fz, r[1] * fx + r[4] * fy + r[7] * fz, r[2] * fx + r[5] * fy + r[8] * fz,
            r[0] * mx + r[3] * my + r[6] * mz, r[1] * mx + r[4] * my + r[7] * mz, r[2] * mx + r[5] * my + r[8] * mz,
        )  # fmt: skip

    def fall_reason(self) -> str | None:
        """Why the robot counts as fallen now, or None (plant/falls.py)."""
        return self.falls.reason(self.data)

    def settings(self) -> dict[str, Any]:
        """The contact-relevant simulation settings, for run.json (DESIGN.md §9)."""
        m = self.model
        return {
            "timestep": float(m.opt.timestep),
            "integrator": mujoco.mjtIntegrator(m.opt.integrator).name,
            "cone": mujoco.mjtCone(m.opt.cone).name,
            "impratio": float(m.opt.impratio),
            "foot_geoms": [
                {"name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or str(g), "condim": int(m.geom_condim[g]),
                 "friction": m.geom_friction[g].tolist(), "solref": m.geom_solref[g].tolist(),
                 "solimp": m.geom_solimp[g].tolist()}
                for g in range(m.ngeom) if m.geom_contype[g] & 1 and m.geom_bodyid[g] != 0
            ],
        }  # fmt: skip
