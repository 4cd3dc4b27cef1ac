"""The command line for scripts: --set, --json, --print, a fresh folder by default, --quiet, NO_COLOR,
new-scenario, list --frames."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from helpers import ROOT, hwbc, short_scenario

from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.results.store import scenario_hash

COM_STEP = str(ROOT / "scenarios" / "com_step.yaml")


def test_validate_set_errors_are_one_line_each_and_exit_2():
    p = hwbc("validate", COM_STEP, "--set", "controller.gains.K_c=[1000,1000]", "--set", "duration=1e9",
             "--set", "controller.bogus=1")  # fmt: skip
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.splitlines()
    assert len(lines) == 3 and all(line.startswith("error: --set ") for line in lines)
    assert {line.split(":")[1].strip() for line in lines} == {
        "--set duration", "--set controller.bogus", "--set controller.gains.K_c"}  # fmt: skip


def test_validate_print_writes_the_resolved_scenario(tmp_path):
    p = hwbc("validate", COM_STEP, "--set", "controller.gains.K_c=[1000,1000,2000]", "--set", "duration=4",
             "--print")  # fmt: skip
    assert p.returncode == 0, p.stderr
    resolved = yaml.safe_load(p.stdout)
    assert resolved["duration"] == 4.0 and resolved["controller"]["gains"]["K_c"] == [1000.0, 1000.0, 2000.0]
    (tmp_path / "r.yaml").write_text(p.stdout)
    again = load_scenario(tmp_path / "r.yaml")  # a valid scenario file, equal to the overridden one
    assert again.to_dict() == load_scenario(COM_STEP, overrides=["controller.gains.K_c=[1000,1000,2000]",
                                                                 "duration=4"]).to_dict()  # fmt: skip
    two = hwbc("validate", COM_STEP, str(ROOT / "scenarios" / "hand_step.yaml"), "--print")
    assert [d["name"] for d in yaml.safe_load_all(two.stdout)] == ["com_step", "hand_step"]


def test_validate_json_ok_and_problems():
    p = hwbc("validate", str(ROOT / "scenarios"), "--json")
    assert p.returncode == 0
    out = json.loads(p.stdout)
    assert out["ok"] is True and out["problems"] == []
    names = [s["name"] for s in out["scenarios"]]
    assert names == sorted(
        ["com_rotation", "com_step", "hand_loads", "hand_step", "hand_trajectory", "push_recovery"]
    )
    first = out["scenarios"][0]
    assert set(first) == {"file", "ok", "name", "robot", "variants", "duration", "overrides", "scenario_hash"}
    assert first["scenario_hash"] == scenario_hash(load_scenario(first["file"]))
    bad = hwbc("validate", COM_STEP, "--json", "--set", "duration=-1")
    assert bad.returncode == 2
    assert json.loads(bad.stdout) == {"ok": False, "scenarios": [], "problems": [
        "--set duration: -1 must be > 0 (0 < duration <= 3600 s; at most an hour: 3.6 million control ticks)"]}  # fmt: skip


def test_run_defaults_to_a_fresh_folder_records_the_overrides_and_prints_json(tmp_path):
    path = short_scenario(tmp_path)
    p = hwbc("run", str(path), "--variant", "hro", "--set", "controller.gains.K_c=[1000,1000,2000]", "--json",
             "-q", cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    folder = Path(out["folder"])
    assert folder.parent == Path("runs") and (tmp_path / folder).is_dir()
    assert out["ok"] is True and out["not_started"] == 0 and out["interrupted"] is None
    assert [(r["scenario"], r["variant"], r["status"]) for r in out["runs"]] == [("com_step", "hro", "ok")]
    info = json.loads((tmp_path / folder / "com_step" / "hro" / "run.json").read_text())
    assert info["overrides"] == ["controller.gains.K_c=[1000,1000,2000]"]
    assert info["scenario"]["controller"]["gains"]["K_c"] == [1000.0, 1000.0, 2000.0]
    assert p.stderr == ""  # --quiet: no bars, no notes
    # a second run goes to another folder, and says where
    again = hwbc("run", str(path), "--variant", "hro", cwd=tmp_path)
    assert again.returncode == 0
    assert "note: results in runs/" in again.stderr
    folders = sorted(x.name for x in (tmp_path / "runs").iterdir())
    assert len(folders) == 2 and folder.name in folders
    other = json.loads((tmp_path / "runs" / folders[1] / "com_step/hro/run.json").read_text())
    assert other["scenario_hash"] != info["scenario_hash"] and other["overrides"] == []


def test_no_color_means_no_escape_codes(tmp_path):
    env = {"NO_COLOR": "1", "TERM": "xterm-256color", "FORCE_COLOR": ""}
    p = hwbc("validate", COM_STEP, "--set", "duration=-1", env=env)
    assert p.returncode == 2 and "\x1b[" not in p.stderr
    coloured = hwbc("validate", COM_STEP, "--set", "duration=-1", env={"FORCE_COLOR": "1", "NO_COLOR": ""})
    assert "\x1b[" in coloured.stderr  # the check above can fail: with colour forced there are codes


def test_new_scenario_writes_a_valid_commented_file(tmp_path):
    p = hwbc("new-scenario", "my_step", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "my_step.yaml").read_text()
    s = load_scenario(tmp_path / "my_step.yaml")
    assert s.name == "my_step" and s.claims == ()  # the paper's claims are commented out
    assert "#     name*: com_step" in text and "# claims:" in text
    base = load_scenario(COM_STEP)
    assert s.references == base.references and s.duration == base.duration
    again = hwbc("new-scenario", "my_step", cwd=tmp_path)
    assert again.returncode == 2 and "exists (--force" in again.stderr
    loads = hwbc("new-scenario", "load2", "--from", "hand_loads", "--out", "x.yaml", cwd=tmp_path)
    assert loads.returncode == 0 and load_scenario(tmp_path / "x.yaml").loads
    bad = hwbc("new-scenario", "1bad", cwd=tmp_path)
    assert bad.returncode == 2 and "not a simple identifier" in bad.stderr
    unknown = hwbc("new-scenario", "x", "--from", "nope", cwd=tmp_path)
    assert unknown.returncode == 2 and "no such scenario (scenarios: com_rotation, com_step" in unknown.stderr


@pytest.mark.parametrize("robot", ["toro", "talos"])
def test_list_frames_names_what_a_scenario_accepts(robot, tmp_path):
    p = hwbc("list", "--frames", "--json")
    assert p.returncode == 0, p.stderr
    rows = [r for r in json.loads(p.stdout) if r["robot"] == robot]
    kinds: dict[str, str] = {}
    for r in rows:  # on TORO a role and its site share a name: the role comes first
        kinds.setdefault(r["name"], r["kind"])
    assert kinds["com"] == "com" and kinds["hand_r"] == "role" and kinds["sole_l"] == "contact"
    bodies = [r["name"] for r in rows if r["kind"] == "body"]
    assert len(bodies) > 10
    # every listed load frame is accepted by a scenario, and a name not listed is refused
    for name in ("hand_r", "sole_l", bodies[-1]):
        path = short_scenario(tmp_path, f"{robot}.yaml", **{"robot: toro": f"robot: {robot}"})
        assert hwbc("validate", str(path), "--set", f"loads=[{{frame: {name}, mass: 1}}]").returncode == 0
    refused = hwbc("validate", str(path), "--set", "loads=[{frame: no_such_body, mass: 1}]")
    assert refused.returncode == 2 and "is not a role" in refused.stderr


def test_list_json_has_the_documented_keys():
    rows = json.loads(hwbc("list", "--json").stdout)
    assert {r["robot"] for r in rows} == {"toro", "talos"}
    assert all(set(r) == {"robot", "actuated_joints", "mass_kg", "height_m", "joints"} for r in rows)
    toro = next(r for r in rows if r["robot"] == "toro")
    assert toro["actuated_joints"] == len(toro["joints"]) == 25
