"""A broken robot folder is bad input (issue 13): `hwbc list`, `validate` and `run` refuse it with exit 2
and one `error: FILE:LINE: field: …` line (`error: FILE: …` where there is no line), and nothing written.

Each case breaks a copy of robots/toro. The CLI test runs one command per case (list, validate or run,
spread over the cases; a few variants of other cases, cli=False, only in-process), the unit tests every
case through load_robot, and through load_spec + check_mjcf_names where no engine is needed."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import pytest
from helpers import copy_robot, hwbc, short_scenario

from hwbc_cli.control.params import for_robot
from hwbc_cli.errors import ModelError
from hwbc_cli.model.robot import load_robot
from hwbc_cli.model.spec import check_mjcf_names, load_spec, robot_folders

Edit = Callable[[Path], None]  # breaks the robot folder robots/toro


def _sub(old: str, new: str, file: str = "robot.yaml") -> Edit:
    def edit(folder: Path) -> None:
        p = folder / file
        text = p.read_text()
        assert old in text, (file, old)
        p.write_text(text.replace(old, new, 1))

    return edit


def _write(text: str, file: str = "robot.yaml") -> Edit:
    return lambda folder: (folder / file).write_text(text)


def _rm(file: str) -> Edit:
    return lambda folder: (folder / file).unlink()


def _truncate(folder: Path) -> None:
    p = folder / "robot.yaml"
    text = p.read_text()
    p.write_text(text[: text.index("sole_l:") + 30])  # stops inside the flow sequence `x: [...`


def _spare_folder(folder: Path) -> None:
    (folder.parent / "spare").mkdir()


class Case(NamedTuple):
    command: str  # list | validate | run
    edit: Edit
    field: str  # the field the message names ("" for a message about the whole file)
    marker: str | int | None  # the reported robot.yaml line: a fragment unique to it, its number, or None
    fragment: str  # what the message must say
    robot: str = "toro"  # the folder the message is about
    cli: bool = True  # False: a variant of a CLI case, checked in-process only (keeps the file fast)


TAU = "  r_hip_z: 130.0"
MOTOR = '    <motor name="r_hip_z" joint="r_hip_z" gear="1" ctrllimited="true" ctrlrange="-130 130"/>\n'

CASES = {
    # the file itself
    "robot.yaml missing": Case("validate", _rm("robot.yaml"), "", None, "no such file"),
    "robot.yaml empty": Case("list", _write(""), "(top level)", 1, "the file is empty"),
    "robot.yaml truncated": Case("validate", _truncate, "", "sole_l:", "invalid YAML"),
    "robot.yaml not a mapping": Case("list", _write("- toro\n"), "(top level)", "- toro", "expected a mapping"),
    "duplicate key": Case(
        "validate", _sub("locked_joints:", "scene_file: scene.xml  # again\nlocked_joints:"), "scene_file",
        "# again", "duplicate key",
    ),
    "duplicate joint": Case(
        "list", _sub("  r_hip_x: 176.0", "  r_hip_z: 176.0"), "torque_limits.r_hip_z", "r_hip_z: 176.0",
        "duplicate key", cli=False,
    ),
    "unknown key": Case("validate", _sub("locked_joints:", "feet: 2\nlocked_joints:"), "feet", "feet: 2", "unknown key"),
    "name differs": Case("list", _sub("name: toro", "name: toro2"), "name", "name: toro2", "differs from the folder's", cli=False),
    "folder without robot.yaml": Case("list", _spare_folder, "", None, "no such file", robot="spare"),
    # the MJCF files
    "scene missing": Case("validate", _rm("scene.xml"), "scene_file", "scene_file:", "no such file"),
    "scene not XML": Case("run", _write("<mujoco><worldbody>", "scene.xml"), "scene_file", "scene_file:",
                          "scene.xml is not well-formed XML"),
    "scene rejected by MuJoCo": Case("validate", _sub("<option ", "<bogus/><option ", "scene.xml"), "scene_file",
                                     "scene_file:", "MuJoCo cannot load scene.xml: XML Error: Schema violation"),
    "scene without a motor": Case("list", _sub(MOTOR, "", "scene.xml"), "scene_file", "scene_file:",
                                  "joint 'r_hip_z' needs exactly one actuator"),
    "robot file missing": Case("list", _rm("toro.xml"), "robot_file", "robot_file:", "no such file"),
    "robot file not XML": Case("validate", _write("<mujoco>\n<worldbody>\n", "toro.xml"), "robot_file", "robot_file:",
                               "toro.xml is not well-formed XML"),
    # joint names against the model
    "torque limit of no joint": Case("run", _sub(TAU, "  r_hip_q: 130.0"), "torque_limits.r_hip_q", "r_hip_q:",
                                     "no joint 'r_hip_q' in toro.xml"),
    "torque limit missing": Case("list", _sub(TAU + "\n", ""), "torque_limits", "torque_limits:",
                                 "one limit per actuated joint; missing ['r_hip_z']"),
    "torque limit of a locked joint": Case("validate", _sub(TAU, TAU + "\n  neck_z: 10.0"), "torque_limits.neck_z",
                                           "neck_z: 10.0", "'neck_z' is locked", cli=False),
    "locked joint of no joint": Case("list", _sub("neck_z: 0.0", "neck_q: 0.0"), "locked_joints.neck_q",
                                     "locked_joints:", "no joint 'neck_q' in toro.xml"),
    "posture of no joint": Case("validate", _sub("  r_knee_y: 1.2", "  r_knee: 1.2"), "standing_posture",
                                "standing_posture:", "unknown joints ['r_knee']"),
    "posture of a locked joint": Case("list", _sub("  r_knee_y: 1.2", "  r_knee_y: 1.2\n  neck_y: 0.3"),
                                      "standing_posture", "standing_posture:", "locked joints ['neck_y']", cli=False),
    "posture outside the joint range": Case("validate", _sub("  r_knee_y: 1.2", "  r_knee_y: 3.0"),
                                            "standing_posture.r_knee_y", "r_knee_y: 3.0",
                                            "3 rad is outside the joint's range [-0.1, 2.4]"),
    "unknown gain": Case("list", _sub("locked_joints:", "gains: {K_foo: 1}\nlocked_joints:"), "gains.K_foo",
                         "gains:", "unknown gain"),
    # torque limits
    "torque limit not a number": Case("list", _sub(TAU, "  r_hip_z: fast"), "torque_limits.r_hip_z",
                                      "r_hip_z: fast", "expected a number, got a string 'fast'"),
    "torque limit zero": Case("validate", _sub(TAU, "  r_hip_z: 0"), "torque_limits.r_hip_z", "r_hip_z: 0",
                              "0 must be > 0"),
    "torque limit negative": Case("validate", _sub(TAU, "  r_hip_z: -130.0"), "torque_limits.r_hip_z",
                                  "r_hip_z: -130", "-130 must be > 0"),
    "torque limit inf": Case("list", _sub(TAU, "  r_hip_z: .inf"), "torque_limits.r_hip_z", "r_hip_z: .inf",
                             "must be a finite number"),
    "torque limit nan": Case("validate", _sub(TAU, "  r_hip_z: .nan"), "torque_limits.r_hip_z", "r_hip_z: .nan",
                             "must be a finite number"),
    # contact geometry and parameters
    "rectangle too short": Case("list", _sub("x: [-0.07, 0.13], y", "x: [-0.07], y"), "contacts.sole_r.x",
                                "sole_r: {", "expected 2 numbers, got 1"),
    "rectangle too long": Case("validate", _sub("x: [-0.07, 0.13], y", "x: [-0.07, 0.13, 0.2], y"),
                               "contacts.sole_r.x", "sole_r: {", "expected 2 numbers, got 3"),
    "rectangle not numbers": Case("list", _sub("x: [-0.07, 0.13], y", "x: [-0.07, wide], y"),
                                  "contacts.sole_r.x[1]", "sole_r: {", "expected a number, got a string 'wide'"),
    "rectangle a number": Case("validate", _sub("x: [-0.07, 0.13], y", "x: 0.13, y"), "contacts.sole_r.x",
                               "sole_r: {", "expected a list of 2 numbers", cli=False),
    "rectangle without the origin": Case("list", _sub("y: [-0.045, 0.045]", "y: [-0.045, 0.0]"),
                                         "contacts.sole_r.y", "sole_r: {", "must contain the frame origin strictly"),
    "mu zero": Case("validate", _sub("mu: 0.4", "mu: 0"), "contacts.sole_r.mu", "sole_r: {", "0 must be > 0"),
    "f_min negative": Case("list", _sub("f_min: 50.0", "f_min: -5"), "contacts.sole_r.f_min", "sole_r: {",
                           "-5 must be >= 0"),
    "f_min above the weight": Case("run", _sub("f_min: 50.0", "f_min: 700.0"), "contacts.sole_r.f_min",
                                   "sole_r: {", "f_min add up to 750 N, not less than the robot's weight 749.5 N"),
    # frames
    "hand on a sole": Case("run", _sub("  hand_r: hand_r", "  hand_r: sole_r"), "frames.hand_r", "hand_r: sole_r",
                           "site 'sole_r' is already the frame of contacts.sole_r.frame"),
    "two roles on one site": Case("validate", _sub("  hand_l: hand_l", "  hand_l: hand_r"), "frames.hand_l",
                                  "hand_l: hand_r", "site 'hand_r' is already the frame of frames.hand_r"),
    "two contacts on one site": Case("list", _sub("sole_l: {frame: sole_l", "sole_l: {frame: sole_r"),
                                     "contacts.sole_l.frame", "sole_l: {",
                                     "site 'sole_r' is already the frame of contacts.sole_r.frame", cli=False),
    "hand on no site": Case("validate", _sub("  hand_r: hand_r", "  hand_r: palm_r"), "frames.hand_r",
                            "hand_r: palm_r", "no site 'palm_r' (sites: sole_r, sole_l, hand_r, hand_l)"),
    "sole on a body": Case("list", _sub("frame: sole_r", "frame: foot_r"), "contacts.sole_r.frame", "sole_r: {",
                           "no site 'foot_r' (sites: sole_r, sole_l, hand_r, hand_l); 'foot_r' is a body", cli=False),
    "role missing": Case("validate", _sub("  hand_l: hand_l\n", ""), "frames.hand_l", "hand_r: hand_r",
                         "required role missing", cli=False),
}  # fmt: skip


@pytest.fixture
def robots(tmp_path: Path) -> Path:
    return copy_robot(tmp_path / "robots", "toro")


def _expected(robots: Path, case: Case) -> str:
    """`FILE:LINE: field: ` (or `FILE: `) of the message about the broken robot."""
    path = robots / case.robot / "robot.yaml"
    if case.marker is None:
        return f"{path}: "
    line = case.marker
    if isinstance(line, str):
        found = [i for i, text in enumerate(path.read_text().splitlines(), 1) if line in text]
        assert len(found) == 1, (case.marker, found)
        line = found[0]
    return f"{path}:{line}: " + (f"{case.field}: " if case.field else "")


@pytest.mark.parametrize(
    "case", [c for c in CASES.values() if c.cli], ids=[n for n, c in CASES.items() if c.cli]
)
def test_cli_refuses_a_broken_robot_with_one_line(robots, tmp_path, case):
    case.edit(robots / "toro")
    out = tmp_path / "out"
    args = {
        "list": ["list"],
        "validate": ["validate", str(short_scenario(tmp_path))],
        "run": ["run", str(short_scenario(tmp_path)), "--variant", "hro", "--out", str(out)],
    }[case.command]
    res = hwbc(*args, env={"HWBC_ROBOTS": str(robots)})
    assert res.returncode == 2, res.stdout + res.stderr
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert _expected(robots, case) in lines[0], lines[0]
    assert case.fragment in lines[0], lines[0]
    assert "Traceback" not in res.stderr
    assert not out.exists()  # nothing written (and for list and validate, nothing asked for)


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_load_robot_names_file_line_and_field(robots, case):
    """What `hwbc list` does per robot, in-process: load_robot, then the robot's gains (for_robot)."""
    case.edit(robots / "toro")
    with pytest.raises(ModelError) as e:
        for_robot(load_robot(case.robot, robots).spec)
    msg = str(e.value)
    assert msg.startswith(_expected(robots, case)), msg
    assert case.fragment in msg and "\n" not in msg, msg


