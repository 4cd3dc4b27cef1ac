"""model/supports.with_supports on the real robots: both engines get the same contact frame, the
plant the pad and the table, the mass is unchanged, the hand leaves the interaction roles, and the
fall check ignores the hand (a support contact is not on the floor)."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from helpers import ROOT

from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.model.robot import load_robot
from hwbc_cli.model.supports import PAD_RADIUS, with_supports
from hwbc_cli.plant.plant import Plant

SCENARIO = ROOT / "scenarios" / "multi_contact" / "hand_on_table.yaml"


@pytest.fixture(scope="module", params=["toro", "talos"])
def robots(request):
    base = load_robot(request.param)
    return base, with_supports(base, load_scenario(SCENARIO, robot=request.param).contacts)


def test_the_hand_becomes_a_contact_and_leaves_the_interaction_task(robots) -> None:
    base, r = robots
    assert r.contacts.names == (*base.contacts.names, "hand_r") and r.hands == ("hand_l",)
    assert list(r.frame_ids) == ["sole_r", "sole_l", "hand_r", "hand_l"]  # contacts, then hands
    hand = r.contacts.contacts[-1]
    assert hand.point and not hand.floor and r.contacts.on_floor.names == base.contacts.names
    assert r.mass == base.mass and r.mj_model.body_subtreemass[0] == pytest.approx(base.mass, abs=1e-9)
    assert r.mj_model.nq == base.mj_model.nq and r.mj_model.nv == base.mj_model.nv


def test_both_engines_agree_on_the_contact_frame(robots) -> None:
    """At the standing pose it is world-aligned at the contact point; at random poses pinocchio's
    frame and MuJoCo's site coincide (like every other frame, to round-off)."""
    _, r = robots
    data, md = r.model.createData(), mujoco.MjData(r.mj_model)
    rng = np.random.default_rng(3)
    for k in range(4):
        q = r.q_stand.copy()
        if k:
            q[7:] += rng.uniform(-0.3, 0.3, r.n)
            q[3:7] = pin.Quaternion(pin.exp3(rng.uniform(-0.3, 0.3, 3))).coeffs()
        pin.framesForwardKinematics(r.model, data, q)
        r.state_map.to_mj(q, np.zeros(r.model.nv), md.qpos, md.qvel)
        mujoco.mj_forward(r.mj_model, md)
        for name in r.frame_ids:
            oMf, site = data.oMf[r.frame_ids[name]], r.site_ids[name]
            np.testing.assert_allclose(oMf.translation, md.site_xpos[site], atol=1e-10)
            np.testing.assert_allclose(oMf.rotation, md.site_xmat[site].reshape(3, 3), atol=1e-10)
        if k == 0:
            np.testing.assert_allclose(data.oMf[r.frame_ids["hand_r"]].rotation, np.eye(3), atol=1e-12)
    # the table's top face under the contact point, the pad's lowest point on it
    pin.framesForwardKinematics(r.model, data, r.q_stand)
    p = data.oMf[r.frame_ids["hand_r"]].translation
    g = mujoco.mj_name2id(r.mj_model, mujoco.mjtObj.mjOBJ_GEOM, "hand_r_support")
    r.state_map.to_mj(r.q_stand, np.zeros(r.model.nv), md.qpos, md.qvel)
    mujoco.mj_forward(r.mj_model, md)
    assert md.geom_xpos[g][2] + r.mj_model.geom_size[g][2] == pytest.approx(p[2], abs=1e-12)
    pad = mujoco.mj_name2id(r.mj_model, mujoco.mjtObj.mjOBJ_GEOM, "hand_r_contact_pad")
    np.testing.assert_allclose(md.geom_xpos[pad] - [0, 0, PAD_RADIUS], p, atol=1e-12)


def test_a_lifted_hand_is_no_fall_a_lifted_sole_is(robots) -> None:
    _, r = robots
    plant = Plant(r)
    qpos, qvel = r.standing_mj_state()
    plant.reset(qpos, qvel)
    plant.data.qpos[2] += 0.005  # the whole robot 5 mm up: neither sole counts as lifted (20 mm)
    mujoco.mj_forward(plant.model, plant.data)
    assert plant.fall_reason() is None
    q, v = r.state_map.to_pin(qpos, qvel)
    z0 = plant.data.site_xpos[r.site_ids["hand_r"]][2]
    shoulder = "r_shoulder_y" if r.name == "toro" else "arm_right_2_joint"
    q[7 + r.joint_names.index(shoulder)] -= 0.4  # the right arm up: the hand 10+ cm off the table
    r.state_map.to_mj(q, v, plant.data.qpos, plant.data.qvel)
    mujoco.mj_forward(plant.model, plant.data)
    assert plant.data.site_xpos[r.site_ids["hand_r"]][2] > z0 + 0.08  # far beyond contact_lift (2 cm)
    assert plant.fall_reason() is None
    plant.data.qpos[2] += 0.03
    mujoco.mj_forward(plant.model, plant.data)
    assert plant.fall_reason().startswith("contact sole_")
