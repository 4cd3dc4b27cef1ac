"""How the plant can differ from the controller's model (plant/params.py): each option does what it
says, measured on the plant itself or in closed loop."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from hwbc_cli.control.controller import Controller
from hwbc_cli.model.constants import CONTROL_DT, GRAVITY
from hwbc_cli.plant.interface import Sensor, TorqueChannel, apply_model_error
from hwbc_cli.plant.params import ModelMismatch, PlantParams, Sensing, TorqueInterface
from hwbc_cli.plant.plant import Plant


def test_the_torque_lag_is_a_first_order_step_response_after_the_delay():
    ch = TorqueChannel(TorqueInterface(lag=0.01, delay=3), 2, CONTROL_DT)
    out = [ch(np.array([1.0, -2.0])).copy() for _ in range(20)]
    assert all(not o.any() for o in out[:3])  # the command arrives 3 control periods late
    k = np.arange(1, 18)
    np.testing.assert_allclose([o[0] for o in out[3:]], 1.0 - np.exp(-k * CONTROL_DT / 0.01), rtol=1e-12)
    np.testing.assert_allclose([o[1] for o in out[3:]], -2.0 * (1.0 - np.exp(-k * CONTROL_DT / 0.01)))


def test_torque_noise_has_the_given_spread_and_is_seeded():
    a, b = (TorqueChannel(TorqueInterface(noise=0.5, seed=7), 25, CONTROL_DT) for _ in range(2))
    x = np.array([a(np.zeros(25)) for _ in range(2000)])
    assert abs(x.std() / 0.5 - 1.0) < 0.02 and abs(x.mean()) < 0.01  # 50 000 samples: ±1 % (3σ)
    np.testing.assert_array_equal(x[0], b(np.zeros(25)))


def test_the_sensor_delays_quantizes_and_adds_noise(robot):
    sm = robot.state_map
    qpos, qvel = robot.standing_mj_state()
    delayed = Sensor(Sensing(delay=2), sm)
    seen = [delayed(qpos + k, qvel + k)[0][0] for k in range(5)]
    assert seen == [qpos[0], qpos[0], qpos[0], qpos[0] + 1, qpos[0] + 2]
    q_meas, _ = Sensor(Sensing(q_quantum=0.01), sm)(qpos, qvel)
    np.testing.assert_allclose(q_meas[sm.qpos_idx], np.round(qpos[sm.qpos_idx] / 0.01) * 0.01)
    assert np.abs(q_meas[sm.qpos_idx] - qpos[sm.qpos_idx]).max() <= 0.005 + 1e-15
    noisy = Sensor(Sensing(q_noise=1e-3, v_noise=1e-2, base_noise=2e-3, seed=1), sm)
    dq, dv, angle = [], [], []
    for _ in range(400):
        qm, vm = noisy(qpos, qvel)
        dq.append(qm[sm.qpos_idx] - qpos[sm.qpos_idx])
        dv.append(vm[sm.dof_idx] - qvel[sm.dof_idx])
        a = sm.free_qpos + 3
        dot = abs(float(qm[a : a + 4] @ qpos[a : a + 4]))
        angle.append(2 * np.arccos(min(1.0, dot)))
    assert abs(np.std(dq) / 1e-3 - 1) < 0.05 and abs(np.std(dv) / 1e-2 - 1) < 0.05  # 10 000 samples
    # the angle of a rotation with N(0, σ²) per axis: E[θ²] = 3σ²
    assert abs(np.sqrt(np.mean(np.square(angle))) / (np.sqrt(3) * 2e-3) - 1) < 0.1  # 400 samples
    np.testing.assert_array_equal(qm[sm.free_qpos : sm.free_qpos + 3], qpos[sm.free_qpos : sm.free_qpos + 3])


def test_model_error_scales_named_bodies_and_perturbs_the_rest_reproducibly(robot):
    m = robot.mj_model
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    a, b = (
        Plant(robot, plant=PlantParams(model_error=ModelMismatch(bodies={"torso": 1.1}))) for _ in range(2)
    )
    assert a.model.body_mass[torso] == pytest.approx(1.1 * m.body_mass[torso], rel=1e-15)
    np.testing.assert_allclose(a.model.body_inertia[torso], 1.1 * m.body_inertia[torso], rtol=1e-15)
    others = np.arange(m.nbody) != torso
    np.testing.assert_array_equal(a.model.body_mass[others], m.body_mass[others])
    rnd = ModelMismatch(seed=4, mass=0.1, com=0.01, inertia=0.1)
    p, q = (Plant(robot, plant=PlantParams(model_error=rnd)) for _ in range(2))
    np.testing.assert_array_equal(p.model.body_mass, q.model.body_mass)
    rel = p.model.body_mass[1:] / m.body_mass[1:] - 1.0
    assert 0.05 < rel.std() < 0.15 and np.abs(p.model.body_ipos - m.body_ipos).max() < 0.05
    np.testing.assert_array_equal(robot.mj_model.body_mass, m.body_mass)  # the robot's model is untouched
    model = mujoco.MjModel.from_xml_path(str(robot.spec.scene_file))
    apply_model_error(model, ModelMismatch(seed=5, mass=0.1))
    assert not np.array_equal(model.body_mass, p.model.body_mass)  # another seed, other masses


def _stand(robot, variant, plant, seconds=4.0, ref_shift=None):  # type: ignore[no-untyped-def]
    """Closed loop for `seconds`; the mean CoM offset (model CoM − reference) over the last second."""
    ctrl = Controller(robot, variant)
    pl = Plant(robot, plant=plant)
    qpos, qvel = robot.standing_mj_state()
    pl.reset(qpos, qvel)
    q, v = robot.state_map.to_pin(*pl.measured_state())
    ref = ctrl.capture_reference(q)
    if ref_shift is not None:
        ref = ref_shift(ref)
    offs = []
    n = round(seconds / CONTROL_DT)
    for k in range(n):
        res = ctrl.tick(q, v, ref)
        pl.step(res.tau)
        q, v = robot.state_map.to_pin(*pl.measured_state())
        assert pl.fall_reason() is None
        if k >= n - 1000:
            offs.append(res.dyn.x_c - ref.x_c)
    return np.mean(offs, axis=0)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["int_over_com", "com_over_int", "hro"])
def test_a_ten_percent_heavier_torso_sags_the_com_by_its_weight_over_the_com_stiffness(robot, variant):
    """The controller's gravity compensation is m g₀ on the CoM rows (g̃, DESIGN.md §5), so an
    unmodelled Δm g at the torso is carried by the CoM compliance: the CoM settles Δz below its
    reference. K_c,z Δz = Δm g would give 6.9 mm; the projections of the hierarchy soften the CoM
    task's effective stiffness, measured 8.6 (int_over_com, hro) and 8.0 mm (com_over_int) after 5 s.
    With the nominal plant the offset is the settling drift, below 0.02 mm."""
    torso = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    dm = 0.1 * robot.mj_model.body_mass[torso]
    expected = dm * GRAVITY / 3000.0  # K_c,z of Table II
    off = _stand(robot, variant, PlantParams(model_error=ModelMismatch(bodies={"torso": 1.1})))
    assert 1.0 < -off[2] / expected < 1.4, off
    assert np.linalg.norm(_stand(robot, variant, PlantParams(), seconds=2.0)) < 5e-5  # measured 1.2-1.4e-5


@pytest.mark.slow
def test_coulomb_friction_stops_the_hand_short_of_its_reference(robot):
    """5 N·m of Coulomb friction on every joint: after a 10 cm hand step the hand sticks where the
    compliance's torque falls below the friction (measured 3.7 mm vs 0.40 mm frictionless after 4 s,
    int_over_com); without friction the error decays."""

    def shifted(ref):  # type: ignore[no-untyped-def]
        hands = dict(ref.hands)
        p, R = hands["hand_r"]
        hands["hand_r"] = (p + np.array([0.0, 0.0, 0.1]), R)
        return dataclasses.replace(ref, hands=hands)

    errs = []
    for plant in (PlantParams(), PlantParams(joint_friction=5.0)):
        ctrl = Controller(robot, "int_over_com")
        pl = Plant(robot, plant=plant)
        qpos, qvel = robot.standing_mj_state()
        pl.reset(qpos, qvel)
        q, v = robot.state_map.to_pin(qpos, qvel)
        ref = shifted(ctrl.capture_reference(q))
        for _ in range(4000):
            res = ctrl.tick(q, v, ref)
            pl.step(res.tau)
            q, v = robot.state_map.to_pin(*pl.measured_state())
        errs.append(float(np.linalg.norm(res.dyn.p["hand_r"] - ref.hands["hand_r"][0])))
    smooth, sticky = errs
    assert smooth < 1e-3 and 2e-3 < sticky < 1e-2 and sticky > 4 * smooth, errs
