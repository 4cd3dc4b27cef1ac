"""Scenario loader: shipped files load; every bad input is one ScenarioError naming file, line and field."""

from __future__ import annotations

import copy
import math
import tempfile
from pathlib import Path

import pytest
import yaml
from conftest import yaml_paths
from helpers import ROOT, VALUES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hwbc_cli.control.params import ControllerParams, Gains
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import ScenarioError
from hwbc_cli.experiment.scenario import Load, TrajectorySpec, load_scenario, load_scenarios

SHIPPED = ("com_step", "com_rotation", "hand_step", "hand_trajectory", "hand_loads")  # the paper's
BEYOND_PAPER = ("push_recovery",)  # scenarios/ files the paper has no figure for
# A minimal robot file: the spec's required keys and an MJCF with the sites and bodies it names.
SPEC = (
    "robot_file: r.xml\nscene_file: r.xml\nframes: {hand_r: hand_r, hand_l: hand_l}\n"
    "contacts: {sole_r: {frame: sole_r, x: [-0.1, 0.1], y: [-0.05, 0.05]}}\ntorque_limits: {j: 1.0}\n"
    "hand_payload: 5.0\n"
)
MJCF = '<mujoco><worldbody><body name="torso"><site name="hand_r"/><site name="tip"/></body></worldbody></mujoco>'


# Line numbers matter: the error tests below replace or delete single lines of this file.
SINE_R = "    orientation: {kind: ramped_sine, axis: [1, 0, 0], %s, ramp_up: 1, hold: 1, ramp_down: 1}"
BASE = (
    "\n".join(
        [
            "name: test_case",  # 1
            "robot: minibot",
            "variants: [int_over_com, hro]",
            "settle_time: 1.0",
            "duration: 4.0",  # 5
            "evaluate: [com_pos_err, hand_r_pos_err]",
            "steady_state_window: 0.5",
            "references:",
            "  com:",
            "    position: {kind: step, time: 1.0, offset: [0, 0, 0.05]}",  # 10
            "  hand_r:",
            "    orientation: {kind: ramped_sine, axis: [1, 0, 0], amplitude_deg: 12, frequency: 0.5, "
            "ramp_up: 1, hold: 1, ramp_down: 1}",
            "  hand_l:",
            "    position: {kind: ramped_sine, direction: [0, 0, 2], amplitude: 0.1, frequency: 0.6, "
            "ramp_up: 1, hold: 1, ramp_down: 1, phase_deg: 180}",
            "loads:",  # 15
            "  - {frame: hand_r, mass: 5.0, onset: 1.0}",
            "controller:",
            "  qp_backend: clarabel",
            "  soft_order: [int, pose, com]",
            "  gains: {K_c: [1000, 1000, 2000], D_c: [100, 100, 0], K_pose: 5}",  # 20
            "  contact: {f_min: 20, mu: 0.5}",
        ]
    )
    + "\n"
)


def make_robots(root: Path) -> Path:
    """A fake robots dir: minimal robot files (no engine loads them), independent of the real robot."""
    for name in ("minibot", "toro"):
        (root / name).mkdir(parents=True)
        (root / name / "robot.yaml").write_text(f"name: {name}\n{SPEC}")
        (root / name / "r.xml").write_text(MJCF)
    (root / "not_a_robot").mkdir()
    return root


@pytest.fixture
def robots(tmp_path: Path) -> Path:
    return make_robots(tmp_path / "robots")


def write(directory: Path, text: str | bytes, name: str = "s.yaml") -> Path:
    p = directory / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def edit(line: int, new: str | None) -> str:
    """BASE with line `line` (1-based) replaced by `new`, or deleted if new is None."""
    lines = BASE.splitlines()
    if new is None:
        del lines[line - 1]
    else:
        lines[line - 1] = new
    return "\n".join(lines) + "\n"


def message(path: Path, robots: Path) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, robots)
    return str(info.value)