ENGINE_LEVEL = (  # need the compiled models: load_spec lets them pass, load_robot refuses them
    "scene rejected by MuJoCo",
    "scene without a motor",
    "posture outside the joint range",
    "f_min above the weight",
)


@pytest.mark.parametrize("name", [n for n in CASES if n not in (*ENGINE_LEVEL, "unknown gain")])
def test_the_spec_and_the_mjcf_names_tell_without_an_engine(robots, name):
    """Everything robot.yaml and the names in the MJCF can tell is refused before an engine loads."""
    case = CASES[name]
    case.edit(robots / "toro")
    with pytest.raises(ModelError) as e:
        check_mjcf_names(load_spec(case.robot, robots))
    assert str(e.value).startswith(_expected(robots, case)), str(e.value)


@pytest.mark.parametrize("name", ENGINE_LEVEL)
def test_engine_level_cases_pass_the_names(robots, name):
    CASES[name].edit(robots / "toro")
    check_mjcf_names(load_spec("toro", robots))


def test_an_intact_copy_loads_and_validates(robots, tmp_path):
    robot = load_robot("toro", robots)
    assert robot.n == 25 and robot.spec.mjcf_names["joint"][:2] == ("r_hip_z", "r_hip_x")
    res = hwbc("validate", str(short_scenario(tmp_path)), env={"HWBC_ROBOTS": str(robots)})
    assert res.returncode == 0 and res.stdout.count(": ok") == 1, res.stderr


