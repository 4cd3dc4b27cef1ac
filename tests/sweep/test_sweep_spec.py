"""Sweep files: strict schema with file:line errors, every point resolved before anything runs (exit 2,
nothing written), scale axes and [*], stable point ids; the bisect search on a synthetic criterion."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from helpers import ROOT, hwbc

from hwbc_cli.sweep.runner import bisect_search
from hwbc_cli.sweep.spec import SweepError, load_sweep, points

HEAD = """name: t
scenarios: [scenarios/com_step.yaml]
set: {duration: 1.0, settle_time: 0.5, steady_state_window: 0.5, references.com.position.time: 0.2}
"""


def _file(tmp_path: Path, body: str, head: str = HEAD) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(head + body)
    return path


def test_grid_points_scale_elementwise_and_ids_are_stable(tmp_path):
    spec = load_sweep(_file(tmp_path, """axes:
  - {path: controller.gains.K_c, name: k, scale: true, values: [0.5, 2]}
  - {path: references.com.position.offset, name: step, values: [[0, 0, 0.02], [0, 0, 0.08]]}
"""))  # fmt: skip
    pts = points(spec, "rev")
    assert [p.values for p in pts] == [{"k": 0.5, "step": [0, 0, 0.02]}, {"k": 0.5, "step": [0, 0, 0.08]},
                                       {"k": 2, "step": [0, 0, 0.02]}, {"k": 2, "step": [0, 0, 0.08]}]  # fmt: skip
    assert pts[0].scenario.params.gains.K_c == (750.0, 750.0, 1500.0)  # TORO's (1500, 1500, 3000) × 0.5
    assert pts[3].scenario.references["com"].position.offset == (0.0, 0.0, 0.08)
    assert len({p.point_id for p in pts}) == 4
    assert [p.point_id for p in points(spec, "rev")] == [p.point_id for p in pts]  # stable
    assert all(a.point_id != b.point_id for a, b in zip(points(spec, "other-rev"), pts, strict=True))


def test_star_covers_every_item_and_random_sampling_is_seeded(tmp_path):
    head = (
        "name: t\nscenarios: [scenarios/hand_loads.yaml]\nset: {duration: 1.5, steady_state_window: 0.5, 'loads[0].onset': 0.2}\n"
        + "sampling: random\nsamples: 5\nseed: 3\n"
    )
    spec = load_sweep(
        _file(tmp_path, "axes:\n  - {path: 'loads[*].mass', name: kg, uniform: [0.5, 10]}\n", head)
    )
    pts = points(spec, "rev")
    assert len(pts) == 5 and all(0.5 <= p.values["kg"] <= 10 for p in pts)
    assert all(p.scenario.loads[0].mass == p.scenario.loads[1].mass == p.values["kg"] for p in pts)
    assert [p.values for p in points(spec, "rev")] == [p.values for p in pts]


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ("axes:\n  - {path: duration, linspace: [1, 2, 3], bogus: 1}\n", "s.yaml:5: axes[0].bogus: unknown key"),
        ("axes:\n  - {path: duration, uniform: [1, 2]}\n", "s.yaml:5: axes[0].uniform: only with sampling: random"),
        ("axes:\n  - {path: 'loads[5].mass', values: [1]}\n", "s.yaml:5: axes[0].values: com_step (toro), "
         "loads[5].mass=1: loads[5].mass: loads is not a list in the scenario"),
        ("axes:\n  - path: controller.gains.K_c\n    scale: true\n    values: [1, 0]\n",
         "s.yaml:7: axes[0].values: com_step (toro), controller.gains.K_c=0: controller.gains.K_c[0]: 0 must be > 0"),
        ("axes:\n  - {path: plant.model_error.bodies.torso, scale: true, values: [1.1]}\n",
         "s.yaml:5: axes[0].values: com_step (toro): scale: the scenario leaves plant.model_error.bodies.torso unset"),
        ("axes:\n  - {path: duration, bisect: [1, 2]}\n", "s.yaml:5: axes[0].tolerance: required with bisect"),
    ],
)  # fmt: skip
def test_bad_sweep_files_exit_2_with_one_line_per_problem_and_write_nothing(tmp_path, body, expected):
    path = _file(tmp_path, body)
    out = tmp_path / "out"
    p = hwbc("sweep", str(path), "--out", str(out))
    assert p.returncode == 2, p.stderr
    assert any(line.startswith(f"error: {path.parent}/{expected}") for line in p.stderr.splitlines()), (
        p.stderr
    )
    assert not out.exists()


def test_errors_are_collected_over_the_file(tmp_path):
    path = _file(
        tmp_path, "sampling: sideways\naxes:\n  - {path: 'a..b', values: [1]}\n  - {path: duration}\n"
    )
    with pytest.raises(SweepError) as e:
        load_sweep(path)
    assert [p.split(": ")[1] for p in e.value.problems] == ["sampling", "axes[0].path", "axes[1]"]
    assert e.value.problems[0].startswith(f"{path}:4: sampling: 'sideways' is not one of grid, random")


def test_the_example_sweeps_resolve():
    for f in sorted((ROOT / "sweeps").glob("*.yaml")):
        spec = load_sweep(f)
        assert points(spec, "rev"), f


@pytest.mark.parametrize("threshold", [0.0, 3.7, 9.99, 10.0, 12.0, -1.0])
def test_bisect_finds_a_synthetic_threshold_to_the_tolerance(threshold):
    calls = []

    def judge(batch):
        calls.append(len(batch))
        return {(k, x): x <= threshold * (1 + k) for k, x in batch}  # key k: threshold × (1 + k)

    found = bisect_search([0, 1], 0.0, 10.0, 0.01, judge)
    for k, b in found.items():
        t = threshold * (1 + k)
        assert b.complete
        if t < 0:
            assert b.largest_ok is None and b.smallest_bad == 0.0
        elif t >= 10:
            assert b.largest_ok == 10.0 and b.smallest_bad is None
        else:
            assert b.largest_ok <= t < b.smallest_bad and b.smallest_bad - b.largest_ok <= 0.01
            assert b.runs <= 2 + math.ceil(math.log2(10 / 0.01))
    assert calls[0] == 4  # both ends of both brackets in one batch


def test_bisect_stops_a_bracket_whose_run_was_lost():
    found = bisect_search(
        ["a"], 0.0, 1.0, 0.1, lambda batch: {(k, x): (None if 0 < x < 1 else x == 0) for k, x in batch}
    )
    assert not found["a"].complete and found["a"].largest_ok == 0.0 and found["a"].smallest_bad == 1.0


def test_yaml_12_numbers_are_numbers_and_a_value_listed_twice_is_refused(tmp_path):
    """PyYAML (YAML 1.1) reads 2e0 as a string: `scale: true needs numbers` refused it, where the
    scenario reader takes it as 2.0. And [2, 2.0, 2] counted 3 runs but made 2 point ids."""
    spec = load_sweep(
        _file(tmp_path, "axes:\n  - {path: controller.gains.K_c, name: k, scale: true, values: [2e0, 1]}\n")
    )
    assert [p.values["k"] for p in points(spec, "rev")] == [2.0, 1]
    quoted = _file(tmp_path, "axes:\n  - {path: name, name: n, values: ['2e0']}\n")
    with pytest.raises(SweepError, match="'2e0' is not a simple identifier"):  # quoted: still a string
        points(load_sweep(quoted), "rev")
    with pytest.raises(SweepError) as err:
        load_sweep(
            _file(
                tmp_path,
                "axes:\n  - {path: controller.gains.K_c, name: k, scale: true, values: [2, 2.0, 2]}\n",
            )
        )
    assert [p.split(": ", 1)[0] for p in err.value.problems] == [
        f"{tmp_path / 's.yaml'}:5"
    ] * 2  # values[1], [2]
    assert all("listed before" in p for p in err.value.problems)