def test_base_scenario_resolves_defaults_and_overrides(tmp_path, robots):
    s = load_scenario(write(tmp_path, BASE), robots)
    assert s.variants == ("int_over_com", "hro") and s.duration == 4.0 and s.steady_state_window == 0.5
    assert set(s.references) == {"com", "hand_r", "hand_l"}
    assert s.references["com"].orientation == TrajectorySpec()
    assert s.references["hand_l"].position.direction == (0.0, 0.0, 1.0)  # normalised
    assert s.references["hand_l"].position.start == 0.0
    assert s.references["hand_r"].orientation.phase_deg == 0.0
    assert s.loads == (Load("hand_r", 5.0, 1.0),)
    assert s.params.qp_backend == "clarabel" and s.params.soft_order == ("int", "pose", "com")
    assert s.params.gains.K_c == (1000.0, 1000.0, 2000.0) and s.params.gains.K_pose == 5.0
    assert s.params.gains.L_c == Gains().L_c and s.params.friction == ControllerParams().friction
    assert s.params.contact.f_min == 20.0 and s.params.contact.Q_diag == ControllerParams().contact.Q_diag


def test_minimal_scenario_gets_all_defaults(tmp_path, robots):
    s = load_scenario(write(tmp_path, "name: m\nrobot: toro\nduration: 1\nevaluate: [com_pos_err]\n"), robots)
    assert s.variants == VARIANTS and s.settle_time == 2.0 and s.steady_state_window == 1.0
    assert s.loads == () and s.params == ControllerParams() and s.paper == ""


def test_to_dict_round_trips_through_the_loader(tmp_path, robots):
    s = load_scenario(write(tmp_path, BASE), robots)
    again = load_scenario(write(tmp_path, yaml.safe_dump(s.to_dict()), "again.yaml"), robots)
    assert again.to_dict() == s.to_dict()
    assert again == s.__class__(**{**s.__dict__, "path": again.path})


def test_plain_exponent_number_is_read_as_number(tmp_path, robots):
    s = load_scenario(write(tmp_path, edit(16, "  - {frame: hand_r, mass: 5e0, onset: 1.0}")), robots)
    assert s.loads[0].mass == 5.0


