"""--set overrides: applied to the file's tree, read by the same schema, named `--set PATH` in errors,
recorded, and part of the scenario hash."""

from __future__ import annotations

import pytest
import yaml
from helpers import ROOT

from hwbc_cli.errors import ScenarioError
from hwbc_cli.experiment.scenario import load_scenario, scenario_from_dict
from hwbc_cli.results.store import scenario_hash

COM_STEP = ROOT / "scenarios" / "com_step.yaml"
HAND_LOADS = ROOT / "scenarios" / "hand_loads.yaml"


def test_overrides_change_exactly_the_named_fields():
    base = load_scenario(COM_STEP)
    s = load_scenario(COM_STEP, overrides=["controller.gains.K_c=[1000,1000,2000]", "duration=4"])
    assert s.params.gains.K_c == (1000.0, 1000.0, 2000.0)
    assert s.duration == 4.0
    assert s.overrides == ("controller.gains.K_c=[1000,1000,2000]", "duration=4")
    a, b = base.to_dict(), s.to_dict()
    a["duration"], a["controller"]["gains"]["K_c"] = 4.0, [1000.0, 1000.0, 2000.0]
    assert a == b  # nothing else moved


def test_a_list_item_and_a_new_key_and_a_mapping_of_python_values():
    s = load_scenario(HAND_LOADS, overrides={"loads[1].mass": 2.5, "controller.friction": "pyramid"})
    assert [ld.mass for ld in s.loads] == [5.0, 2.5]  # hand_payload 5.0 x 1 stays on the right hand
    assert s.params.friction == "pyramid"
    assert s.overrides == ("loads[1].mass=2.5", "controller.friction=pyramid")
    rel = load_scenario(HAND_LOADS, overrides={"loads[0].mass": {"hand_payload": 0.5}})
    assert rel.loads[0].mass == pytest.approx(2.5)


def test_later_overrides_win():
    s = load_scenario(COM_STEP, overrides=["duration=4", "duration=5"])
    assert s.duration == 5.0


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("controller.gains.K_c=[1,2]", "--set controller.gains.K_c: expected 3 numbers, got 2"),
        ("controller.gains.K_c=[1,-2,3]", "--set controller.gains.K_c[1]: -2 must be > 0"),
        ("duration=1e9", "--set duration: 1e+09 must be <= 3600"),
        ("duration=abc", "--set duration: expected a number, got a string 'abc'"),
        ("duration=", "--set duration: expected a number, got null"),
        ("bogus=1", "--set bogus: unknown key; allowed: name, paper"),
        ("controller.gainz.K_c=1", "--set controller.gainz: unknown key; allowed: com_damping_z"),
        ("controller.friction=cone2", "--set controller.friction: 'cone2' is not one of"),
        ("loads[0].mass=3", "--set loads[0].mass: loads is not a list in the scenario"),
        ("duration", "--set duration: expected PATH=VALUE"),
        ("=4", "--set =4: expected PATH=VALUE"),
        ("a..b=1", "--set a..b: expected a field path"),
        ("loads[x]=1", "--set loads[x]: expected a field path"),
        ("duration=[1", "--set duration: invalid YAML value '[1'"),
    ],
)
def test_each_bad_override_is_one_line_naming_it(override, message):
    with pytest.raises(ScenarioError) as e:
        load_scenario(COM_STEP, overrides=[override])
    assert len(e.value.problems) == 1
    assert e.value.problems[0].startswith(message), e.value.problems[0]


def test_an_index_past_the_end_names_the_length():
    with pytest.raises(
        ScenarioError, match=r"--set loads\[2\]\.mass: loads\[2\]: the scenario's list has 2 items"
    ):
        load_scenario(HAND_LOADS, overrides=["loads[2].mass=1"])


def test_every_problem_is_reported_file_ones_first():
    text = COM_STEP.read_text().replace("duration: 8.0", "duration: -8.0")
    problems = None
    try:
        scenario_from_dict(yaml.safe_load(text), overrides=["controller.gains.K_c=[1]", "settle_time=-1"])
    except ScenarioError as e:
        problems = e.problems
    assert problems is not None and len(problems) == 3
    assert problems[0].startswith("<dict>: duration: -8 must be > 0")
    assert {p.split(":")[0] for p in problems[1:]} == {"--set controller.gains.K_c", "--set settle_time"}


def test_the_hash_covers_the_overrides_even_when_the_value_is_unchanged():
    base = load_scenario(COM_STEP)
    same = load_scenario(COM_STEP, overrides=["duration=8.0"])
    assert same.to_dict() == base.to_dict()
    assert scenario_hash(same) != scenario_hash(base)
    assert scenario_hash(load_scenario(COM_STEP)) == scenario_hash(base)  # and it is stable


def test_a_dict_scenario_equals_its_file_and_the_resolved_form_reads_back():
    base = load_scenario(COM_STEP)
    from_dict = scenario_from_dict(yaml.safe_load(COM_STEP.read_text()))
    assert from_dict.to_dict() == base.to_dict()
    s = load_scenario(COM_STEP, overrides=["controller.gains.K_c=[1000,1000,2000]"])
    again = scenario_from_dict(yaml.safe_load(yaml.safe_dump(s.to_dict())))
    assert again.to_dict() == s.to_dict()
    with pytest.raises(ScenarioError, match=r"^<dict>: duration: -1 must be > 0"):
        scenario_from_dict({**yaml.safe_load(COM_STEP.read_text()), "duration": -1})
