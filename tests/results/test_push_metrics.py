"""The disturbance metrics (experiment/quantities.py, results/metrics.py) on synthetic series with
known answers, the push-limit bisection on a synthetic criterion, and the paper scenarios untouched."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hwbc_cli.experiment.quantities import cop_excursion, recovery_time
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.pushlimit import bisect_threshold
from hwbc_cli.results.compare import _check_row
from hwbc_cli.results.metrics import summarize
from hwbc_cli.results.store import scenario_hash

ROOT = Path(__file__).resolve().parents[2]
T = np.round(np.arange(0.0, 5.0 + 1e-9, 0.005), 6)  # the time series' 200 Hz grid
SOLE_X, SOLE_Y = (
    (np.array([-0.07, -0.07]), np.array([0.13, 0.13])),
    (np.array([-0.045] * 2), np.array([0.045] * 2)),
)


def test_recovery_time_of_an_exponential_decay():
    """e = 20 mm · exp(-(t - 0.6) / 0.5) after a push ending at 0.6 s leaves the 5 mm band at
    0.6 + 0.5 ln 4 = 1.2931 s: the first sample inside is 1.295 s, 0.695 s after the push."""
    err = np.where(T < 0.6, 0.0, 0.02 * np.exp(-(T - 0.6) / 0.5))
    assert recovery_time(T, err, 0.6) == pytest.approx(0.695, abs=1e-9)
    assert recovery_time(T, err, 0.6, band=0.03) == 0.0  # never outside a 30 mm band


def test_recovery_time_counts_from_the_last_exit_and_is_inf_if_never():
    err = np.zeros_like(T)
    err[(T >= 1.0) & (T < 1.5)] = 0.01
    err[(T >= 2.0) & (T < 2.25)] = 0.006  # back out of the band once more
    assert recovery_time(T, err, 0.6) == pytest.approx(2.25 - 0.6, abs=1e-9)
    err[T > 4.0] = 0.01  # outside at the end: it never settled
    assert recovery_time(T, err, 0.6) == math.inf
    err[T > 4.0] = np.nan  # no value counts as outside
    assert recovery_time(T, err, 0.6) == math.inf
    assert math.isnan(recovery_time(T, err, 6.0))  # no sample after the push


def _wrench(cop_x: float, cop_y: float, fz: float) -> list[float]:
    """A contact wrench (force; moment about the frame origin) of a normal force fz at (cop_x, cop_y)."""
    return [3.0, -2.0, fz, cop_y * fz, -cop_x * fz, 0.1]


def test_cop_excursion_is_the_normalised_distance_to_the_worst_sole_edge():
    centre = (0.03, 0.0)
    rows = np.array(
        [
            _wrench(*centre, 400.0) + _wrench(*centre, 400.0),  # both CoPs at their centres: 0
            _wrench(0.13, 0.0, 400.0) + _wrench(0.03, 0.0, 400.0),  # right CoP on the toe edge: 1
            _wrench(0.08, 0.0225, 300.0) + _wrench(-0.02, -0.0, 500.0),  # 0.5 either way, left 0.5
            _wrench(0.03, 0.09, 300.0) + _wrench(0.03, 0.0, 500.0),  # outside at the side: 2
            _wrench(0.03, 0.0, 800.0) + _wrench(0.5, 0.0, 5.0),  # an unloaded sole is left out: 0
            _wrench(0.0, 0.0, 5.0) + _wrench(0.0, 0.0, -1.0),  # nothing loaded: NaN
        ]
    )
    got = cop_excursion(rows, SOLE_X, SOLE_Y)
    np.testing.assert_allclose(got[:5], [0.0, 1.0, 0.5, 2.0, 0.0], atol=1e-12)
    assert math.isnan(got[5])
    assert cop_excursion(rows[1], SOLE_X, SOLE_Y) == pytest.approx(1.0)  # one row, as the loop calls it


def test_summary_rows_of_the_push_quantities():
    err = np.where(T < 0.6, 0.0, 0.02 * np.exp(-(T - 0.6) / 0.5))
    cop = np.full_like(T, 0.2)
    cop[(T > 0.6) & (T < 0.7)] = 0.9
    cop[T > 4.9] = np.nan
    df = pd.DataFrame({"t": np.concatenate([[-0.5], T]), "com_pos_err": np.concatenate([[1.0], err]),
                       "cop_excursion": np.concatenate([[5.0], cop])})  # fmt: skip
    s = summarize(df, "p", "hro", ["com_pos_err", "com_recovery_time", "cop_excursion"], 1.0, push_end=0.6)
    rows = s.set_index("quantity")
    assert rows.loc["com_recovery_time", "peak"] == pytest.approx(0.695)
    assert rows.loc["com_recovery_time", ["rms", "steady_state"]].isna().all()
    assert rows.loc["com_recovery_time", "unit"] == "s" and rows.loc["cop_excursion", "unit"] == "1"
    assert rows.loc["cop_excursion", "peak"] == pytest.approx(0.9)  # the settling row (5.0) is not counted
    assert rows.loc["cop_excursion", "steady_state"] == pytest.approx(0.2)  # NaN rows left out
    no_push = summarize(df, "p", "hro", ["com_recovery_time"], 1.0)
    assert math.isnan(no_push["peak"].iloc[0])


def test_compare_reads_a_per_run_quantity():
    row = {"scenario": "p", "variant": "hro", "quantity": "com_recovery_time", "unit": "s",
           "peak": "inf", "rms": "", "steady_state": "", "status": "ok", "joint_limits": ""}  # fmt: skip
    stats, wrong = _check_row(row, "p")
    assert wrong == [] and stats["peak"] == math.inf
    _, wrong = _check_row({**row, "rms": "0.5"}, "p")
    assert wrong == [
        "rms of com_recovery_time is 0.5, but com_recovery_time is one number per run (peak; rms empty)"
    ]
    _, wrong = _check_row({**row, "quantity": "com_pos_err", "unit": "m"}, "p")
    assert wrong  # a time-series quantity still needs every statistic


@pytest.mark.parametrize("threshold", [0.3, 13.37, 31.9, 250.0])
def test_bisection_finds_a_monotone_threshold_to_the_tolerance(threshold):
    calls = []

    def survives(x: float) -> bool:
        calls.append(x)
        return x <= threshold

    th = bisect_threshold(survives, 16.0, abs_tol=0.5, rel_tol=0.02)
    assert th.survived <= threshold < th.failed
    assert th.failed - th.survived <= max(0.5, 0.02 * th.survived)
    assert [x for x, _ in th.evaluations] == calls and len(calls) <= 12


def test_bisection_stops_at_the_largest_value():
    th = bisect_threshold(lambda x: True, 16.0, max_value=100.0)
    assert (th.survived, th.failed) == (100.0, math.inf)
    assert [x for x, _ in th.evaluations] == [16.0, 32.0, 64.0, 100.0]


@pytest.mark.parametrize("robot, folder", [("toro", "results"), ("talos", "results/talos")])
def test_the_paper_scenarios_keep_their_hash(robot, folder):
    """Pushes are left out of a resolved scenario without them: the committed results stay current."""
    for name in ("com_rotation", "com_step", "hand_loads", "hand_step", "hand_trajectory"):
        s = load_scenario(ROOT / "scenarios" / f"{name}.yaml", robot=robot)
        for run in sorted((ROOT / folder / name).glob("*/run.json")):
            assert json.loads(run.read_text())["scenario_hash"] == scenario_hash(s), run
        assert "pushes" not in s.to_dict() and s.disturbances == s.loads
