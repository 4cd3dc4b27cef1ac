"""A robot folder may come from someone else: the files it loads stay inside it, and what hwbc says
about a file that is not one of its own formats quotes none of it (issue 29, security item 3).

Every case plants the hostile reference in a real copy of robots/toro and loads it with the real
reader (and MuJoCo where it matters); a secret line in the outside file must never reach a message."""

from __future__ import annotations

from pathlib import Path

import pytest

from hwbc_cli.errors import ModelError
from hwbc_cli.model.robot import load_robot
from hwbc_cli.model.spec import OUTSIDE_ENV, load_spec
from tests.helpers import copy_robot, hwbc

SECRET = "root:$6$s3cr3t-hash-do-not-print:19000:0:99999:7:::"


def _robots(tmp_path: Path) -> Path:
    root = copy_robot(tmp_path / "robots", "toro")
    (tmp_path / "outside.txt").write_text(SECRET + "\ndaemon:*:19000:0:99999:7:::\n")
    return root


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_a_robot_yaml_linked_outside_is_refused_and_not_echoed(tmp_path):
    root = _robots(tmp_path)
    (root / "toro" / "robot.yaml").unlink()
    (root / "toro" / "robot.yaml").symlink_to(tmp_path / "outside.txt")
    with pytest.raises(ModelError, match="outside the robot folder") as err:
        load_spec("toro", root)
    assert "s3cr3t" not in str(err.value) and "daemon" not in str(err.value)
    res = hwbc("list", env={"HWBC_ROBOTS": str(root)})
    assert res.returncode == 2 and "s3cr3t" not in res.stdout + res.stderr


def test_a_robot_yaml_that_is_not_one_is_named_but_not_quoted(tmp_path):
    root = _robots(tmp_path)
    (root / "toro" / "robot.yaml").write_text((tmp_path / "outside.txt").read_text())
    with pytest.raises(ModelError, match=r"robot.yaml:1: \(top level\): not a robot file") as err:
        load_spec("toro", root)
    assert "s3cr3t" not in str(err.value) and "root:" not in str(err.value)


def test_a_scenario_file_that_is_not_one_is_named_but_not_quoted(tmp_path):
    other = tmp_path / "shadow"
    other.write_text(SECRET + "\nsecret_key: 1234\n")
    res = hwbc("validate", str(other))
    assert res.returncode == 2
    assert "not a scenario file" in res.stderr
    assert "s3cr3t" not in res.stderr and "secret_key" not in res.stderr and "1234" not in res.stderr


@pytest.mark.parametrize(
    "file, old, new, line",
    [
        ("robot.yaml", "robot_file: toro.xml", "robot_file: ../../outside.xml", "robot.yaml:"),
        ("scene.xml", '<include file="toro.xml"/>', '<include file="toro.xml"/><include file="../../extra.xml"/>', "scene.xml:3"),
        ("toro.xml", '<compiler angle="radian"/>', '<compiler angle="radian"/><asset><mesh name="m" file="../../../outside.stl"/></asset>', "toro.xml:3"),
        ("toro.xml", '<compiler angle="radian"/>', '<compiler angle="radian" meshdir="/etc"/>', "toro.xml:3"),
    ],
    ids=["robot_file", "scene include", "mesh", "meshdir"],
)  # fmt: skip
def test_robot_files_outside_the_folder_are_refused_with_file_and_line(
    tmp_path, monkeypatch, file, old, new, line
):
    root = _robots(tmp_path)
    (tmp_path / "outside.xml").write_text((root / "toro" / "toro.xml").read_text())
    (tmp_path / "extra.xml").write_text('<mujoco><option gravity="0 0 -3"/></mujoco>\n')
    _edit(root / "toro" / file, old, new)
    with pytest.raises(ModelError, match="outside the robot folder") as err:
        load_spec("toro", root)
    assert line in str(err.value)
    monkeypatch.setenv(OUTSIDE_ENV, "1")  # the explicit option: then it is the user's choice
    if file != "toro.xml":  # (the mesh does not exist; meshdir=/etc has no meshes to load)
        load_spec("toro", root)


def test_the_digest_covers_every_included_file(tmp_path, monkeypatch):
    """An included file with another gravity changes the robot's digest (and so every scenario hash
    and sweep point id): results of the two robots never mix. The engine sees the gravity too."""
    root = _robots(tmp_path)
    (root / "toro" / "extra.xml").write_text('<mujoco><option gravity="0 0 -9.81"/></mujoco>\n')
    _edit(root / "toro" / "scene.xml", '<include file="toro.xml"/>', '<include file="toro.xml"/><include file="extra.xml"/>')  # fmt: skip
    before = load_spec("toro", root)
    assert [p.name for p in before.extra_files] == ["extra.xml"]
    digest = before.digest
    (root / "toro" / "extra.xml").write_text('<mujoco><option gravity="0 0 -3"/></mujoco>\n')
    after = load_spec("toro", root)
    assert after is not before  # robot.yaml did not change, an included file did: read anew
    assert after.digest != digest
    robot = load_robot("toro", root)
    assert robot.mj_model.opt.gravity[2] == pytest.approx(-3.0)
