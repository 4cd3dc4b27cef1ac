"""Reference offsets at known times."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import ROOT

from hwbc_cli.control.tasks import Reference
from hwbc_cli.experiment.references import References
from hwbc_cli.experiment.scenario import TrajectorySpec, load_scenario
from hwbc_cli.experiment.trajectories import constant_span, position_offset, rotation_offset

TOL = 1e-12
SINE = dict(kind="ramped_sine", frequency=0.5, ramp_up=5.0, hold=5.0, ramp_down=5.0, start=0.5, phase_deg=0.0)


def pos_sine(**kw) -> TrajectorySpec:
    return TrajectorySpec(**{**SINE, "direction": (0.0, 0.0, 1.0), "amplitude": 0.25, **kw})


def test_constant_is_zero_at_all_times():
    f = position_offset(TrajectorySpec())
    for t in (-1.0, 0.0, 3.0, 100.0):
        assert np.array_equal(f(t), np.zeros(3))
    assert np.array_equal(rotation_offset(TrajectorySpec())(2.0), np.zeros(3))


def test_step_is_zero_before_and_full_from_its_time():
    f = position_offset(TrajectorySpec(kind="step", time=1.0, offset=(0.0, 0.0, 0.05)))
    assert np.array_equal(f(0.999), np.zeros(3))
    assert np.allclose(f(1.0), [0, 0, 0.05], atol=TOL) and np.allclose(f(7.0), [0, 0, 0.05], atol=TOL)
    f(2.0)[2] = 99.0  # the caller cannot corrupt the reference
    assert f(2.0)[2] == 0.05


def test_rotation_step_has_axis_and_angle():
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    r = rotation_offset(TrajectorySpec(kind="step", time=0.5, axis=tuple(axis), angle_deg=30.0))(1.0)
    assert np.linalg.norm(r) == pytest.approx(math.radians(30.0), abs=TOL)
    assert np.allclose(r / np.linalg.norm(r), axis, atol=TOL)
    assert np.array_equal(
        rotation_offset(TrajectorySpec(kind="step", time=0.5, axis=tuple(axis), angle_deg=30.0))(0.4),
        np.zeros(3),
    )


def test_ramped_sine_is_zero_before_start_and_after_end():
    f = position_offset(pos_sine())
    for t in (-1.0, 0.0, 0.49, 15.5, 15.6, 30.0):
        assert np.allclose(f(t), 0.0, atol=TOL), t


def test_ramped_sine_envelope_is_half_at_ramp_midpoints():
    # the ramp midpoints are 2.5 s and 12.5 s after start, where sin(2 pi 0.5 tau) = sin(2.5 pi) = 1
    f = position_offset(pos_sine())
    assert abs(f(0.5 + 2.5)[2]) == pytest.approx(0.125, abs=TOL)
    assert abs(f(0.5 + 12.5)[2]) == pytest.approx(0.125, abs=TOL)


def test_ramped_sine_reaches_amplitude_at_a_peak_during_hold():
    f = position_offset(pos_sine())
    # sin(pi (t - 0.5)) = 1 at t - 0.5 = 0.5 + 2k; 6.5 s after start is inside the hold (5..10 s)
    assert np.allclose(f(0.5 + 6.5), [0, 0, 0.25], atol=TOL)
    assert np.allclose(f(0.5 + 7.5), [0, 0, -0.25], atol=TOL)


def test_ramped_sine_follows_its_direction():
    d = (0.6, 0.0, 0.8)
    v = position_offset(pos_sine(direction=d))(7.0)
    assert np.allclose(v, 0.25 * np.array(d), atol=TOL)


def test_phase_180_gives_the_negative():
    f, g = position_offset(pos_sine(frequency=0.6)), position_offset(pos_sine(frequency=0.6, phase_deg=180.0))
    for t in np.linspace(0.0, 16.0, 161):
        assert np.allclose(g(t), -f(t), atol=1e-12), t
    assert np.max([abs(f(t)[2]) for t in np.linspace(0, 16, 161)]) > 0.2  # not trivially both zero


def test_rotation_sine_has_axis_and_amplitude_in_radians():
    spec = TrajectorySpec(**{**SINE, "axis": (1.0, 0.0, 0.0), "amplitude_deg": 12.0})
    f = rotation_offset(spec)
    assert np.allclose(f(7.0), [math.radians(12.0), 0, 0], atol=TOL)
    assert np.allclose(f(3.0 + 0.0), [0.5 * math.radians(12.0) * math.sin(math.pi * 2.5), 0, 0], atol=TOL)


def test_position_builder_rejects_an_orientation_spec():
    with pytest.raises(ValueError, match="needs"):
        position_offset(TrajectorySpec(kind="step", time=1.0, axis=(1.0, 0.0, 0.0), angle_deg=5.0))


@pytest.mark.parametrize(
    "spec",
    [  # a step, ramped steps, ramped sines (position and orientation)
        TrajectorySpec(kind="step", time=1.0, offset=(0.0, 0.0, 0.05)),
        TrajectorySpec(kind="step", time=0.3, offset=(0.01, -0.02, 0.05), ramp=0.7),
        TrajectorySpec(kind="step", time=0.25, axis=(0.0, 0.0, 1.0), angle_deg=12.0, ramp=0.333),
        pos_sine(direction=(0.0, 1.0, 0.0), amplitude=0.04, frequency=0.7, phase_deg=30.0, ramp_up=0.4,
                 hold=1.1, ramp_down=0.35),
        TrajectorySpec(**{**SINE, "axis": (1.0, 0.0, 0.0), "amplitude_deg": 10.0, "frequency": 0.3,
                          "start": 0.2, "ramp_up": 0.5, "hold": 0.5, "ramp_down": 0.5}),
    ],
)  # fmt: skip
def test_an_offset_is_constant_on_its_constant_span(spec):
    """constant_span's promise, which lets References reuse a reference: at every time of the span
    it names for t, the offset is the offset at t, on the 1 kHz grid the runner samples (rounded as
    it rounds)."""
    offset = (rotation_offset if spec.axis else position_offset)(spec)
    span = constant_span(spec)
    grid = [round(k * 1e-3, 9) for k in range(-500, 4000)]
    moving = 0
    for t in grid[::97]:
        if (s := span(t)) is None:
            moving += 1
            continue
        lo, hi = s
        assert lo <= t < hi
        inside = [u for u in grid if lo <= u < hi]
        assert all(np.array_equal(offset(u), offset(t)) for u in inside), (t, s)
    if spec.kind == "ramped_sine" or spec.ramp:
        assert moving > 3  # the moving part is never taken for a constant one


@pytest.mark.parametrize("name", ["com_step", "com_rotation", "hand_trajectory", "hand_step", "hand_loads"])
def test_references_reused_equal_those_computed(name):
    """References.at, which returns the previous tick's reference inside a constant piece, gives
    the numbers a fresh computation gives at every tick of the scenario."""
    s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    rng = np.random.default_rng(0)
    base = Reference(
        x_c=rng.normal(size=3), R_c=pin.exp3(rng.normal(size=3)), theta=np.zeros(3),
        hands={h: (rng.normal(size=3), pin.exp3(rng.normal(size=3))) for h in ("hand_r", "hand_l")},
    )  # fmt: skip
    refs = References(s, ("hand_r", "hand_l"), base)
    reused, last, n = 0, None, round(s.duration / 1e-3)
    for k in range(n):
        t = round(k * 1e-3, 9)
        got, fresh = refs.at(t), refs._compute(t)
        reused += got is last
        last = got
        parts = lambda r: [r.x_c, r.R_c, *(a for h in ("hand_r", "hand_l") for a in r.hands[h])]  # noqa: E731
        for a, b in zip(parts(got), parts(fresh), strict=True):
            assert np.array_equal(a, b), (t, a, b)
    if name in ("com_step", "hand_step", "hand_loads"):  # a step or no moving reference: ~every tick
        assert reused > 0.9 * n, reused
