"""Disturbances the plant applies and the controller does not know (DESIGN.md §9).

Every kind implements one interface: `bind(model, sites)` once, when the plant is built, resolves
names to ids and returns the function `apply(data, t)` that the plant calls before each control
period; it adds to `data.xfrc_applied` (which the plant clears first). The disturbance itself stays
plain, frozen data (it travels in the scenario, to other processes). `REGISTRY` maps a kind's name to its class; a scenario names the kind.
Kinds: a static load (a mass hanging at a site or body, scenario key `loads`) and a push (a constant
world-frame force for a while, key `pushes`). Each also says what it applies at time t (the load's
`force`, the push's `force_vector` and `magnitude`), so the run loop can log it and the figure draw it
without a MuJoCo model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol

import mujoco
import numpy as np

from hwbc_cli.errors import SimulationError
from hwbc_cli.model.constants import GRAVITY

Apply = Callable[[mujoco.MjData, float], None]  # (data, t): add this disturbance's wrench at time t
BASE = "base"  # a target naming the floating base body (toro: pelvis, talos: base_link)
_T_EPS = 1e-9  # s: plant times are sums of 1 ms steps; 0.4999999999 is the tick at 0.5 s


class Disturbance(Protocol):
    kind: ClassVar[str]

    def bind(self, model: mujoco.MjModel, sites: dict[str, int]) -> Apply: ...


@dataclass(frozen=True)
class StaticLoad:
    """A static mass hanging at `target` from `onset` on: mass·g downwards there.

    target: a role or contact name of the robot (robot.frame_ids: hand_r …), an MJCF site, or an MJCF
    body (then the force acts at the body's CoM). Scenario key: `loads`."""

    kind: ClassVar[str] = "static_load"
    target: str
    mass: float
    onset: float = 0.0

    def bind(self, model: mujoco.MjModel, sites: dict[str, int]) -> Apply:
        """sites: the robot's frames by role (robot.site_ids); other targets are looked up by name."""
        body, site = resolve_target(model, sites, self.target, "load")
        f = np.array([0.0, 0.0, -self.mass * GRAVITY])
        onset = self.onset

        def apply(data: mujoco.MjData, t: float) -> None:
            if t < onset:
                return
            _add_force(data, body, site, f)

        return apply

    def force(self, t: float) -> float:
        """The magnitude of the applied force at t [N] (for the figure's top panel)."""
        return self.mass * GRAVITY if t >= self.onset else 0.0


@dataclass(frozen=True)
class Push:
    """A constant force `force` [N, world frame] at `target` for `duration` seconds from `start`.

    target: as StaticLoad's, or `base` (the floating base body, at its CoM). The plant applies it in
    whole control periods, those that begin in [start, start + duration): with a duration of whole
    control periods (the scenario checks it) the impulse is exactly force · duration. impulse: what
    the scenario gave, if it gave an impulse [N·s] (force = impulse / duration); kept so that the
    resolved scenario reads as it was written. Scenario key: `pushes`."""

    kind: ClassVar[str] = "push"
    target: str
    force: tuple[float, float, float]
    start: float
    duration: float
    impulse: tuple[float, float, float] | None = None

    @property
    def end(self) -> float:
        return self.start + self.duration

    def active(self, t: float) -> bool:
        return self.start - _T_EPS <= t < self.end - _T_EPS

    def bind(self, model: mujoco.MjModel, sites: dict[str, int]) -> Apply:
        body, site = resolve_target(model, sites, self.target, "push")
        f = np.array(self.force, dtype=float)
        active = self.active

        def apply(data: mujoco.MjData, t: float) -> None:
            if active(t):
                _add_force(data, body, site, f)

        return apply

    def force_vector(self, t: float) -> tuple[float, float, float]:
        """The applied force at t [N, world frame] (the time series' push_fx, push_fy, push_fz)."""
        return self.force if self.active(t) else (0.0, 0.0, 0.0)

    def magnitude(self, t: float) -> float:
        """|force| at t [N] (the figure's top panel; StaticLoad.force(t) is its counterpart)."""
        return float(np.linalg.norm(self.force)) if self.active(t) else 0.0


def resolve_target(model: mujoco.MjModel, sites: dict[str, int], target: str, what: str) -> tuple[int, int]:
    """(body id, site id or -1) of a disturbance's target: a role or contact (robot.site_ids), an MJCF
    site, `base` (the body of the free joint), or an MJCF body (then the force acts at its CoM)."""
    site = sites.get(target, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, target))
    if site >= 0:
        return int(model.site_bodyid[site]), site
    if target == BASE:
        free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if free:
            return int(model.jnt_bodyid[free[0]]), -1
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, target)
    if body < 1:
        raise SimulationError(
            f"{what} target {target!r} is neither a frame role, a site nor a robot body (nor {BASE})"
        )
    return body, -1


def _add_force(data: mujoco.MjData, body: int, site: int, f: np.ndarray) -> None:
    """f [N, world frame] at the site (or the body's CoM if site < 0) into data.xfrc_applied."""
    data.xfrc_applied[body, :3] += f
    if site >= 0:  # xfrc acts at the body CoM: add the moment of the force about it
        lever = data.site_xpos[site] - data.xipos[body]
        data.xfrc_applied[body, 3:] += np.cross(lever, f)


REGISTRY: dict[str, type] = {StaticLoad.kind: StaticLoad, Push.kind: Push}
