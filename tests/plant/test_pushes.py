"""Pushes (plant/disturbances.Push) in real MuJoCo: the plant delivers the commanded impulse, the run
loop logs the force it applied, and the scenario schema rejects bad pushes with one line each."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from helpers import hwbc

from hwbc_cli.experiment.loop import PUSH_COLUMNS, columns, simulate
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.model.robot import load_robot
from hwbc_cli.plant.disturbances import Push
from hwbc_cli.plant.plant import Plant

J = np.array([6.0, -4.0, 2.0])  # N·s


def _momentum(plant: Plant) -> np.ndarray:
    """The robot's total linear momentum, m · v_CoM (world body's subtree: the whole robot), from the
    current state (mj_step leaves the kinematics of the state before its last step)."""
    mujoco.mj_forward(plant.model, plant.data)
    mujoco.mj_subtreeVel(plant.model, plant.data)
    return float(plant.model.body_subtreemass[0]) * plant.data.subtree_linvel[0].copy()


@pytest.mark.parametrize("target", ["base", "hand_r"])
def test_a_push_changes_the_free_robots_momentum_by_its_impulse(target):
    """Gravity off and the robot lifted off the floor: only the push is an external force, so the
    change of total linear momentum is the impulse (a push at a hand spins the robot too, but its
    linear momentum changes by the same amount). Stiff joint damping keeps the joints nearly still,
    so the integrator's momentum error (semi-implicit Euler in joint coordinates, M(q) changing as
    the limbs swing: 0.04 N·s at a hand with free joints) stays below 1e-4 N·s; one control period
    of the push too many or too few would be 0.12 N·s."""
    robot = load_robot("toro")
    push = Push(target, tuple(J / 0.05), start=0.1, duration=0.05)
    plant = Plant(robot, [push])
    plant.model.opt.gravity[:] = 0.0
    plant.model.dof_damping[robot.state_map.dof_idx] = 1.0e4  # N·m·s/rad: nearly rigid
    qpos, qvel = robot.standing_mj_state()
    qpos = qpos.copy()
    qpos[robot.state_map.free_qpos + 2] += 1.0  # 1 m above the floor: no contact
    plant.reset(qpos, qvel * 0.0)
    p0 = _momentum(plant)
    tau = np.zeros(len(robot.state_map.act_idx))
    active = 0
    for _ in range(250):
        active += push.active(plant.t)
        plant.step(tau)
    assert plant.data.ncon == 0
    assert active == 50  # whole control periods: [0.1, 0.15) holds 50 of them
    dp = _momentum(plant) - p0
    np.testing.assert_allclose(dp, J, rtol=0.0, atol=2e-4)  # measured 4.5e-5 N·s


def test_no_push_outside_its_interval():
    push = Push("base", (100.0, 0.0, 0.0), start=0.5, duration=0.1)
    assert [push.active(t) for t in (0.499, 0.4999999999, 0.5, 0.599, 0.5999999999, 0.6)] == [
        False, True, True, True, False, False,
    ]  # fmt: skip
    assert push.magnitude(0.55) == 100.0 and push.force_vector(0.7) == (0.0, 0.0, 0.0)


def _short(tmp_path, pushes: str) -> str:
    path = tmp_path / "p.yaml"
    path.write_text(
        "name: p\nrobot: toro\nvariants: [int_over_com]\nsettle_time: 0.2\nduration: 1.0\n"
        f"evaluate: [com_pos_err, cop_excursion, com_recovery_time]\npushes:\n{pushes}"
    )
    return str(path)


def test_the_logged_push_force_integrates_to_the_impulse(tmp_path):
    """The run loop logs, every 5 ms, the force the plant applies in the period that starts then:
    the sum over the rows times 5 ms is the commanded impulse (to round-off)."""
    s = load_scenario(_short(tmp_path, "  - {frame: base, impulse: [8, 3, 0], start: 0.2, duration: 0.1}\n"))
    out = simulate(s, "int_over_com")
    assert out.status == "ok", out.reason
    df = out.timeseries
    robot = load_robot("toro")
    assert list(df.columns) == columns(robot, (*PUSH_COLUMNS, "cop_excursion"))
    impulse = df[list(PUSH_COLUMNS)].to_numpy().sum(axis=0) * 0.005
    np.testing.assert_allclose(impulse, [8.0, 3.0, 0.0], rtol=1e-12, atol=1e-12)
    on = df[(df.t >= 0.2) & (df.t < 0.3)]
    assert len(on) == 20 and (on["push_fx"] == 80.0).all()
    assert (df.loc[df.t < 0, "cop_excursion"] < 0.5).all()  # standing: the CoP well inside the soles
    assert math.isclose(df["reference"].max(), math.hypot(80.0, 30.0))


def test_runs_without_pushes_keep_their_columns():
    sets = {"duration": 1.5, "settle_time": 0.0, "steady_state_window": 0.5}
    s = load_scenario("scenarios/com_step.yaml", overrides=sets)
    out = simulate(s, "hro")
    assert list(out.timeseries.columns) == columns(load_robot("toro"))
    assert not set(PUSH_COLUMNS) & set(out.timeseries.columns)


BAD = {
    "{frame: nose, impulse: [1, 0, 0], start: 0.5, duration: 0.1}": "pushes[0].frame: 'nose' is not a role",
    "{frame: base, force: [1, 0, 0], impulse: [1, 0, 0], start: 0.5, duration: 0.1}": (
        "pushes[0]: give exactly one of force [N] or impulse [N·s]"
    ),
    "{frame: base, start: 0.5, duration: 0.1}": "pushes[0]: give exactly one of force",
    "{frame: base, force: [0, 0, 3e5], start: 0.5, duration: 0.1}": "pushes[0].force[2]: 300000 must be <= 20000",
    "{frame: base, impulse: [1e4, 0, 0], start: 0.5, duration: 0.1}": "pushes[0].impulse[0]: 10000 must be <= 1000",
    "{frame: base, impulse: [900, 0, 0], start: 0.5, duration: 0.01}": "impulse / duration = 90000 N exceeds",
    "{frame: base, impulse: [9, 0, 0], start: 0.5, duration: 0.0105}": "not a whole number of control periods",
    "{frame: base, impulse: [9, 0, 0], start: 0.5, duration: 20}": "pushes[0].duration: 20 must be <= 10",
    "{frame: base, impulse: [9, 0, 0], start: 0.5, duration: 0}": "pushes[0].duration: 0 must be >= 0.001",
    "{frame: base, impulse: [9, 0, 0], start: 0.95, duration: 0.1}": "the push ends at 1.05 s, after the run",
    "{frame: base, impulse: [9, 0, 0], start: 1.5, duration: 0.1}": "pushes[0].start: 1.5 s is not before the end",
    "{frame: base, impulse: [9, 0], start: 0.5, duration: 0.1}": "pushes[0].impulse: expected 3 numbers, got 2",
    "{frame: base, impulse: [9, 0, 0], start: 0.5, duration: 0.1, at: 2}": "pushes[0]",
}


@pytest.mark.parametrize("entry", list(BAD))
def test_a_bad_push_is_one_line_and_exit_2(tmp_path, entry):
    p = hwbc("validate", _short(tmp_path, f"  - {entry}\n"))
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and BAD[entry] in lines[0], lines


def test_recovery_time_needs_a_push_and_the_peak(tmp_path):
    path = tmp_path / "q.yaml"
    path.write_text(
        "name: q\nrobot: toro\nduration: 1.0\nevaluate: [com_pos_err, com_recovery_time]\nclaims:\n"
        "  - {text: x, quantity: com_recovery_time, statistic: rms, subject: [hro], others: [int_over_com],"
        " bounds: [0, 1]}\n"
    )
    p = hwbc("validate", str(path))
    assert p.returncode == 2
    assert [line.split(": ", 2)[-1] for line in p.stderr.strip().splitlines()] == [
        "evaluate: com_recovery_time is measured after a push: add pushes",
        "claims[0].statistic: com_recovery_time is one number per run (summary.csv's peak column): "
        "use statistic: peak",
    ]