@pytest.mark.parametrize(
    "line, new, err_line, field, fragment",
    [
        (
            18,
            "  qp_backend: qpoases2",
            18,
            "controller.qp_backend",
            "'qpoases2' is not one of qpoases, clarabel",
        ),
        (4, "colour: red", 4, "colour", "unknown key; allowed: name, paper, description, robot"),
        (
            21,
            "  contact: {f_min: 20, mu: 0.5, grip: 1}",
            21,
            "controller.contact.grip",
            "allowed: f_min, mu, Q_diag",
        ),
        (5, "duration: long", 5, "duration", "expected a number, got a string 'long'"),
        (4, "settle_time: yes", 4, "settle_time", "expected a number, got a boolean"),
        (5, "duration: .nan", 5, "duration", "finite"),
        (20, "  gains: {K_c: [1000, x, 2000]}", 20, "controller.gains.K_c[1]", "expected a number"),
        (20, "  gains: {K_c: [1000, 2000]}", 20, "controller.gains.K_c", "expected 3 numbers, got 2"),
        (20, "  gains: {K_pose: [1, 2, 3]}", 20, "controller.gains.K_pose", "expected a number, got a list"),
        (2, None, 1, "robot", "required key missing"),
        (16, "  - {frame: hand_r, onset: 1.0}", 16, "loads[0].mass", "required key missing"),
        (5, "duration: 0", 5, "duration", "0 must be > 0"),
        (7, "steady_state_window: -1", 7, "steady_state_window", "must be > 0"),
        (7, "steady_state_window: 10", 7, "steady_state_window", "longer than the duration"),
        (4, "settle_time: -0.5", 4, "settle_time", "must be >= 0"),
        (
            10,
            "    position: {kind: step, time: -1, offset: [0, 0, 1]}",
            10,
            "references.com.position.time",
            ">= 0",
        ),
        (
            10,
            "    position: {kind: step, time: 9, offset: [0, 0, 1]}",
            10,
            "references.com.position.time",
            "not before the end",
        ),
        (16, "  - {frame: hand_r, mass: 5.0, onset: -2}", 16, "loads[0].onset", "must be >= 0"),
        (16, "  - {frame: hand_r, mass: 0, onset: 1}", 16, "loads[0].mass", "must be > 0"),
        (20, "  gains: {K_pose: 0}", 20, "controller.gains.K_pose", "must be > 0"),
        (20, "  gains: {D_c: [-1, 0, 0]}", 20, "controller.gains.D_c[0]", "must be >= 0"),
        (21, "  contact: {mu: 0}", 21, "controller.contact.mu", "must be > 0"),
        (
            18,
            "  friction: cone",
            18,
            "controller.friction",
            "'cone' (the exact friction cone, a second-order cone) needs qp_backend: clarabel, not daqp",
        ),
        (
            18,
            "  qp_backend: qpoases\n  friction: cone",
            19,
            "controller.friction",
            "needs qp_backend: clarabel, not qpoases",
        ),
        (
            12,
            SINE_R % "amplitude_deg: 12, frequency: 0",
            12,
            "references.hand_r.orientation.frequency",
            "must be > 0",
        ),
        (
            12,
            SINE_R.replace("[1, 0, 0]", "[0, 0, 0]") % "amplitude_deg: 12, frequency: 1",
            12,
            "references.hand_r.orientation.axis",
            "non-zero",
        ),
        (
            12,
            SINE_R % "amplitude: 0.2, frequency: 1",
            12,
            "references.hand_r.orientation.amplitude",
            "allowed: kind, axis, amplitude_deg",
        ),
        (
            12,
            SINE_R.replace("ramp_up: 1, hold: 1, ramp_down: 1", "ramp_up: 0, hold: 0, ramp_down: 0")
            % "amplitude_deg: 12, frequency: 1",
            12,
            "references.hand_r.orientation",
            "must be > 0",
        ),
        (
            10,
            "    position: {kind: sine}",
            10,
            "references.com.position.kind",
            "one of constant, step, ramped_sine",
        ),
        (2, "robot: tor", 2, "robot", "unknown robot 'tor'"),
        (11, "  hand_x:", 11, "references.hand_x", "unknown frame; allowed: com, hand_r, hand_l"),
        (16, "  - {frame: foot, mass: 5.0}", 16, "loads[0].frame", "'foot' is not a role (hand_r, hand_l"),
        (
            3,
            "variants: [int-over-com]",
            3,
            "variants[0]",
            "'int-over-com' is not one of int_over_com, com_over_int, hro",
        ),
        (3, "variants: [hro, hro]", 3, "variants[1]", "listed twice"),
        (3, "variants: []", 3, "variants", "must not be empty"),
        (
            6,
            "evaluate: [com_pos_err, hand_pos_err]",
            6,
            "evaluate[1]",
            "'hand_pos_err' is not one of hand_r_pos_err",
        ),
        (1, "name: ../evil", 1, "name", "not a simple identifier"),
        (19, "  soft_order: [int, pose]", 19, "controller.soft_order", "each of pose, int, com exactly once"),
        (4, "duration: 3.0", 5, "duration", "duplicate key"),
        (
            21,
            "  contact: [20, 0.5]",
            21,
            "controller.contact",
            "expected a mapping with keys f_min, mu, Q_diag",
        ),
        (3, "variants: {hro: 1}", 3, "variants", "expected a list of names"),
    ],
)
def test_error_names_file_line_and_field(tmp_path, robots, line, new, err_line, field, fragment):
    msg = message(write(tmp_path, edit(line, new)), robots)
    assert msg.startswith(f"{tmp_path / 's.yaml'}:{err_line}: {field}: "), msg
    assert fragment in msg, msg


