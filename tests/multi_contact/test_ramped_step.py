"""A step with `ramp` (experiment/trajectories.py): linear over [time, time + ramp], then held; without
it the paper's jump, unchanged."""

from __future__ import annotations

import numpy as np

from hwbc_cli.experiment.scenario import TrajectorySpec
from hwbc_cli.experiment.trajectories import position_offset, rotation_offset


def test_a_ramped_step_rises_linearly_then_holds() -> None:
    f = position_offset(TrajectorySpec(kind="step", time=1.0, offset=(0.12, 0.0, 0.0), ramp=4.0))
    for t, x in ((0.0, 0.0), (0.999, 0.0), (1.0, 0.0), (2.0, 0.03), (3.0, 0.06), (5.0, 0.12), (9.0, 0.12)):
        np.testing.assert_allclose(f(t), [x, 0.0, 0.0], atol=1e-15)
    g = rotation_offset(TrajectorySpec(kind="step", time=0.0, axis=(0.0, 0.0, 1.0), angle_deg=90.0, ramp=2.0))
    np.testing.assert_allclose(g(1.0), [0.0, 0.0, np.pi / 4], atol=1e-15)


def test_without_ramp_a_step_jumps() -> None:
    for ramp in (None, 0.0):
        f = position_offset(TrajectorySpec(kind="step", time=1.0, offset=(0.0, 0.0, 0.05), ramp=ramp))
        assert not f(0.999).any() and f(1.0)[2] == 0.05
