"""The paper's claims (DESIGN.md §2), carried by the scenario files (`claims:`, experiment/scenario.py
`Claim`), checked on summary tables.

Each claim compares one statistic of one quantity between variants as a ratio
    ratio = max(stat of subject) / min(stat of others)
and holds when low <= ratio <= high. The paper scenarios read "significantly smaller" as at most half
(ratio <= 0.5), "better" as ratio < 1, "comparable" as within a factor 2, "about equal" ("almost
the same performance", Sec. III) as within a factor 1.5 either way, and "negligible compared to"
as at most a fifth.

A claim is judged only on runs that ended `ok` and kept every joint off its limits: otherwise it
is `invalid` (a fallen run's errors say nothing about the controller's accuracy), never `held`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import pandas as pd

from hwbc_cli.experiment.scenario import Claim


@dataclass(frozen=True)
class Verdict:
    scenario: str
    claim: Claim
    ratio: float  # NaN when a variant is missing
    held: bool | None  # None: not judged (missing or invalid runs)
    why: str = ""  # for `invalid`: which runs did not end ok or touched a joint limit

    @property
    def label(self) -> str:
        if self.why:
            return f"invalid ({self.why})"
        return {True: "held", False: "NOT held", None: "not run"}[self.held]


def evaluate(scenario: str, claim: Claim, summary: pd.DataFrame) -> Verdict:
    """summary: rows of summary.csv (any scenarios; with `status` and `joint_limits` columns when the
    results have them). The ratio's numerator is the largest subject value, its denominator the
    smallest of the others (for 'about equal for all': max/min)."""
    return _judge(scenario, claim, summary.to_dict("records"))


def _judge(scenario: str, claim: Claim, summary: list[dict[str, Any]]) -> Verdict:
    """evaluate, on the summary's rows as records (plain Python: no pandas indexing per claim)."""
    rows = [r for r in summary if r["scenario"] == scenario and r["quantity"] == claim.quantity]
    values = {r["variant"]: r[claim.statistic] for r in rows}
    involved = tuple(dict.fromkeys(claim.subject + claim.others))
    if any(v not in values for v in involved):
        return Verdict(scenario, claim, math.nan, None)
    num = max(values[v] for v in claim.subject)
    den = min(values[v] for v in claim.others)
    ratio = num / den if den > 0 else math.inf
    bad = _not_ok(rows, involved)
    if bad:
        return Verdict(scenario, claim, ratio, None, ", ".join(bad))
    return Verdict(scenario, claim, ratio, claim.low <= ratio <= claim.high)


def _not_ok(rows: list[dict[str, Any]], variants: tuple[str, ...]) -> list[str]:
    """'variant status' or 'variant at joint limit (joints)' for the runs a claim cannot rest on."""
    out = []
    for row in rows:
        if row["variant"] not in variants:
            continue
        status = str(row.get("status", "ok"))
        limits = row.get("joint_limits", "")
        limits = "" if not isinstance(limits, str) else limits
        if status != "ok":
            out.append(f"{row['variant']} {status}")
        elif limits:
            out.append(f"{row['variant']} at joint limit {limits}")
    return out


def evaluate_all(summary: pd.DataFrame, claims: dict[str, tuple[Claim, ...]]) -> list[Verdict]:
    """Every scenario's claims (claims: scenario name → its claims) on the summary. The rows are
    turned into records once and split by scenario: filtering the whole frame per claim made a
    folder of 2000 scenarios cost 2000² row comparisons and pandas indexing (issue 29, item 10)."""
    rows: dict[str, list[dict[str, Any]]] = {}
    for r in summary.to_dict("records") if claims else []:
        rows.setdefault(r["scenario"], []).append(r)
    return [_judge(name, c, rows.get(name, [])) for name, cs in claims.items() for c in cs]
