"""robot.yaml → RobotSpec: strict, with file:line errors; frames by role, contacts, robot defaults."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import copy_robot, hwbc, short_scenario

from hwbc_cli.control.params import Gains, for_robot
from hwbc_cli.errors import ModelError
from hwbc_cli.model.robot import load_robot
from hwbc_cli.model.spec import load_spec


def _edit(root: Path, old: str, new: str) -> Path:
    p = root / "toro" / "robot.yaml"
    text = p.read_text()
    assert old in text, old
    p.write_text(text.replace(old, new))
    return p


def _line(path: Path, fragment: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if fragment in line)


@pytest.fixture
def robots(tmp_path: Path) -> Path:
    return copy_robot(tmp_path / "robots", "toro")


@pytest.mark.parametrize(
    ("old", "new", "marker", "field", "fragment"),
    [
        ("  r_hip_z: 130.0", "  r_hip_z: fast", "r_hip_z: fast", "torque_limits.r_hip_z", "expected a number"),
        ("  r_hip_z: 130.0", "  r_hip_z: -1", "r_hip_z: -1", "torque_limits.r_hip_z", "must be > 0"),
        ("  hand_l: hand_l\n", "  hand_l: hand_l\n  hand_x: hand_l\n", "hand_x", "frames.hand_x", "unknown role"),
        ("mu: 0.4, f_min: 50.0}\n  sole_l", "mu: 0, f_min: 50.0}\n  sole_l", "sole_r: {", "contacts.sole_r.mu", "must be > 0"),
        ("x: [-0.07, 0.13], y: [-0.045, 0.045], mu: 0.4, f_min: 50.0}\n  sole_l",
         "x: [0.07, 0.13], y: [-0.045, 0.045], mu: 0.4, f_min: 50.0}\n  sole_l", "sole_r: {", "contacts.sole_r.x",
         "must contain the frame origin"),
        ("scene_file: scene.xml", "scene_file: scene.xml\nbase_body: pelvis", "base_body", "base_body", "unknown key"),
        ("name: toro", "name: toro2", "name: toro2", "name", "differs from the folder's name"),
    ],
)  # fmt: skip
def test_spec_errors_name_file_line_and_field(robots, old, new, marker, field, fragment):
    _assert_error(robots, load_spec, old, new, marker, field + ":", fragment)


def _assert_error(robots, load, old, new, marker, field, fragment):  # type: ignore[no-untyped-def]
    path = _edit(robots, old, new)
    with pytest.raises(ModelError) as e:
        load("toro", robots)
    msg = str(e.value)
    assert msg.startswith(f"{path}:{_line(path, marker)}: {field}"), msg
    assert fragment in msg, msg


@pytest.mark.parametrize(
    ("old", "new", "marker", "field", "fragment"),
    [
        ("  hand_r: hand_r", "  hand_r: palm_r", "hand_r: palm_r", "frames.hand_r", "no site 'palm_r' (sites: sole_r"),
        ("  r_hip_z: 130.0\n", "", "torque_limits:", "torque_limits", "missing ['r_hip_z']"),
        ("  r_knee_y: 1.2", "  r_knee: 1.2", "standing_posture:", "standing_posture", "unknown joints ['r_knee']"),
        ("neck_z: 0.0", "neck_q: 0.0", "locked_joints:", "locked_joints.neck_q", "no joint 'neck_q'"),
    ],
)  # fmt: skip
def test_engine_level_errors_name_the_robot_file_line(robots, old, new, marker, field, fragment):
    """Checks that need the MJCF (sites and joints exist) still point at robot.yaml's line."""
    _assert_error(robots, load_robot, old, new, marker, field, fragment)


def test_robot_gains_are_the_defaults_and_checked(robots):
    path = _edit(
        robots, "standing_posture:", "gains: {K_pose: 20, K_c: [1000, 1000, 2000]}\nstanding_posture:"
    )
    params = for_robot(load_spec("toro", robots))
    assert params.gains.K_pose == 20.0 and params.gains.K_c == (1000.0, 1000.0, 2000.0)
    assert params.gains.K_hand == Gains().K_hand  # the rest stays Table II
    path.write_text(path.read_text().replace("K_pose: 20", "K_pos: 20"))
    with pytest.raises(ModelError, match=rf"{path}:{_line(path, 'gains:')}: gains.K_pos: unknown gain"):
        for_robot(load_spec("toro", robots))


def test_contacts_carry_their_own_parameters(robots):
    _edit(robots, "mu: 0.4, f_min: 50.0}\n  sole_l", "mu: 0.7, f_min: 30.0}\n  sole_l")
    c = load_spec("toro", robots).contacts
    assert c.names == ("sole_r", "sole_l")
    np.testing.assert_array_equal(c.array("mu"), [0.7, 0.4])
    np.testing.assert_array_equal(c.array("f_min"), [30.0, 50.0])
    np.testing.assert_array_equal(c.with_overrides(mu=0.5).array("mu"), [0.5, 0.5])


def test_renamed_hand_sites_give_the_standard_quantity_names(tmp_path):
    """Quantity and column names come from the roles: a robot that calls its hand sites otherwise
    runs and summarises as hand_r_…, and, its physics being TORO's, to the same numbers."""
    robots = copy_robot(tmp_path / "robots", "palms", {"hand_r": "palm_right", "hand_l": "palm_left"})
    robot = load_robot("palms", robots)
    assert robot.hands == ("hand_r", "hand_l") and robot.spec.frames["hand_r"] == "palm_right"
    scenario = short_scenario(tmp_path)
    env = {"HWBC_ROBOTS": str(robots)}
    summaries = []
    for name in ("toro", "palms"):
        res = hwbc(
            "run", str(scenario), "--robot", name, "--variant", "hro", "--out", str(tmp_path / name), env=env
        )
        assert res.returncode == 0, res.stderr
        summaries.append(pd.read_csv(tmp_path / name / "com_step" / "summary.csv"))
        cols = pd.read_csv(tmp_path / name / "com_step" / "hro" / "timeseries.csv", nrows=1).columns
        assert {"hand_r_pos_err", "ref_hand_l_x", "F_meas_sole_r_fz"} <= set(cols)
    toro, palms = summaries
    assert list(palms["quantity"]) == list(toro["quantity"]) == ["hand_r_pos_err", "hand_r_rot_err"]
    for stat in ("peak", "rms", "steady_state"):  # site names change nothing physical
        np.testing.assert_allclose(palms[stat], toro[stat], rtol=1e-9, atol=0)


def test_a_spec_is_read_again_whenever_its_file_changes(robots):
    """load_spec keeps the spec of a file's bytes (YAML's parser is most of a robot's load): the
    same bytes give the same spec object, an edit of the same length written at once after (the
    same mtime on a coarse clock) gives the new values."""
    first = load_spec("toro", robots)
    assert load_spec("toro", robots) is first
    path = _edit(robots, "mu: 0.4, f_min: 50.0}\n  sole_l", "mu: 0.7, f_min: 50.0}\n  sole_l")
    edited = load_spec("toro", robots)
    assert edited is not first and edited.contacts.array("mu")[0] == 0.7
    path.write_text(
        path.read_text().replace("mu: 0.7, f_min: 50.0}\n  sole_l", "mu: 0.4, f_min: 50.0}\n  sole_l")
    )
    assert load_spec("toro", robots).contacts.array("mu")[0] == 0.4
