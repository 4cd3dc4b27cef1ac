"""Talos (robots/talos/, issue 14): the generated files equal the URDF they come from, are reproducible,
both engines agree on them, robot.yaml follows its stated rules, and the robot stands with every variant.

The URDF tests need example-robot-data (the `robots` extra); without it they are skipped. Everything
else reads only the committed files.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from dataclasses import fields
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import N_RANDOM_STATES
from helpers import ROOT, hwbc

from hwbc_cli.control.controller import Controller
from hwbc_cli.control.params import Gains, for_robot
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.model.robot import load_robot
from hwbc_cli.plant.plant import Plant

ROBOT_DIR = ROOT / "robots" / "talos"
CFG = yaml.safe_load((ROBOT_DIR / "robot.yaml").read_text())
SEEDS = range(N_RANDOM_STATES)
EXACT = 1e-12  # generated vs URDF model: the same numbers up to the generator's float arithmetic
TORO_MASS = 76.4  # kg, robots/toro (the mass Table II's gains were tuned for)
GAIN_RATIO_DECIMALS = 4  # robot.yaml: the mass ratio "rounded to 4 digits" (1.1816)
STAND_DRIFT_MAX = 1e-3  # m, as toro's (tests/control/test_closed_loop.py)
WRENCH_FORCE_REL = 0.01  # measured vs commanded foot force, last second


def _generator():
    spec = importlib.util.spec_from_file_location("talos_generate", ROBOT_DIR / "generate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    dont_write, sys.dont_write_bytecode = sys.dont_write_bytecode, True  # no __pycache__ in robots/talos
    try:
        spec.loader.exec_module(module)
    finally:
        sys.dont_write_bytecode = dont_write
    return module


GEN = _generator()


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def talos_data() -> Path:
    """example-robot-data's talos_data folder. The 6.0.0 wheel installs no Python module (only data
    under cmeel.prefix), so pytest.importorskip cannot see it: look the distribution up instead."""
    try:
        dist = distribution(GEN.DIST)
    except PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    path = Path(str(dist.locate_file(GEN.DATA_IN_DIST)))
    if not (path / GEN.URDF).is_file():
        pytest.skip(f"example-robot-data has no {GEN.URDF} under {path}")
    return path


@pytest.fixture(scope="module")
def urdf_model(talos_data, talos):
    """Pinocchio's model of the URDF (free flyer, SRDF rotor parameters → armature), with the joints
    robot.yaml locks fixed at its values: what the controller's model must equal."""
    full = pin.buildModelFromUrdf(str(talos_data / GEN.URDF), pin.JointModelFreeFlyer())
    pin.loadRotorParameters(full, str(talos_data / GEN.SRDF), False)
    full.armature = full.rotorInertia * full.rotorGearRatio**2
    q_ref = pin.neutral(full)
    for j, v in CFG["locked_joints"].items():
        q_ref[full.joints[full.getJointId(j)].idx_q] = v
    locked = [full.getJointId(j) for j in CFG["locked_joints"]]
    return full, pin.buildReducedModel(full, locked, q_ref)


