"""The measured contact wrenches: MuJoCo's external force per contact body (the fast way, minus the
plant's own applied forces) equals the sum over the body's contacts (the reference way)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hwbc_cli.control.controller import Controller
from hwbc_cli.model.constants import GRAVITY
from hwbc_cli.plant.disturbances import StaticLoad
from hwbc_cli.plant.plant import Plant


@pytest.mark.parametrize(
    "loads", [(), (StaticLoad("sole_l", 8.0),), (StaticLoad("hand_r", 5.0), StaticLoad("sole_r", 3.0))]
)
def test_both_ways_agree_under_the_controller_with_loads_on_hands_and_feet(robot, loads):
    """A load on a foot is in MuJoCo's external force of that body (xfrc_applied) but is no contact
    force: it must come out. 300 ticks of the closed loop, standing and then stepping the CoM."""
    plant = Plant(robot, loads)
    ctrl = Controller(robot, "int_over_com")
    qpos, qvel = robot.standing_mj_state()
    plant.reset(qpos, qvel)
    q, v = robot.state_map.to_pin(qpos, qvel)
    ref = ctrl.capture_reference(q)
    worst, scale = 0.0, 0.0
    for k in range(300):
        if k == 150:  # a CoM step down: the wrenches move between the feet
            ref = dataclasses.replace(ref, x_c=ref.x_c + np.array([0.0, 0.02, -0.05]))
        res = ctrl.tick(q, v, ref)
        plant.step(res.tau)
        fast, slow = plant.contact_wrenches(), plant.contact_wrenches_by_contact()
        worst = max(worst, float(np.abs(fast - slow).max()))
        scale = max(scale, float(np.abs(slow).max()))
        q, v = robot.state_map.to_pin(*plant.measured_state())
    assert scale > 0.4 * robot.mass * GRAVITY  # the feet carry the robot: a real comparison
    assert worst <= 1e-9 * scale  # round-off of two summation orders
