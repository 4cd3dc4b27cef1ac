"""The scenario's `contacts:` key (experiment/scenario.py): a bad support contact is one problem line
naming its field; a good one round-trips; the paper scenarios keep their hashes."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml
from helpers import ROOT

from hwbc_cli.errors import ScenarioError
from hwbc_cli.experiment.scenario import load_scenario, scenario_from_dict
from hwbc_cli.results.store import scenario_hash

FILE = ROOT / "scenarios" / "multi_contact" / "hand_on_table.yaml"
BASE = yaml.safe_load(FILE.read_text())
PAPER = ("com_step", "com_rotation", "hand_step", "hand_trajectory", "hand_loads")


def _with(change) -> dict:
    d = copy.deepcopy(BASE)
    change(d)
    return d


def _set(path: str, value):
    def change(d: dict) -> None:
        *head, last = path.split(".")
        for k in head:
            d = d.setdefault(k, {})
        d[last] = value

    return change


def _drop(path: str):
    def change(d: dict) -> None:
        *head, last = path.split(".")
        for k in head:
            d = d[k]
        del d[last]

    return change


HAND = "contacts.hand_r"
BAD = [
    (_set("contacts.hand_x", {"support": {"size": [0.3, 0.3, 0.05]}}), "contacts.hand_x: unknown role"),
    (_drop(f"{HAND}.support"), f"{HAND}.support: required key missing"),
    (_set(f"{HAND}.support.size", [0.3, 0.001, 0.05]), f"{HAND}.support.size[1]: 0.001 must be >= 0.01"),
    (_set(f"{HAND}.support.size", [0.3, 0.3]), f"{HAND}.support.size: expected 3 numbers, got 2"),
    (_set(f"{HAND}.support.offset", [0.0, 3.0, 0.0]), f"{HAND}.support.offset[1]: 3 must be <= 2"),
    (_set(f"{HAND}.support.legs", 4), f"{HAND}.support.legs: unknown key"),
    (_set(f"{HAND}.mu", 0), f"{HAND}.mu: 0 must be > 0"),
    (_set(f"{HAND}.f_min", -1.0), f"{HAND}.f_min: -1 must be >= 0"),
    (_set(f"{HAND}.f_des", 5.0), f"{HAND}.f_des: 5 N is below f_min 10 N"),
    (_set(f"{HAND}.point", [0.0, 0.0, -0.5]), f"{HAND}.point[2]: -0.5 must be >= -0.3"),
    (_set(f"{HAND}.Q_diag", [1e-3, 1e-3, 1e-3, 1, 1, 0]), f"{HAND}.Q_diag[5]: 0 must be >= 1e-06"),
    (_set(f"{HAND}.rectangle", [0.1, 0.1]), f"{HAND}.rectangle: unknown key"),
    (_set("contacts.hand_l", {"support": {"size": [0.3, 0.3, 0.05]}}), "contacts: every role"),
    (
        _set("references.hand_r", {"position": {"kind": "step", "time": 1.0, "offset": [0, 0, 0.1]}}),
        "references.hand_r: hand_r is a support contact",
    ),
    (
        _set("evaluate", ["com_pos_err", "hand_r_pos_err"]),
        "evaluate: hand_r_pos_err: hand_r is a support contact",
    ),
    (_set("references.com.position.ramp", -1.0), "references.com.position.ramp: -1 must be >= 0"),
]


@pytest.mark.parametrize(("change", "expected"), BAD, ids=[b[1].split(":")[0] for b in BAD])
def test_a_bad_contact_is_one_problem_naming_its_field(change, expected: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(_with(change))
    assert len(exc.value.problems) == 1, exc.value.problems
    assert exc.value.problems[0].startswith(f"<dict>: {expected}"), exc.value.problems[0]


def test_the_file_names_the_line(tmp_path: Path) -> None:
    text = FILE.read_text().replace("    mu: 0.4\n", "    mu: 11\n")
    line = text.splitlines().index("    mu: 11") + 1
    path = tmp_path / "bad_contact.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    (problem,) = exc.value.problems
    assert problem.startswith(f"{path}:{line}: {HAND}.mu: 11 must be <= 10 (0 < mu <= 10; dry friction")


def test_defaults_and_round_trip() -> None:
    s = load_scenario(FILE)
    (c,) = s.contacts
    assert (c.role, c.mu, c.f_min, c.f_des, c.support.size) == ("hand_r", 0.4, 10.0, 20.0, (0.3, 0.3, 0.05))
    d = _with(_set(HAND, {"support": {"size": [0.3, 0.3, 0.05]}}))
    (c,) = scenario_from_dict(d).contacts
    assert (c.point, c.mu, c.f_min, c.f_des, c.support.offset) == (
        (0.0, 0.0, 0.0),
        0.4,
        10.0,
        20.0,
        (0.0, 0.0, 0.0),
    )
    again = scenario_from_dict(s.to_dict())
    assert again.contacts == s.contacts and scenario_hash(again) == scenario_hash(s)


@pytest.mark.parametrize("name", PAPER)
def test_paper_scenarios_keep_their_hash(name: str) -> None:
    """No `contacts` key in a scenario without support contacts: the committed results stay theirs."""
    s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    assert not s.contacts and "contacts" not in s.to_dict()
    run = json.loads((ROOT / "results" / name / "int_over_com" / "run.json").read_text())
    assert scenario_hash(s) == run["scenario_hash"]