# ---------------------------------------------------------------- the generated model = the URDF
def test_generated_model_equals_the_urdf(urdf_model, talos):
    full, u = urdf_model
    m = talos.model
    assert abs(pin.computeTotalMass(m) - pin.computeTotalMass(full)) < EXACT * pin.computeTotalMass(full)
    assert abs(pin.computeTotalMass(u) - pin.computeTotalMass(m)) < EXACT * pin.computeTotalMass(u)
    assert sorted(m.names[1:]) == sorted(["root_joint", *u.names[2:]])
    assert m.nq == u.nq == 34 and m.nv == u.nv == 33
    for j in range(1, u.njoints):
        name = u.names[j]
        k = m.getJointId(name)
        assert m.names[m.parents[k]] == u.names[u.parents[j]], name
        assert m.joints[k].shortname() == u.joints[j].shortname(), name  # axis: RX / RY / RZ / free flyer
        Yu, Ym = u.inertias[j], m.inertias[k]
        assert abs(Ym.mass - Yu.mass) <= EXACT * Yu.mass, name
        np.testing.assert_allclose(Ym.lever, Yu.lever, rtol=0, atol=EXACT, err_msg=name)
        np.testing.assert_allclose(Ym.inertia, Yu.inertia, rtol=0, atol=EXACT, err_msg=name)
        np.testing.assert_allclose(
            m.jointPlacements[k].homogeneous,
            u.jointPlacements[j].homogeneous,
            rtol=0,
            atol=EXACT,
            err_msg=name,
        )
        if j > 1:
            iq_m, iq_u = m.joints[k].idx_q, u.joints[j].idx_q
            iv_m, iv_u = m.joints[k].idx_v, u.joints[j].idx_v
            assert m.lowerPositionLimit[iq_m] == u.lowerPositionLimit[iq_u], name
            assert m.upperPositionLimit[iq_m] == u.upperPositionLimit[iq_u], name
            assert m.armature[iv_m] == pytest.approx(u.armature[iv_u], rel=EXACT), name
            assert CFG["torque_limits"][name] == u.effortLimit[iv_u], name
    for site in GEN.SITES:  # the soles and tool flanges robot.yaml names: same joint, same placement
        fu, fm = u.frames[u.getFrameId(site)], m.frames[m.getFrameId(site)]
        assert m.names[fm.parentJoint] == u.names[fu.parentJoint], site
        np.testing.assert_allclose(fm.placement.homogeneous, fu.placement.homogeneous, rtol=0, atol=EXACT)


def test_generator_reproduces_committed_files(talos_data, tmp_path):
    subprocess.run(
        [sys.executable, str(ROBOT_DIR / "generate.py"), "--out", str(tmp_path), "--data", str(talos_data)],
        check=True,
    )
    for f in ("talos.xml", "scene.xml"):
        assert (tmp_path / f).read_bytes() == (ROBOT_DIR / f).read_bytes(), f


# ---------------------------------------------------------------- the committed files
def test_small_and_self_contained():
    for f in ("talos.xml", "scene.xml"):
        text = (ROBOT_DIR / f).read_text()
        assert len(text.encode()) < 100_000, f
        assert "mesh" not in text and "package://" not in text, f


def test_motors_locks_and_collisions(talos):
    m = talos.mj_model
    tau, locked = CFG["torque_limits"], CFG["locked_joints"]
    hinges = [m.joint(j).name for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == 32 and set(tau) | set(locked) == set(hinges) and not set(tau) & set(locked)
    assert m.nu == len(tau) == 27
    for a in range(m.nu):
        name = m.actuator(a).name
        assert m.joint(m.actuator_trnid[a, 0]).name == name
        np.testing.assert_array_equal(m.actuator_ctrlrange[a], [-tau[name], tau[name]])
        assert m.actuator_ctrllimited[a] and m.actuator_gear[a, 0] == 1.0
    assert m.neq == len(locked)
    for e in range(m.neq):
        assert m.eq_data[e, 0] == locked[m.joint(m.eq_obj1id[e]).name]
    assert np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)  # pinocchio would ignore them
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 0:
            continue  # floor
        if m.geom(g).name.startswith("foot_"):
            assert (m.geom_contype[g], m.geom_conaffinity[g], m.geom_type[g]) == (
                1,
                1,
                mujoco.mjtGeom.mjGEOM_BOX,
            )
        else:
            assert (m.geom_contype[g], m.geom_conaffinity[g]) == (2, 0), m.geom(g).name


def test_foot_boxes_are_the_contact_rectangles(talos):
    m = talos.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for name, c in CFG["contacts"].items():
        sid = talos.site_ids[name]
        (g,) = [g for g in range(m.ngeom) if m.geom(g).name == f"foot_{name}"]
        assert m.geom_bodyid[g] == m.site_bodyid[sid]
        Rs, Rg = d.site_xmat[sid].reshape(3, 3), d.geom_xmat[g].reshape(3, 3)
        np.testing.assert_allclose(Rs.T @ Rg, np.eye(3), atol=1e-12)
        centre = Rs.T @ (d.geom_xpos[g] - d.site_xpos[sid])
        lo, hi = centre - m.geom_size[g], centre + m.geom_size[g]
        np.testing.assert_allclose([lo[0], hi[0]], c["x"], atol=1e-12)
        np.testing.assert_allclose([lo[1], hi[1]], c["y"], atol=1e-12)
        assert abs(lo[2]) < 1e-12  # the sole frame is on the bottom face
        assert abs(d.site_xpos[sid][2]) < 1e-12  # qpos0: every joint at zero, soles on the floor


