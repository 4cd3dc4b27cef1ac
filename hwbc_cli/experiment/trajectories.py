"""Reference offsets as functions of the scenario time t [s] (t = 0 when the settling phase ends).

The runner captures the initial poses at t = 0 and commands

    x_d(t) = x_0 + position_offset(spec)(t)          [m, world frame]
    R_d(t) = Exp(rotation_offset(spec)(t)) · R_0     (rotation vector axis·angle [rad], world frame)

Kinds (fields of scenario.TrajectorySpec):

- constant: zero.
- step: zero before `time`, the full offset from `time` on (position: `offset`;
  orientation: `axis`·`angle_deg`); with `ramp` > 0 it rises linearly over [time, time + ramp]
  instead of jumping (a CoM shift the robot can follow quasi-statically).
- ramped_sine: d · a(t) · sin(2π f (t − start) + phase), d = `direction` (position) or `axis` (orientation),
  where the envelope a(t) rises linearly from 0 to the amplitude over `ramp_up`, holds it for `hold`, falls
  linearly to 0 over `ramp_down`, and is 0 before `start` and after the end.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from hwbc_cli.experiment.scenario import TrajectorySpec

Offset = Callable[[float], np.ndarray]
Span = Callable[[float], "tuple[float, float] | None"]  # t ↦ where the offset stays as at t (None: moves)


def _req(spec: TrajectorySpec, what: str, *names: str) -> list[Any]:
    """The named fields of spec; a missing one is an error (the scenario loader guarantees them)."""
    values = [getattr(spec, n) for n in names]
    missing = [n for n, v in zip(names, values, strict=True) if v is None]
    if missing:
        raise ValueError(f"{spec.kind} {what} reference needs {', '.join(missing)}")
    return values


def envelope(spec: TrajectorySpec, amplitude: float, t: float) -> float:
    """Trapezoidal envelope a(t) of a ramped sine with peak `amplitude`."""
    start, up, hold, down = _req(spec, "ramped_sine", "start", "ramp_up", "hold", "ramp_down")
    tau = t - start
    if tau < 0.0 or tau >= up + hold + down:
        return 0.0
    if tau < up:
        return float(amplitude * tau / up)
    if tau < up + hold:
        return amplitude
    return float(amplitude * (1.0 - (tau - up - hold) / down))


def _step(vector: Sequence[float], time: float, ramp: float | None = None) -> Offset:
    v = np.array(vector, dtype=float)
    if ramp:  # None or 0: the jump (the paper's steps)
        return lambda t: v * min(1.0, (t - time) / ramp) if t >= time else np.zeros(3)
    return lambda t: v.copy() if t >= time else np.zeros(3)


def _ramped_sine(spec: TrajectorySpec, direction: Sequence[float], amplitude: float) -> Offset:
    d = np.array(direction, dtype=float)
    frequency, phase_deg, start = _req(spec, "ramped_sine", "frequency", "phase_deg", "start")
    omega, phase = 2.0 * math.pi * frequency, math.radians(phase_deg)
    return lambda t: d * (envelope(spec, amplitude, t) * math.sin(omega * (t - start) + phase))


def _zero(t: float) -> np.ndarray:
    return np.zeros(3)


def _constant(spec: TrajectorySpec) -> Offset:
    if spec.kind != "constant":
        raise ValueError(f"unknown trajectory kind {spec.kind!r}")
    return _zero


def position_offset(spec: TrajectorySpec) -> Offset:
    """t ↦ offset (3,) [m] from the captured initial position."""
    if spec.kind == "step":
        time, offset = _req(spec, "position", "time", "offset")
        return _step(offset, time, spec.ramp)
    if spec.kind == "ramped_sine":
        direction, amplitude = _req(spec, "position", "direction", "amplitude")
        return _ramped_sine(spec, direction, amplitude)
    return _constant(spec)


def rotation_offset(spec: TrajectorySpec) -> Offset:
    """t ↦ rotation vector (3,) = axis · angle [rad], world frame."""
    if spec.kind == "step":
        time, axis, angle_deg = _req(spec, "orientation", "time", "axis", "angle_deg")
        return _step([a * math.radians(angle_deg) for a in axis], time, spec.ramp)
    if spec.kind == "ramped_sine":
        axis, amplitude_deg = _req(spec, "orientation", "axis", "amplitude_deg")
        return _ramped_sine(spec, axis, math.radians(amplitude_deg))
    return _constant(spec)


def constant_span(spec: TrajectorySpec) -> Span:
    """t ↦ an interval [lo, hi) around t on which the offset function returns the numbers it returns
    at t, or None where it changes with t: lets the references reuse what they computed at an earlier
    tick (references.py). An interval that starts at t holds onwards because the offset is
    constant from the first t past its change (t − start and (t − time)/ramp are monotonic in t)."""
    inf = math.inf
    if spec.kind == "step":
        (time,), ramp = _req(spec, "step", "time"), spec.ramp
        if not ramp:
            return lambda t: (-inf, time) if t < time else (time, inf)
        # the ramp's v · min(1, (t − time)/ramp) is v · 1.0 from the first t whose ratio reaches 1
        return lambda t: (-inf, time) if t < time else ((t, inf) if (t - time) / ramp >= 1.0 else None)
    if spec.kind == "ramped_sine":
        start, up, hold, down = _req(spec, "ramped_sine", "start", "ramp_up", "hold", "ramp_down")
        end = up + hold + down
        # outside its envelope the offset is zero (d · 0 · sin(...): ±0, which adds nothing)
        return lambda t: (-inf, start) if t < start else ((t, inf) if t - start >= end else None)
    _constant(spec)
    return lambda t: (-inf, inf)
