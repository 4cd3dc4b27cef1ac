"""Disturbances: one interface, a registry by kind; the static load on any role, site or body."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hwbc_cli.control.controller import Controller
from hwbc_cli.errors import SimulationError
from hwbc_cli.model.constants import GRAVITY
from hwbc_cli.plant.disturbances import REGISTRY, Push, StaticLoad
from hwbc_cli.plant.plant import Plant


def test_the_registry_knows_the_static_load():
    assert REGISTRY == {"static_load": StaticLoad, "push": Push}


@pytest.mark.parametrize("target", ["hand_r", "sole_l", "hand_l", "pelvis", "thigh_r"])
def test_a_static_load_is_its_weight_at_the_target(robot, target):
    """xfrc_applied acts at the body's CoM: a load at a site adds the moment of its lever arm; at a
    body it is the weight alone. Before the onset nothing is applied."""
    plant = Plant(robot, (StaticLoad(target, 5.0, onset=0.5),))
    qpos, qvel = robot.standing_mj_state()
    plant.reset(qpos, qvel)
    tau = np.zeros(robot.n)
    plant.step(tau)
    assert not plant.data.xfrc_applied.any()
    plant.reset(qpos, qvel, t0=0.5)
    plant.step(tau)
    m, d = plant.model, plant.data
    site = robot.site_ids.get(target, -1)
    body = m.site_bodyid[site] if site >= 0 else mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, target)
    f = np.array([0.0, 0.0, -5.0 * GRAVITY])
    expected = np.zeros_like(d.xfrc_applied)
    expected[body, :3] = f
    applied = d.xfrc_applied.copy()
    np.testing.assert_array_equal(applied[:, :3], expected[:, :3])
    if site < 0:
        assert not applied[:, 3:].any()
    else:  # moment ⊥ f, |moment| = |f| · horizontal lever (a few cm at most on these links)
        moment = applied[body, 3:]
        assert abs(moment @ f) < 1e-9 and np.linalg.norm(moment) < 5.0 * GRAVITY * 0.2


def test_an_unknown_target_is_refused(robot):
    with pytest.raises(SimulationError, match="'nowhere' is neither a frame role, a site nor a robot body"):
        Plant(robot, (StaticLoad("nowhere", 1.0),))


def test_the_feet_carry_a_load_on_the_pelvis(robot):
    """Closed loop: 10 kg on the pelvis body (not a hand) from t = 0. Over 1 s to 2 s the measured
    normal contact forces equal the weight of robot and load plus the CoM's vertical momentum
    change, Σ f_z = (m + 10) g + m Δż_c / Δt, to 1e-4 (the rest: contact forces sampled once a tick)."""
    ctrl = Controller(robot, "int_over_com")
    plant = Plant(robot, (StaticLoad("pelvis", 10.0),))
    qpos, qvel = robot.standing_mj_state()
    plant.reset(qpos, qvel)
    q, v = robot.state_map.to_pin(qpos, qvel)
    ref = ctrl.capture_reference(q)
    m_plant = float(plant.model.body_mass.sum())
    fz, vz = [], []
    for k in range(2000):
        plant.step(ctrl.tick(q, v, ref).tau)
        q, v = robot.state_map.to_pin(*plant.state())
        assert plant.fall_reason() is None
        if k >= 1000:
            fz.append(plant.contact_wrenches()[2::6].sum())
            mujoco.mj_subtreeVel(plant.model, plant.data)
            vz.append(plant.data.subtree_linvel[0, 2])
    expected = (m_plant + 10.0) * GRAVITY + m_plant * (vz[-1] - vz[0]) / (len(vz) * 1e-3)
    assert abs(np.mean(fz) / expected - 1.0) < 1e-4, (np.mean(fz), expected)  # measured 4.3e-6
