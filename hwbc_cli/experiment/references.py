"""A scenario's reference trajectories composed with the poses captured at t = 0, and the scalar
signal the paper's figures show on top."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from hwbc_cli.control.tasks import Reference
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.experiment.trajectories import position_offset, rotation_offset


class References:
    """x_d(t), R_d(t) of the CoM frame and each interaction role: the captured `base` plus offsets."""

    def __init__(self, scenario: Scenario, hands: tuple[str, ...], base: Reference) -> None:
        self.base = base
        refs = scenario.references
        frames = ["com", *hands]
        self.pos = {f: position_offset(refs[f].position) for f in frames if f in refs}
        self.rot = {f: rotation_offset(refs[f].orientation) for f in frames if f in refs}
        _, self.signal = primary_signal(scenario)

    def at(self, t: float) -> Reference:
        b = self.base

        def pose(frame: str, p0: np.ndarray, R0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            p = p0 + self.pos[frame](t) if frame in self.pos else p0
            R = pin.exp3(self.rot[frame](t)) @ R0 if frame in self.rot else R0
            return p, R

        x_c, R_c = pose("com", b.x_c, b.R_c)
        hands = {h: pose(h, *b.hands[h]) for h in b.hands}
        return Reference(x_c=x_c, R_c=R_c, hands=hands, theta=b.theta)


def primary_signal(scenario: Scenario) -> tuple[str, Callable[[float], float]]:
    """The scalar shown on top of the paper-style figure: the first non-constant reference
    (projected on its direction/axis), or the total load force."""
    for frame, ref in scenario.references.items():
        for kind, spec, make in (
            ("position", ref.position, position_offset),
            ("orientation", ref.orientation, rotation_offset),
        ):
            if spec.kind == "constant":
                continue
            vec = spec.offset or spec.direction or spec.axis
            u = np.asarray(vec, float) / np.linalg.norm(np.asarray(vec, float))
            f = make(spec)
            who = "CoM" if frame == "com" else frame
            if kind == "position":
                return f"Desired {who} position offset [m]", lambda t, f=f, u=u: float(f(t) @ u)
            return f"Desired {who} orientation [deg]", lambda t, f=f, u=u: math.degrees(float(f(t) @ u))
    if scenario.loads:
        loads = scenario.loads
        return "External load force [N]", lambda t: sum(ld.force(t) for ld in loads)
    return "Reference", lambda t: 0.0
