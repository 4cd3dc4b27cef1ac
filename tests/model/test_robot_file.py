"""The TORO-like robot file: both engines read the same model, and it matches robot.yaml / the targets.

Uses mujoco and pinocchio directly (no hwbc code).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yaml

ROBOT_DIR = Path(__file__).resolve().parents[2] / "robots" / "toro"
CFG = yaml.safe_load((ROBOT_DIR / "robot.yaml").read_text())
FEET = {name: c["frame"] for name, c in CFG["contacts"].items()}
HANDS = dict(CFG["frames"])
SITES = [*FEET.values(), *HANDS.values()]


@pytest.fixture(scope="module")
def mj():
    m = mujoco.MjModel.from_xml_path(str(ROBOT_DIR / CFG["scene_file"]))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # qpos0: all joints 0, pelvis at its file pos
    return m, d


@pytest.fixture(scope="module")
def pinmodel():
    model = pin.buildModelFromMJCF(str(ROBOT_DIR / CFG["robot_file"]))
    return model, model.createData()


def _site(m, name):
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
    assert i >= 0, name
    return i


def _pin_q_from_mj(model, m, qpos):
    q = pin.neutral(model)
    q[:3] = qpos[:3]
    q[3:7] = qpos[[4, 5, 6, 3]]
    for j in range(2, model.njoints):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
        q[model.joints[j].idx_q] = qpos[m.jnt_qposadr[jid]]
    return q


def test_total_mass_both_engines(mj, pinmodel):
    m, _ = mj
    model, _ = pinmodel
    assert abs(float(np.sum(m.body_mass)) - 76.4) < 1e-9
    assert abs(pin.computeTotalMass(model) - 76.4) < 1e-9


def test_standing_height_straight_legs(mj):
    m, d = mj
    for s in FEET.values():
        assert abs(d.site_xpos[_site(m, s)][2]) < 1e-12
    top = -np.inf
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 0:
            continue  # floor
        R = d.geom_xmat[g].reshape(3, 3)
        size = m.geom_size[g]
        t = m.geom_type[g]
        if t == mujoco.mjtGeom.mjGEOM_SPHERE:
            ext = size[0]
        elif t == mujoco.mjtGeom.mjGEOM_BOX:
            ext = float(np.abs(R[2]) @ size)
        elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
            c = abs(R[2, 2])
            ext = c * size[1] + size[0] * np.sqrt(max(0.0, 1 - c * c))
        elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
            ext = abs(R[2, 2]) * size[1] + size[0]
        else:
            pytest.fail(f"unexpected geom type {t}")
        top = max(top, d.geom_xpos[g][2] + ext)
    assert abs(top - 1.74) <= 0.01


def test_joints_and_motors_match_yaml(mj, pinmodel):
    m, _ = mj
    model, _ = pinmodel
    hinges = [
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(m.njnt)
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]
    assert len(hinges) == 27
    assert m.njnt == 28 and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    tau = CFG["torque_limits"]
    assert len(tau) == 25 and m.nu == 25
    assert set(tau) | set(CFG["locked_joints"]) == set(hinges)
    for a in range(m.nu):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0])
        assert name == jname
        assert m.actuator_ctrllimited[a]
        np.testing.assert_array_equal(m.actuator_ctrlrange[a], [-tau[name], tau[name]])
        assert m.actuator_gear[a, 0] == 1.0
    # pinocchio: free flyer + the same 27 hinges, armature carried over
    assert model.nq == 34 and model.nv == 33
    assert sorted(model.names[2:]) == sorted(hinges)
    for j in range(2, model.njoints):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
        assert model.armature[model.joints[j].idx_v] == pytest.approx(m.dof_armature[m.jnt_dofadr[jid]])
        assert m.dof_damping[m.jnt_dofadr[jid]] == 0 and m.dof_frictionloss[m.jnt_dofadr[jid]] == 0
    # locked neck joints
    assert m.neq == len(CFG["locked_joints"])


def test_foot_box_is_contact_rectangle(mj):
    m, d = mj
    for name, s in FEET.items():
        rect = CFG["contacts"][name]
        sid = _site(m, s)
        body = m.site_bodyid[sid]
        Rs = d.site_xmat[sid].reshape(3, 3)
        np.testing.assert_allclose(Rs[:, 2], [0, 0, 1], atol=1e-12)
        boxes = [
            g
            for g in range(m.ngeom)
            if m.geom_bodyid[g] == body and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        ]
        assert len(boxes) == 1
        g = boxes[0]
        assert (m.geom_contype[g], m.geom_conaffinity[g], m.geom_condim[g]) == (1, 1, 3)
        Rg = d.geom_xmat[g].reshape(3, 3)
        R = Rs.T @ Rg
        np.testing.assert_allclose(np.abs(R), np.eye(3), atol=1e-12)  # box axis-aligned in the sole frame
        c = Rs.T @ (d.geom_xpos[g] - d.site_xpos[sid])
        half = np.abs(R) @ m.geom_size[g]
        lo, hi = c - half, c + half
        np.testing.assert_allclose([lo[0], hi[0]], rect["x"], atol=1e-12)
        np.testing.assert_allclose([lo[1], hi[1]], rect["y"], atol=1e-12)
        assert abs(lo[2]) < 1e-12  # site on the bottom face


def test_only_feet_collide(mj):
    m, _ = mj
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 0:
            continue
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        if name.startswith("foot_"):
            assert m.geom_contype[g] == 1
        else:
            assert (m.geom_contype[g], m.geom_conaffinity[g]) == (2, 0), name


def test_site_frames_agree(mj, pinmodel):
    m, d = mj
    model, data = pinmodel
    q = _pin_q_from_mj(model, m, d.qpos)
    pin.framesForwardKinematics(model, data, q)
    for s in SITES:
        assert model.existFrame(s), s
        f = data.oMf[model.getFrameId(s)]
        sid = _site(m, s)
        np.testing.assert_allclose(f.translation, d.site_xpos[sid], atol=1e-12)
        np.testing.assert_allclose(f.rotation, d.site_xmat[sid].reshape(3, 3), atol=1e-12)


def test_mass_matrix_and_gravity_agree(mj, pinmodel):
    m, _ = mj
    model, data = pinmodel
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    perm = list(range(6)) + [
        m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])]
        for j in range(2, model.njoints)
    ]
    for _ in range(3):
        d.qpos[:] = m.qpos0
        d.qpos[:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        d.qpos[3:7] = quat / np.linalg.norm(quat)
        d.qpos[7:] += rng.uniform(-0.5, 0.5, m.nq - 7)
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        T = np.eye(m.nv)
        T[:3, :3] = d.xmat[1].reshape(3, 3).T  # v_pin = T qvel_mj
        Ti = np.linalg.inv(T)
        q = _pin_q_from_mj(model, m, d.qpos)
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        np.testing.assert_allclose(Mp, (Ti.T @ M @ Ti)[np.ix_(perm, perm)], atol=1e-10)
        g = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(g, (Ti.T @ d.qfrc_bias)[perm], atol=1e-10)


def test_standing_posture_feet_flat():
    model = pin.buildModelFromMJCF(str(ROBOT_DIR / CFG["robot_file"]))
    data = model.createData()
    q = pin.neutral(model)
    for k, v in CFG["standing_posture"].items():
        assert model.existJointName(k), k
        q[model.joints[model.getJointId(k)].idx_q] = v
    assert np.all(q[7:] >= model.lowerPositionLimit[7:]) and np.all(q[7:] <= model.upperPositionLimit[7:])
    pin.framesForwardKinematics(model, data, q)
    fr = data.oMf[model.getFrameId(FEET["sole_r"])]
    fl = data.oMf[model.getFrameId(FEET["sole_l"])]
    np.testing.assert_allclose(fr.rotation, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(fl.rotation, np.eye(3), atol=1e-9)
    assert abs(fr.translation[2] - fl.translation[2]) < 1e-12
    com = pin.centerOfMass(model, data, q)
    assert CFG["contacts"]["sole_r"]["x"][0] < com[0] - fr.translation[0] < CFG["contacts"]["sole_r"]["x"][1]
    for h in HANDS.values():
        p = data.oMf[model.getFrameId(h)].translation
        assert p[0] > 0.3  # in front of the torso
        assert 0.15 < p[2] - q[2] < 0.5  # above the pelvis origin: between waist and chest


def test_generate_reproduces_committed_files(tmp_path):
    subprocess.run([sys.executable, str(ROBOT_DIR / "generate.py"), "--out", str(tmp_path)], check=True)
    for f in ("toro.xml", "scene.xml"):
        assert (tmp_path / f).read_bytes() == (ROBOT_DIR / f).read_bytes(), f
