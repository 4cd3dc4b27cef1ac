"""Loads relative to the robot: `mass: {hand_payload: k}` is k times robot.yaml's hand_payload [kg].

The resolved kg are what the plant applies and what Scenario.to_dict (run.json, scenario_hash) records;
robot.yaml's hand_payload is checked with file:line errors; Talos's value follows its stated torque rule.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from helpers import ROOT, copy_robot

from hwbc_cli.errors import ModelError, ScenarioError
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.model.constants import GRAVITY
from hwbc_cli.model.robot import load_robot
from hwbc_cli.model.spec import load_spec

ROBOTS = ROOT / "robots"
# robots/talos/robot.yaml's rule: the load at each hand (both at once) keeps every joint between the base
# and a hand at or below this fraction of its torque limit at the standing posture, rounded down to this.
FRACTION = 0.8
ROUNDING_KG = 0.01
# Line numbers matter: the error tests name the line of the load's mass.
SCENARIO = """\
name: relative
robot: {robot}
duration: 2.0
evaluate: [com_pos_err]
loads:
  - {{frame: hand_r, mass: {mass}, onset: 0.5}}
  - {{frame: hand_l, mass: 3.0}}
"""
MASS_LINE = 6


def _scenario(tmp_path: Path, mass: str, robot: str = "toro", extra: str = "") -> Path:
    path = tmp_path / "relative.yaml"
    path.write_text(SCENARIO.format(robot=robot, mass=mass) + extra)
    return path


def _raw_payload(robot: str) -> float:
    """robot.yaml's hand_payload as YAML reads it (independent of the spec reader)."""
    return float(yaml.safe_load((ROBOTS / robot / "robot.yaml").read_text())["hand_payload"])


def _edit_spec(robots: Path, name: str, old: str, new: str) -> Path:
    path = robots / name / "robot.yaml"
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new))
    return path


def _line(path: Path, fragment: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if fragment in line)


@pytest.fixture
def robots(tmp_path: Path) -> Path:
    return copy_robot(tmp_path / "robots", "toro")


# -- the relative form resolves to kg -------------------------------------------------------------------


def test_the_robots_state_their_hand_payload():
    assert load_spec("toro").hand_payload == 5.0  # the paper's 5 kg per hand (Fig. 7)
    assert load_spec("talos").hand_payload == _raw_payload("talos")


@pytest.mark.parametrize("robot", ["toro", "talos"])
def test_hand_loads_scenario_hangs_the_robots_hand_payload_on_each_hand(robot):
    """The shipped scenario, with the robot override: each hand carries the robot's hand_payload in kg,
    and to_dict (what run.json and scenario_hash record) carries those kg, not the factor."""
    s = load_scenario(ROOT / "scenarios" / "hand_loads.yaml", robot=robot)
    kg = _raw_payload(robot)
    assert [(ld.target, ld.mass) for ld in s.loads] == [("hand_r", kg), ("hand_l", kg)]
    assert [ld["mass"] for ld in s.to_dict()["loads"]] == [kg, kg]
    assert s.loads[0].force(2.0) == pytest.approx(kg * GRAVITY)


@pytest.mark.parametrize("robot", ["toro", "talos"])
@pytest.mark.parametrize("k", [0.25, 1.0, 2.5, 10])
def test_factor_times_the_robots_value(tmp_path, robot, k):
    s = load_scenario(_scenario(tmp_path, f"{{hand_payload: {k}}}", robot="toro"), robot=robot)
    assert s.robot == robot
    assert s.loads[0].mass == pytest.approx(k * _raw_payload(robot), rel=1e-15)
    assert s.loads[0].onset == 0.5 and s.loads[1].mass == 3.0  # a number stays kg
    d = s.to_dict()
    assert d["loads"][0] == {"frame": "hand_r", "mass": s.loads[0].mass, "onset": 0.5}
    again = tmp_path / "again.yaml"  # the resolved scenario reads back as the same loads, now in kg
    again.write_text(yaml.safe_dump(d))
    assert load_scenario(again).loads == s.loads


# -- errors ---------------------------------------------------------------------------------------------


def test_a_robot_without_hand_payload_is_an_error_naming_its_robot_file(tmp_path, robots):
    bare = copy_robot(robots, "bare")
    spec_file = _edit_spec(bare, "bare", "hand_payload: 5.0", "# no hand_payload")
    assert load_spec("bare", bare).hand_payload is None  # the key is optional
    path = _scenario(tmp_path, "{hand_payload: 1.0}", robot="bare", extra="settle_time: -1\n")
    with pytest.raises(ScenarioError) as e:
        load_scenario(path, bare)
    first, second = e.value.problems  # every problem of the file, in file order
    assert first.startswith(f"{path}:{MASS_LINE}: loads[0].mass.hand_payload: robot bare"), first
    assert str(spec_file) in first and "hand_payload" in first, first
    assert second.startswith(f"{path}:8: settle_time:"), second
    # the override names the robot the file is run on
    with pytest.raises(ScenarioError, match=rf"^{path}:{MASS_LINE}: .*{spec_file}"):
        load_scenario(_scenario(tmp_path, "{hand_payload: 1.0}"), bare, robot="bare")
    # kg need no hand_payload
    assert load_scenario(_scenario(tmp_path, "4.0", robot="bare"), bare).loads[0].mass == 4.0


