"""Reference offsets at known times."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hwbc_cli.experiment.scenario import TrajectorySpec
from hwbc_cli.experiment.trajectories import position_offset, rotation_offset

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