def test_standing_posture(talos):
    m, d = talos.model, talos.model.createData()
    q = talos.q_stand
    pin.framesForwardKinematics(m, d, q)
    soles = [d.oMf[talos.frame_ids[c]] for c in CFG["contacts"]]
    for s in soles:
        np.testing.assert_allclose(s.rotation, np.eye(3), atol=1e-9)  # feet flat (hip + knee + ankle = 0)
        assert abs(s.translation[2]) < 1e-12
    com = pin.centerOfMass(m, d, q)
    rect = CFG["contacts"]["sole_l"]
    centre = np.mean([s.translation[0] for s in soles]) + np.mean(rect["x"])
    assert abs(com[0] - centre) < 0.01  # over the middle of the soles
    margin = np.minimum(q[7:] - talos.q_range[:, 0], talos.q_range[:, 1] - q[7:])
    assert margin.min() > 0.2, dict(zip(talos.joint_names, margin.round(3), strict=True))
    for role in talos.hands:
        p = d.oMf[talos.frame_ids[role]].translation
        assert 0.3 < p[0] - q[0] < 0.6 and 0.1 < p[2] - q[2] < 0.4, (role, p)  # in front of the chest


def test_gains_follow_the_stated_rule(talos):
    """robot.yaml: every Table II gain times m_Talos / m_TORO, the ratio rounded to 1.1816."""
    ratio = round(talos.mass / TORO_MASS, GAIN_RATIO_DECIMALS)
    gains, paper = for_robot(talos.spec).gains, Gains()
    assert set(CFG["gains"]) == {f.name for f in fields(Gains)}
    for f in fields(Gains):
        np.testing.assert_allclose(
            getattr(gains, f.name), np.multiply(getattr(paper, f.name), ratio), rtol=1e-12
        )


# The two engines agree on Talos as on TORO: tests/model/test_state.py runs for every robot of robots/.


# ---------------------------------------------------------------- closed loop and command line
@pytest.mark.parametrize("variant", VARIANTS)
def test_stands_ten_seconds_with_commanded_wrenches_realised(talos, variant):
    ctrl, plant = Controller(talos, variant), Plant(talos, ())
    qpos, qvel = talos.standing_mj_state()
    plant.reset(qpos, qvel)
    q, v = talos.state_map.to_pin(qpos, qvel)
    ref = ctrl.capture_reference(q)
    x_c, F_cmd, F_meas, status = [], [], [], set()
    for _ in range(10_000):
        res = ctrl.tick(q, v, ref)
        plant.step(res.tau)
        q, v = talos.state_map.to_pin(*plant.state())
        assert plant.fall_reason() is None, plant.fall_reason()
        x_c.append(res.dyn.x_c)
        F_cmd.append(res.F_bal[[0, 1, 2, 6, 7, 8]])
        F_meas.append(plant.contact_wrenches()[[0, 1, 2, 6, 7, 8]])
        status.add(res.qp_status)
    drift = np.linalg.norm(np.array(x_c) - ref.x_c, axis=1)
    print(f"{variant}: max CoM drift {drift.max() * 1e3:.4f} mm")
    assert drift.max() < STAND_DRIFT_MAX
    f_cmd, f_meas = np.array(F_cmd)[-1000:].mean(0), np.array(F_meas)[-1000:].mean(0)
    for foot in (slice(0, 3), slice(3, 6)):
        rel = np.linalg.norm(f_meas[foot] - f_cmd[foot]) / np.linalg.norm(f_cmd[foot])
        print(f"{variant}: foot force mismatch {rel:.2e}")
        assert rel < WRENCH_FORCE_REL
    assert status == {"optimal"}


def test_hwbc_list_shows_toro_and_talos():
    out = hwbc("list")
    assert out.returncode == 0, out.stderr
    rows = {line.split("│")[1].strip() for line in out.stdout.splitlines() if line.count("│") > 2}
    assert {"toro", "talos"} <= rows, out.stdout
