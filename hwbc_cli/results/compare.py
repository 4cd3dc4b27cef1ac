"""`hwbc compare DIR`: the scenario × variant table and the paper's claims checked on it."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import HwbcError
from hwbc_cli.results.claims import Verdict, evaluate_all

STATS = ("peak", "rms", "steady_state")


def load_results(folder: Path) -> tuple[pd.DataFrame, dict[tuple[str, str], str]]:
    """All DIR/<scenario>/summary.csv stacked, and the status of every DIR/<scenario>/<variant>/run.json."""
    files = sorted(folder.glob("*/summary.csv"))
    if not files:
        raise HwbcError(f"{folder}: no <scenario>/summary.csv found (run `hwbc run` first)")
    summary = pd.concat([pd.read_csv(f) for f in files], ignore_index=True)
    status = {}
    for run_json in sorted(folder.glob("*/*/run.json")):
        info = json.loads(run_json.read_text())
        status[(run_json.parent.parent.name, run_json.parent.name)] = info.get("status", "?")
    return summary, status


def metrics_table(summary: pd.DataFrame, status: dict[tuple[str, str], str]) -> pd.DataFrame:
    """Rows: scenario, quantity, statistic; columns: the variants (value, with the run status if not ok)."""
    variants = [v for v in VARIANTS if v in set(summary["variant"])]
    rows = []
    for (scenario, quantity), grp in summary.groupby(["scenario", "quantity"], sort=False):
        unit = grp["unit"].iloc[0]
        by_variant = grp.set_index("variant")
        for stat in STATS:
            row = {"scenario": scenario, "quantity": f"{quantity} [{unit}]", "statistic": stat}
            for v in variants:
                if v in by_variant.index:
                    val = f"{by_variant.loc[v, stat]:.3g}"
                    st = status.get((scenario, v), "ok")
                    row[v] = val if st == "ok" else f"{val} ({st})"
                else:
                    row[v] = "–"
            rows.append(row)
    return pd.DataFrame(rows)


def claims_table(verdicts: list[Verdict]) -> pd.DataFrame:
    rows = []
    for vd in verdicts:
        c = vd.claim
        rows.append({
            "scenario": c.scenario, "claim (paper)": c.text,
            "ratio": f"{c.quantity} {c.stat}: {'/'.join(c.subject)} vs {'/'.join(c.others)} = {vd.ratio:.3g}",
            "holds if": f"{c.low:g} ≤ ratio ≤ {c.high:g}", "verdict": vd.label,
        })  # fmt: skip
    return pd.DataFrame(rows)


def compare(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame, list[Verdict]]:
    summary, status = load_results(folder)
    verdicts = evaluate_all(summary)
    return metrics_table(summary, status), claims_table(verdicts), verdicts


def to_markdown(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)
