"""Closed loop in MuJoCo, every variant (issue: controller). Long: marked slow."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hwbc_cli.control.controller import Controller
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.experiment.scenario import Load
from hwbc_cli.plant.plant import Plant

pytestmark = pytest.mark.slow

STAND_DRIFT_MAX = 1e-3  # m, issue 3
WRENCH_FORCE_REL = 0.01  # measured vs commanded foot force at steady state, issue 3


def simulate(robot, variant, seconds, loads=(), theta_offset=None):
    """Stand from the robot's posture for `seconds`; return per-tick CoM, θ, commanded and measured F_bal."""
    ctrl = Controller(robot, variant)
    plant = Plant(robot, loads)
    qpos, qvel = robot.standing_mj_state()
    plant.reset(qpos, qvel)
    q, v = robot.state_map.to_pin(qpos, qvel)
    ref = ctrl.capture_reference(q)
    if theta_offset is not None:
        ref = replace(ref, theta=ref.theta + theta_offset)
    log = {"x_c": [], "theta": [], "F_cmd": [], "F_meas": [], "status": []}
    for _ in range(round(seconds / 1e-3)):
        res = ctrl.tick(q, v, ref)
        plant.step(res.tau)
        qpos, qvel = plant.state()
        q, v = robot.state_map.to_pin(qpos, qvel)
        assert plant.fall_reason() is None, plant.fall_reason()
        log["x_c"].append(res.dyn.x_c)
        log["theta"].append(q[7:])
        log["F_cmd"].append(res.F_bal)
        log["F_meas"].append(plant.contact_wrenches())
        log["status"].append(res.qp_status)
    return ref, {k: np.array(v) for k, v in log.items()}


@pytest.mark.parametrize("variant", VARIANTS)
def test_stands_ten_seconds_with_commanded_wrenches_realised(robot, variant):
    ref, log = simulate(robot, variant, 10.0)
    drift = np.linalg.norm(log["x_c"] - ref.x_c, axis=1)
    print(f"{variant}: max CoM drift {drift.max() * 1e3:.4f} mm")
    assert drift.max() < STAND_DRIFT_MAX
    last = slice(-1000, None)  # the last second
    for foot in range(2):
        f_cmd = log["F_cmd"][last, 6 * foot : 6 * foot + 3].mean(0)
        f_meas = log["F_meas"][last, 6 * foot : 6 * foot + 3].mean(0)
        rel = np.linalg.norm(f_meas - f_cmd) / np.linalg.norm(f_cmd)
        print(f"{variant}: foot {foot} force mismatch {rel:.2e}")
        assert rel < WRENCH_FORCE_REL
    assert set(log["status"]) == {"optimal"}


@pytest.mark.parametrize("variant", VARIANTS)
def test_posture_task_pulls_toward_the_desired_posture(robot, variant):
    """With θ^d moved away from θ, the joints move toward θ^d in the posture's free directions:
    ‖θ − θ^d‖ decreases (an anti-spring, the sign printed in eq. 21, makes it grow or fall)."""
    offset = 0.1 * np.random.default_rng(7).choice([-1.0, 1.0], robot.n)
    ref, log = simulate(robot, variant, 3.0, theta_offset=offset)
    err = np.linalg.norm(log["theta"] - ref.theta, axis=1)
    print(f"{variant}: posture error {err[0]:.5f} -> {err[-1]:.5f} rad")
    assert err[-1] < err[0] - 5e-4  # measured: 1.09e-3 rad in 3 s for every variant


@pytest.mark.parametrize("variant", VARIANTS)
def test_holds_five_kilograms_at_each_hand(robot, variant):
    loads = tuple(Load(target=h, mass=5.0, onset=0.5) for h in robot.hands)
    ref, log = simulate(robot, variant, 6.0, loads=loads)
    err = np.linalg.norm(log["x_c"] - ref.x_c, axis=1)
    print(f"{variant}: steady-state CoM error under 2 x 5 kg {err[-1000:].mean() * 1e3:.3f} mm")
    measured_fz = log["F_meas"][-1000:, [2, 8]].sum(1).mean()
    expected = (robot.mass + 10.0) * 9.81
    assert abs(measured_fz - expected) < 0.01 * expected  # the feet carry robot + loads: the loads act
