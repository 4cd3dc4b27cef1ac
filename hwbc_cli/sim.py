"""MuJoCo plant (DESIGN.md §9): torque control at 1 kHz, loads on the plant only, measured foot
wrenches in the sole frames, and fall detection that ends a run with a reason.

The controller never reads this module's data except through the state mapping (state.py).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .errors import SimulationError
from .params import PlantParams
from .robot import Robot
from .scenario import Load

G0 = 9.81


@dataclass(frozen=True)
class FallLimits:
    com_drop: float = 0.15  # m below the CoM height at the start
    base_tilt: float = 0.6  # rad between the base z axis and W's z axis
    foot_lift: float = 0.02  # m of sole origin height above the floor


class Plant:
    """One MuJoCo simulation of a robot's scene. Time t = 0 at reset()."""

    def __init__(
        self,
        robot: Robot,
        loads: tuple[Load, ...] = (),
        plant: PlantParams | None = None,
        control_dt: float = 1e-3,
    ) -> None:
        """loads: static masses at hand frames (plant only). plant: joint friction of the simulated robot."""
        self.robot = robot
        self.model = copy.deepcopy(robot.mj_model)  # plant-only changes stay out of the robot
        plant = plant or PlantParams()
        self.model.dof_damping[robot.state_map.dof_idx] = plant.joint_damping
        self.model.dof_frictionloss[robot.state_map.dof_idx] = plant.joint_friction
        self.data = mujoco.MjData(self.model)
        self.loads = loads
        self.substeps = max(1, round(control_dt / self.model.opt.timestep))
        self.limits = FallLimits()
        self._sole_sites = [robot.site_ids[f] for f in robot.feet.values()]
        self._sole_bodies = [int(self.model.site_bodyid[s]) for s in self._sole_sites]
        self._sole_names = list(zip(robot.feet.values(), self._sole_sites, strict=True))
        self._cos_tilt_max = math.cos(self.limits.base_tilt)
        self._t0 = 0.0
        self._com_z0 = 0.0

    @property
    def t(self) -> float:
        return float(self.data.time) - self._t0

    def reset(self, qpos: np.ndarray, qvel: np.ndarray, t0: float = 0.0) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self._t0 = float(self.data.time) - t0
        self._com_z0 = float(self.data.subtree_com[0][2])

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.data.qpos.copy(), self.data.qvel.copy()

    def step(self, tau: np.ndarray) -> None:
        """Apply joint torques (pinocchio joint order) for one control period.

        A non-finite torque never reaches MuJoCo: SimulationError, and the plant is left untouched."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (len(self.robot.state_map.act_idx),) or not np.all(np.isfinite(tau)):
            bad = [
                j for j, x in zip(self.robot.joint_names, np.ravel(tau), strict=False) if not np.isfinite(x)
            ]
            raise SimulationError(
                f"refused joint torques at t = {self.t:.3f} s: "
                + (f"non-finite for {', '.join(bad)}" if bad else f"shape {tau.shape}")
            )
        self.data.ctrl[self.robot.state_map.act_idx] = tau
        self._apply_loads()
        for _ in range(self.substeps):
            mujoco.mj_step(self.model, self.data)

    def _apply_loads(self) -> None:
        self.data.xfrc_applied[:] = 0.0
        for load in self.loads:
            if self.t < load.onset:
                continue
            site = self.robot.site_ids[load.frame]
            body = self.model.site_bodyid[site]
            f = np.array([0.0, 0.0, -load.mass * G0])
            lever = self.data.site_xpos[site] - self.data.xipos[body]  # xfrc acts at the body CoM
            self.data.xfrc_applied[body, :3] += f
            self.data.xfrc_applied[body, 3:] += np.cross(lever, f)

    def foot_wrenches(self) -> np.ndarray:
        """Measured ground wrench on each foot, (force; moment) in its sole frame at the sole origin.

        Stacked in the order of robot.feet: (6ψ,).
        """
        out = np.zeros(6 * len(self._sole_sites))
        c6 = np.zeros(6)
        for i in range(self.data.ncon):
            con = self.data.contact[i]
            b1, b2 = self.model.geom_bodyid[con.geom1], self.model.geom_bodyid[con.geom2]
            for k, body in enumerate(self._sole_bodies):
                if body not in (b1, b2):
                    continue
                mujoco.mj_contactForce(self.model, self.data, i, c6)
                frame = con.frame.reshape(3, 3)  # rows: contact axes in W
                f_w = frame.T @ c6[:3]  # force of geom1 on geom2
                if body == b1:
                    f_w = -f_w
                site = self._sole_sites[k]
                R_s = self.data.site_xmat[site].reshape(3, 3)
                m_w = np.cross(con.pos - self.data.site_xpos[site], f_w)
                out[6 * k : 6 * k + 3] += R_s.T @ f_w
                out[6 * k + 3 : 6 * k + 6] += R_s.T @ m_w
        return out

    def fall_reason(self) -> str | None:
        """Why the robot counts as fallen now, or None. Called every tick: plain float arithmetic."""
        d = self.data
        drop = self._com_z0 - float(d.subtree_com[0, 2])
        if drop > self.limits.com_drop:
            return f"CoM dropped {drop:.3f} m"
        a = self.robot.state_map.free_qpos
        w, x, y, z = (float(c) for c in d.qpos[a + 3 : a + 7])
        cos_tilt = 1.0 - 2.0 * (x * x + y * y) / (w * w + x * x + y * y + z * z)  # R[2, 2] of the base
        if not math.isfinite(cos_tilt) or cos_tilt < self._cos_tilt_max:
            if not np.all(np.isfinite(d.qpos)):
                return "simulation diverged (non-finite state)"
            return f"base tilted {math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt)))):.1f} deg"
        for name, site in self._sole_names:
            z_sole = float(d.site_xpos[site, 2])
            if z_sole > self.limits.foot_lift:
                return f"foot {name} lifted {z_sole:.3f} m"
        if not math.isfinite(drop):
            return "simulation diverged (non-finite state)"
        return None
