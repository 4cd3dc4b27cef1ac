"""Reference offsets as functions of the scenario time t [s] (t = 0 when the settling phase ends).

The runner captures the initial poses at t = 0 and commands

    x_d(t) = x_0 + position_offset(spec)(t)          [m, world frame]
    R_d(t) = Exp(rotation_offset(spec)(t)) · R_0     (rotation vector axis·angle [rad], world frame)

Kinds (fields of scenario.TrajectorySpec):

- constant: zero.
- step: zero before `time`, the full offset from `time` on (position: `offset`;
  orientation: `axis`·`angle_deg`).
- ramped_sine: d · a(t) · sin(2π f (t − start) + phase), d = `direction` (position) or `axis` (orientation),
  where the envelope a(t) rises linearly from 0 to the amplitude over `ramp_up`, holds it for `hold`, falls
  linearly to 0 over `ramp_down`, and is 0 before `start` and after the end.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from hwbc_cli.scenario import TrajectorySpec

Offset = Callable[[float], np.ndarray]


def envelope(spec: TrajectorySpec, amplitude: float, t: float) -> float:
    """Trapezoidal envelope a(t) of a ramped sine with peak `amplitude`."""
    tau = t - spec.start
    up, hold, down = spec.ramp_up, spec.hold, spec.ramp_down
    if tau < 0.0 or tau >= up + hold + down:
        return 0.0
    if tau < up:
        return amplitude * tau / up
    if tau < up + hold:
        return amplitude
    return amplitude * (1.0 - (tau - up - hold) / down)


def _step(vector: tuple[float, ...], time: float) -> Offset:
    v = np.array(vector, dtype=float)
    return lambda t: v.copy() if t >= time else np.zeros(3)


def _ramped_sine(spec: TrajectorySpec, direction: tuple[float, ...], amplitude: float) -> Offset:
    d = np.array(direction, dtype=float)
    omega, phase = 2.0 * math.pi * spec.frequency, math.radians(spec.phase_deg)
    return lambda t: d * (envelope(spec, amplitude, t) * math.sin(omega * (t - spec.start) + phase))


def _zero(t: float) -> np.ndarray:
    return np.zeros(3)


def _constant(spec: TrajectorySpec) -> Offset:
    if spec.kind != "constant":
        raise ValueError(f"unknown trajectory kind {spec.kind!r}")
    return _zero


def _require(spec: TrajectorySpec, names: tuple[str, ...], what: str) -> None:
    missing = [n for n in names if getattr(spec, n) is None]
    if missing:
        raise ValueError(f"{spec.kind} {what} reference needs {', '.join(missing)}")


def position_offset(spec: TrajectorySpec) -> Offset:
    """t ↦ offset (3,) [m] from the captured initial position."""
    if spec.kind == "step":
        _require(spec, ("time", "offset"), "position")
        return _step(spec.offset, spec.time)
    if spec.kind == "ramped_sine":
        _require(
            spec,
            ("direction", "amplitude", "frequency", "ramp_up", "hold", "ramp_down", "start", "phase_deg"),
            "position",
        )
        return _ramped_sine(spec, spec.direction, spec.amplitude)
    return _constant(spec)


def rotation_offset(spec: TrajectorySpec) -> Offset:
    """t ↦ rotation vector (3,) = axis · angle [rad], world frame."""
    if spec.kind == "step":
        _require(spec, ("time", "axis", "angle_deg"), "orientation")
        rotvec = tuple(a * math.radians(spec.angle_deg) for a in spec.axis)
        return _step(rotvec, spec.time)
    if spec.kind == "ramped_sine":
        _require(
            spec,
            ("axis", "amplitude_deg", "frequency", "ramp_up", "hold", "ramp_down", "start", "phase_deg"),
            "orientation",
        )
        return _ramped_sine(spec, spec.axis, math.radians(spec.amplitude_deg))
    return _constant(spec)
