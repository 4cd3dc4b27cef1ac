"""A scenario's reference trajectories composed with the poses captured at t = 0, and the scalar
signal the paper's figures show on top."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from hwbc_cli.control.tasks import Reference
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.experiment.trajectories import constant_span, position_offset, rotation_offset


class References:
    """x_d(t), R_d(t) of the CoM frame and each interaction role: the captured `base` plus offsets."""

    def __init__(self, scenario: Scenario, hands: tuple[str, ...], base: Reference) -> None:
        self.base = base
        refs = scenario.references
        frames = ["com", *hands]
        # only the frames that move: a constant reference is the captured pose, with nothing to add
        self.pos = {
            f: position_offset(refs[f].position)
            for f in frames
            if f in refs and refs[f].position.kind != "constant"
        }
        self.rot = {
            f: rotation_offset(refs[f].orientation)
            for f in frames
            if f in refs and refs[f].orientation.kind != "constant"
        }
        _, self.signal = primary_signal(scenario)
        self._moving_hands = [h for h in hands if h in self.pos or h in self.rot]
        # where each moving trajectory stays as it is (References.at reuses a reference there)
        self._spans = [constant_span(refs[f].position) for f in self.pos]
        self._spans += [constant_span(refs[f].orientation) for f in self.rot]
        self._lo, self._hi, self._last = math.inf, -math.inf, base  # where _last holds: [lo, hi)

    def at(self, t: float) -> Reference:
        """The references at time t: only the frames that have a trajectory are computed, and only
        when t has left the interval on which all of them stay as they were when last computed (a
        step's reference is then one object for the thousands of ticks after the step)."""
        if self._lo <= t < self._hi:
            return self._last
        self._last = ref = self._compute(t)
        self._lo, self._hi = -math.inf, math.inf
        for span in self._spans:
            if (s := span(t)) is None:
                self._lo, self._hi = math.inf, -math.inf
                break
            self._lo, self._hi = max(self._lo, s[0]), min(self._hi, s[1])
        return ref

    def _compute(self, t: float) -> Reference:
        b = self.base
        x_c, R_c, hands = b.x_c, b.R_c, b.hands
        if "com" in self.pos:
            x_c = x_c + self.pos["com"](t)
        if "com" in self.rot:
            R_c = pin.exp3(self.rot["com"](t)) @ R_c
        if self._moving_hands:
            hands = dict(hands)
            for h in self._moving_hands:
                p, R = hands[h]
                if h in self.pos:
                    p = p + self.pos[h](t)
                if h in self.rot:
                    R = pin.exp3(self.rot[h](t)) @ R
                hands[h] = (p, R)
        return Reference(x_c=x_c, R_c=R_c, hands=hands, theta=b.theta)


def primary_signal(scenario: Scenario) -> tuple[str, Callable[[float], float]]:
    """The scalar shown on top of the paper-style figure: the first non-constant reference
    (projected on its direction/axis), or the total load force, or the pushes' force magnitude."""
    for frame, ref in scenario.references.items():
        for kind, spec, make in (
            ("position", ref.position, position_offset),
            ("orientation", ref.orientation, rotation_offset),
        ):
            if spec.kind == "constant":
                continue
            vec = np.asarray(spec.offset or spec.direction or spec.axis, float)
            if not np.linalg.norm(vec) > 0.0:  # a step of size zero (a sweep's low end) shows nothing
                continue
            u = vec / np.linalg.norm(vec)
            f = make(spec)
            who = "CoM" if frame == "com" else frame
            if kind == "position":
                return f"Desired {who} position offset [m]", lambda t, f=f, u=u: float(f(t) @ u)
            return f"Desired {who} orientation [deg]", lambda t, f=f, u=u: math.degrees(float(f(t) @ u))
    if scenario.loads:
        loads = scenario.loads
        return "External load force [N]", lambda t: sum(ld.force(t) for ld in loads)
    if scenario.pushes:
        pushes = scenario.pushes
        return "Push force [N]", lambda t: sum(p.magnitude(t) for p in pushes)
    return "Reference", lambda t: 0.0