@pytest.mark.parametrize(
    "text, prefix, fragment",
    [
        ("name: a\nrobot: [minibot\nduration: 1\n", "s.yaml:3: ", "invalid YAML"),
        ("name: a\n  bad: x\n", "s.yaml:2: ", "invalid YAML"),
        ("a: 1\n---\nb: 2\n", "s.yaml:2: ", "single document"),
        ('a: 1\nb: "\x01"\n', "s.yaml:2: ", "invalid YAML"),
        ("", "s.yaml:1: ", "empty"),
        ("# just a comment\n", "s.yaml:1: ", "empty"),
        ("- name\n- robot\n", "s.yaml:1: (top level): ", "expected a mapping"),
        ("just text\n", "s.yaml:1: (top level): ", "expected a mapping"),
        ("[" * 5000, "s.yaml", "invalid YAML"),
    ],
)
def test_file_level_errors(tmp_path, robots, text, prefix, fragment):
    msg = message(write(tmp_path, text), robots)
    assert msg.startswith(str(tmp_path / prefix)), msg
    assert fragment in msg, msg


def test_huge_file_is_rejected_before_parsing(tmp_path, robots):
    msg = message(write(tmp_path, b"[" * 1_000_001), robots)  # would be a YAML error if it were parsed
    assert str(tmp_path / "s.yaml") in msg and "1000000 bytes" in msg


def test_binary_and_missing_files(tmp_path, robots):
    assert "not UTF-8" in message(write(tmp_path, b"name: \xff\xfe\n"), robots)
    assert "no such file" in message(tmp_path / "nope.yaml", robots)


def test_robot_without_frames_is_reported(tmp_path, robots):
    (robots / "minibot" / "robot.yaml").write_text("name: minibot\nrobot_file: r.xml\nscene_file: r.xml\n")
    msg = message(write(tmp_path, BASE), robots)
    spec = robots / "minibot" / "robot.yaml"
    assert msg.startswith(f"{tmp_path / 's.yaml'}:2: robot: {spec}:1: frames: required key missing"), msg


def test_directory_loads_sorted_and_rejects_empty_or_duplicate(tmp_path, robots):
    d = tmp_path / "batch"
    d.mkdir()
    with pytest.raises(ScenarioError, match="no \\*.yaml"):
        load_scenarios([d], robots)
    write(d, BASE.replace("name: test_case", "name: b_case"), "b.yaml")
    write(d, BASE.replace("name: test_case", "name: a_case"), "a.yaml")
    assert [s.name for s in load_scenarios([d], robots)] == ["a_case", "b_case"]
    write(d, BASE.replace("name: test_case", "name: a_case"), "c.yaml")
    with pytest.raises(ScenarioError, match="c.yaml: name: 'a_case' is also the name of"):
        load_scenarios([d], robots)


def test_shipped_scenarios_load(tmp_path, robots):
    scenarios = load_scenarios([ROOT / "scenarios"], robots)
    assert sorted(s.name for s in scenarios) == sorted(SHIPPED + BEYOND_PAPER)
    for s in scenarios:
        assert s.path.stem == s.name and s.robot == "toro" and s.variants == VARIANTS
        assert s.name not in SHIPPED or (s.settle_time == 2.0 and s.paper.startswith("Fig."))
    by_name = {s.name: s for s in scenarios}
    assert by_name["com_step"].references["com"].position.offset == (0.0, 0.0, 0.05)
    assert by_name["hand_trajectory"].references["hand_l"].position.phase_deg == 180.0
    assert [load.mass for load in by_name["hand_loads"].loads] == [5.0, 5.0]


def test_shipped_scenarios_load_against_the_real_robots():
    if not (ROOT / "robots" / "toro" / "robot.yaml").is_file():
        pytest.skip("robots/toro/robot.yaml does not exist yet")
    assert len(load_scenarios([ROOT / "scenarios"], ROOT / "robots")) == len(SHIPPED + BEYOND_PAPER)


