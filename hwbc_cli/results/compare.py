"""`hwbc compare DIR`: the scenario × variant table and the paper's claims checked on it."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import HwbcError
from hwbc_cli.experiment.scenario import Claim
from hwbc_cli.results.claims import Verdict, evaluate_all

STATS = ("peak", "rms", "steady_state")


def load_results(folder: Path) -> tuple[pd.DataFrame, dict[str, tuple[Claim, ...]]]:
    """All DIR/<scenario>/summary.csv stacked, and each scenario's claims, read from the resolved
    scenario in the run.json of a run its summary includes."""
    files = sorted(folder.glob("*/summary.csv"))
    if not files:
        raise HwbcError(f"{folder}: no <scenario>/summary.csv found (run `hwbc run` first)")
    summary = pd.concat([pd.read_csv(f) for f in files], ignore_index=True)
    if "joint_limits" in summary:  # an empty cell is "no joint at a limit", not a missing value
        summary["joint_limits"] = summary["joint_limits"].astype(object).fillna("")
    claims: dict[str, tuple[Claim, ...]] = {}
    for scenario, grp in summary.groupby("scenario", sort=False):
        run_json = folder / str(scenario) / str(grp["variant"].iloc[0]) / "run.json"
        if run_json.is_file():
            resolved = json.loads(run_json.read_text()).get("scenario", {})
            claims[str(scenario)] = tuple(Claim.from_dict(c) for c in resolved.get("claims", []))
    return summary, claims


def metrics_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Rows: scenario, quantity, statistic; columns: the variants (value, with the run status if not
    ok and the joints that touched a limit)."""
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
                    notes = [str(by_variant.loc[v].get("status", "ok"))]
                    limits = by_variant.loc[v].get("joint_limits", "")
                    notes = [n for n in notes if n != "ok"] + ([f"joint limit: {limits}"] if limits else [])
                    row[v] = f"{val} ({'; '.join(notes)})" if notes else val
                else:
                    row[v] = "–"
            rows.append(row)
    return pd.DataFrame(rows)


def claims_table(verdicts: list[Verdict]) -> pd.DataFrame:
    rows = []
    for vd in verdicts:
        c = vd.claim
        rows.append({
            "scenario": vd.scenario, "claim (paper)": c.text,
            "ratio": f"{c.quantity} {c.statistic}: {'/'.join(c.subject)} vs {'/'.join(c.others)} = {vd.ratio:.3g}",
            "holds if": f"{c.low:g} ≤ ratio ≤ {c.high:g}", "verdict": vd.label,
        })  # fmt: skip
    return pd.DataFrame(rows)


def compare(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame, list[Verdict]]:
    summary, claims = load_results(folder)
    verdicts = evaluate_all(summary, claims)
    return metrics_table(summary), claims_table(verdicts), verdicts


def to_markdown(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)