def test_robot_folders_skip_hidden_and_private_folders(robots):
    for name in (".git", "__pycache__", "spare"):
        (robots / name).mkdir()
    (robots / "README.md").write_text("robots\n")
    assert robot_folders(robots) == ["spare", "toro"]
    assert robot_folders(robots / "nowhere") == []


def test_each_distinct_robot_is_loaded_once_before_anything_runs(tmp_path, monkeypatch):
    import hwbc_cli.model.robot as robot_module
    from hwbc_cli import cli

    calls: list[tuple[str, Path]] = []
    monkeypatch.setattr(robot_module, "load_robot", lambda name, root=None: calls.append((name, root)))
    first = short_scenario(tmp_path, "a.yaml")
    second = short_scenario(tmp_path, "b.yaml", **{"name: com_step": "name: com_step_b"})
    assert [s.name for s in cli._load([first, second], debug=False)] == ["com_step", "com_step_b"]
    assert [name for name, _ in calls] == ["toro"]


# -- the scene holds exactly the locked joints -------------------------------------------------------------


def _edit(folder: Path, file: str, old: str, new: str) -> None:
    text = (folder / file).read_text()
    assert old in text, (file, old)
    (folder / file).write_text(text.replace(old, new, 1))


@pytest.mark.parametrize(
    ("edits", "expected"),
    [
        (  # locked for the controller, free in MuJoCo: the plant would let it swing
            [
                (
                    "robot.yaml",
                    "locked_joints: {neck_z: 0.0, neck_y: 0.0}",
                    "locked_joints: {neck_z: 0.0, neck_y: 0.0, r_wrist_x: 0.0}",
                ),
                ("robot.yaml", "  r_wrist_x: 20.0\n", ""),
            ],
            "locked_joints.r_wrist_x: scene.xml does not hold it",
        ),
        (
            [("scene.xml", 'joint1="neck_z" polycoef="0 0 0 0 0"', 'joint1="neck_z" polycoef="0.3 0 0 0 0"')],
            "locked_joints.neck_z: 0 rad, but scene.xml holds it at 0.3",
        ),
        (
            [
                (
                    "scene.xml",
                    '<joint name="lock_neck_y" joint1="neck_y" polycoef="0 0 0 0 0"/>',
                    '<joint name="lock_neck_y" joint1="neck_y" polycoef="0 0 0 0 0"/>\n    '
                    '<joint name="lock_wrist" joint1="r_wrist_x" polycoef="0 0 0 0 0"/>',
                )
            ],
            "locked_joints: scene.xml also holds r_wrist_x fixed",
        ),
    ],
    ids=["locked_here_free_there", "another_value", "held_there_free_here"],
)
def test_the_scene_holds_exactly_the_locked_joints(tmp_path, edits, expected):
    root = copy_robot(tmp_path, "bot")
    for file, old, new in edits:
        _edit(root / "bot", file, old, new)
    with pytest.raises(ModelError, match="robot.yaml:[0-9]+: " + re.escape(expected)):
        load_robot("bot", root)