# -- fuzz ----------------------------------------------------------------------------------------------------

VALID = yaml.safe_load(BASE)


def _load_text(text: str) -> None:
    """Load `text` as a scenario: it either loads or raises ScenarioError; anything else fails the test."""
    with tempfile.TemporaryDirectory() as d:
        robots = make_robots(Path(d) / "robots")
        try:
            s = load_scenario(write(Path(d), text), robots)
        except ScenarioError as e:
            assert str(e).startswith(str(Path(d) / "s.yaml")), e
            return
        assert math.isfinite(s.duration) and s.duration > 0.0


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzzed_scenarios_raise_only_scenario_error(data):
    doc = copy.deepcopy(VALID)
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(list(yaml_paths(doc))))
        parent, key = doc, None
        for k in path:
            parent, key = (parent[key] if key is not None else parent), k
        target = parent[key] if key is not None else doc
        op = data.draw(st.sampled_from(["drop", "insert", "replace"]))
        if op == "drop" and key is not None:
            del parent[key]
        elif op == "insert" and isinstance(target, dict):
            target[data.draw(st.text(max_size=10))] = data.draw(VALUES)
        elif op == "insert" and isinstance(target, list):
            target.append(data.draw(VALUES))
        elif key is not None:
            parent[key] = data.draw(VALUES)
        else:
            doc = data.draw(VALUES)
    _load_text(yaml.safe_dump(doc, allow_unicode=True))


@settings(max_examples=200, deadline=None)
@given(
    st.text(
        alphabet=st.sampled_from([*"name:robot duration evaluate [],{}-\n'\"&*!#0.5e", "\t", "\x00"]),
        max_size=80,
    )
)
def test_fuzzed_text_raises_only_scenario_error(text):
    _load_text(text)


def test_plant_options_are_read_and_checked(tmp_path, robots):
    text = BASE + (
        "plant:\n  joint_friction: 2\n  model_error: {seed: 3, mass: 0.05, bodies: {torso: 1.1}}\n"
        "  torque: {lag: 0.002, delay: 1}\n  sensing: {q_noise: 1.0e-4, delay: 2}\n"
    )
    s = load_scenario(write(tmp_path, text), robots)
    assert s.plant.joint_friction == 2.0 and s.plant.model_error.bodies == {"torso": 1.1}
    assert s.plant.torque.delay == 1 and s.plant.sensing.delay == 2 and s.plant.model_error.seed == 3
    again = load_scenario(write(tmp_path, yaml.safe_dump(s.to_dict()), "again.yaml"), robots)
    assert again.plant == s.plant
    for bad, field, fragment in (
        ("  model_error: {bodies: {torsoo: 1.1}}", "plant.model_error.bodies.torsoo", "unknown body of robot minibot"),
        ("  torque: {delay: 1.5}", "plant.torque.delay", "must be a whole number"),
        ("  sensing: {q_noise: -1}", "plant.sensing.q_noise", "must be >= 0"),
        ("  model_error: {mass: 2}", "plant.model_error.mass", "must be <= 1"),
    ):  # fmt: skip
        msg = message(write(tmp_path, BASE + "plant:\n" + bad + "\n"), robots)
        assert msg.startswith(f"{tmp_path / 's.yaml'}:{len(BASE.splitlines()) + 2}: {field}: "), msg
        assert fragment in msg, msg


def test_a_folder_batch_reads_yml_files_too(tmp_path, robots):
    d = tmp_path / "batch"
    d.mkdir()
    write(d, BASE.replace("name: test_case", "name: b_case"), "b.yaml")
    write(d, BASE.replace("name: test_case", "name: a_case"), "a.yml")
    write(d, "not a scenario", "notes.txt")
    assert [s.name for s in load_scenarios([d], robots)] == ["a_case", "b_case"]
