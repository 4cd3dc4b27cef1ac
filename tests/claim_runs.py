"""Run a folder of scenarios once per test module (all variants, two processes) and load the results."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from hwbc_cli.experiment.scenario import load_scenarios
from hwbc_cli.model.robot import robots_dir
from hwbc_cli.results.compare import load_results
from hwbc_cli.results.store import RunRecord
from hwbc_cli.run.base import run_batch

ROOT = Path(__file__).resolve().parent.parent


def run_folder(folder: Path, out: Path, robot: str | None = None) -> tuple[list[RunRecord], pd.DataFrame]:
    """Every scenario of the folder with all its variants (on `robot` instead of the scenarios' own)."""
    scenarios = load_scenarios([folder], robots_dir(), robot=robot)
    records = run_batch([(s, v) for s in scenarios for v in s.variants], out, executor=2)
    summary, _ = load_results(out)
    return records, summary


def value(summary: pd.DataFrame, scenario: str, variant: str, quantity: str, stat: str) -> float:
    row = summary[
        (summary.scenario == scenario) & (summary.variant == variant) & (summary.quantity == quantity)
    ]
    assert len(row) == 1, (scenario, variant, quantity)
    return float(row[stat].iloc[0])
