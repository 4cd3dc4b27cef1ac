"""Disturbances the plant applies and the controller does not know (DESIGN.md §9).

Every kind implements one interface: `bind(model, sites)` once, when the plant is built, resolves
names to ids and returns the function `apply(data, t)` that the plant calls before each control
period; it adds to `data.xfrc_applied` (which the plant clears first). The disturbance itself stays
plain, frozen data (it travels in the scenario, to other processes). `REGISTRY` maps a kind's name to its class; a scenario names the kind.
Today's kind: a static load (a mass hanging at a site or body). Pushes plug in here.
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
        site = sites.get(self.target, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, self.target))
        body = (
            int(model.site_bodyid[site])
            if site >= 0
            else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, self.target)
        )
        if body < 1:
            raise SimulationError(
                f"load target {self.target!r} is neither a frame role, a site nor a robot body"
            )
        f = np.array([0.0, 0.0, -self.mass * GRAVITY])
        onset = self.onset

        def apply(data: mujoco.MjData, t: float) -> None:
            if t < onset:
                return
            data.xfrc_applied[body, :3] += f
            if site >= 0:  # xfrc acts at the body CoM: add the moment of the force about it
                lever = data.site_xpos[site] - data.xipos[body]
                data.xfrc_applied[body, 3:] += np.cross(lever, f)

        return apply

    def force(self, t: float) -> float:
        """The magnitude of the applied force at t [N] (for the figure's top panel)."""
        return self.mass * GRAVITY if t >= self.onset else 0.0


REGISTRY: dict[str, type] = {StaticLoad.kind: StaticLoad}
