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
# the paper's five scenarios (scenarios/ also holds scenarios the paper does not have: push_recovery)
PAPER = ("com_rotation", "com_step", "hand_loads", "hand_step", "hand_trajectory")
PAPER_FILES = [ROOT / "scenarios" / f"{name}.yaml" for name in PAPER]


def run_folder(
    folder: Path | list[Path], out: Path, robot: str | None = None
) -> tuple[list[RunRecord], pd.DataFrame]:
    """Every scenario of the folder (or the files) with all its variants (on `robot` instead of the
    scenarios' own)."""
    scenarios = load_scenarios([folder] if isinstance(folder, Path) else folder, robots_dir(), robot=robot)
    records = run_batch([(s, v) for s in scenarios for v in s.variants], out, executor=2)
    summary, _ = load_results(out)
    return records, summary


def value(summary: pd.DataFrame, scenario: str, variant: str, quantity: str, stat: str) -> float:
    row = summary[
        (summary.scenario == scenario) & (summary.variant == variant) & (summary.quantity == quantity)
    ]
    assert len(row) == 1, (scenario, variant, quantity)
    return float(row[stat].iloc[0])


# Drift guard: a fresh run must reproduce the committed summaries. Runs are deterministic on one
# machine (bit-identical); the tolerance allows other BLAS builds and solver round-off, and is far
# below any behaviour change (a 10 % gain change moves these errors by several %).
DRIFT_RTOL, DRIFT_ATOL = 1e-2, 1e-6


def assert_reproduces(committed_folder: Path, fresh: pd.DataFrame) -> None:
    """Every statistic of the summaries in committed_folder/*/summary.csv equals the fresh one."""
    committed = pd.concat([pd.read_csv(p) for p in sorted(committed_folder.glob("*/summary.csv"))])
    key = ["scenario", "variant", "quantity"]
    merged = committed.merge(fresh, on=key, suffixes=("_ref", "_new"), how="outer", indicator=True)
    assert (merged["_merge"] == "both").all(), merged[merged["_merge"] != "both"][key]
    for stat in ("peak", "rms", "steady_state"):
        ref, new = merged[f"{stat}_ref"], merged[f"{stat}_new"]
        bad = merged[(new - ref).abs() > DRIFT_ATOL + DRIFT_RTOL * ref.abs()]
        assert bad.empty, bad[[*key, f"{stat}_ref", f"{stat}_new"]].to_string()