@pytest.mark.parametrize(
    ("mass", "fragment"),
    [
        ("{hand_payload: 0}", "must be > 0"),
        ("{hand_payload: -1}", "must be > 0"),
        ("{hand_payload: 10.5}", "must be <= 10"),
        ("{hand_payload: heavy}", "expected a number"),
        ("{hand_payload: .nan}", "finite"),
        ("{hand_payload: 1, extra: 2}", "unknown key"),
        ("{}", "required key missing"),
    ],
)
def test_factor_out_of_range_is_an_error_at_its_line(tmp_path, mass, fragment):
    path = _scenario(tmp_path, mass, extra="duration: 3.0\n")  # a second problem: a duplicate key
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    first, *rest = e.value.problems
    assert first.startswith(f"{path}:{MASS_LINE}: loads[0].mass"), first
    assert fragment in first, first
    assert any("duration" in p and "duplicate" in p for p in rest), e.value.problems


def test_the_resolved_mass_stays_within_the_load_range(tmp_path, robots):
    _edit_spec(robots, "toro", "hand_payload: 5.0", "hand_payload: 100.0")
    assert load_scenario(_scenario(tmp_path, "{hand_payload: 2}"), robots).loads[0].mass == 200.0
    with pytest.raises(ScenarioError) as e:
        load_scenario(_scenario(tmp_path, "{hand_payload: 2.5}"), robots)
    (msg,) = e.value.problems
    assert msg.startswith(f"{tmp_path / 'relative.yaml'}:{MASS_LINE}: loads[0].mass.hand_payload:"), msg
    assert "250 kg" in msg and "mass <= 200 kg" in msg, msg


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("heavy", "expected a number"),
        ("[5.0]", "expected a number"),
        ("0", "must be > 0"),
        ("-2.5", "must be > 0"),
        ("250", "must be <= 200"),
    ],
)
def test_robot_yaml_hand_payload_errors_name_file_and_line(robots, value, fragment):
    path = _edit_spec(robots, "toro", "hand_payload: 5.0", f"hand_payload: {value}")
    with pytest.raises(ModelError) as e:
        load_spec("toro", robots)
    msg = str(e.value)
    assert msg.startswith(f"{path}:{_line(path, 'hand_payload:')}: hand_payload:"), msg
    assert fragment in msg, msg


# -- Talos's value follows its rule ---------------------------------------------------------------------


def _hand_chain_torques(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """At the standing posture, for the joints between the base and a hand: the static torque that holds
    the posture, the torque per kg hanging at each hand (both at once), the torque limits, the names."""
    robot = load_robot(name)
    model, data, q = robot.model, robot.model.createData(), robot.q_stand
    g = pin.computeGeneralizedGravity(model, data, q)[6:].copy()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    per_kg = np.zeros(robot.n)
    weight = np.array([0.0, 0.0, -GRAVITY])  # the force of 1 kg at a hand
    for role in robot.hands:
        J = pin.getFrameJacobian(model, data, robot.frame_ids[role], pin.LOCAL_WORLD_ALIGNED)[:3, 6:]
        per_kg -= J.T @ weight  # tau = g(q) - J^T F
    rows = [list(robot.frame_ids).index(role) for role in robot.hands]
    chain = robot.frame_support[rows][:, 6:].any(axis=0)
    names = [j for j, c in zip(robot.joint_names, chain, strict=True) if c]
    return g[chain], per_kg[chain], robot.tau_max[chain], names


def test_talos_hand_payload_satisfies_its_torque_rule():
    """The largest mass (rounded down to 10 g) that keeps every hand-chain joint at or below 0.8 of its
    limit with the posture's own torque: with it, every joint is within; 10 g more, one is not."""
    payload = load_spec("talos").hand_payload
    assert payload is not None
    g, per_kg, tau_max, names = _hand_chain_torques("talos")
    assert len(names) == 15  # torso yaw and 2 x 7 arm joints
    assert np.all(np.abs(g) <= FRACTION * tau_max), "the posture alone breaks the rule"

    def usage(m: float) -> np.ndarray:
        return np.abs(g + m * per_kg) / tau_max

    assert usage(payload).max() <= FRACTION, dict(zip(names, usage(payload).round(3), strict=True))
    assert usage(payload + ROUNDING_KG).max() > FRACTION, "not the largest mass the rule allows"
    assert usage(5.0).max() > 1.0  # the paper's 5 kg does not fit Talos: the reason for the rule
