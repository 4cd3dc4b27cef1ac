"""The paper's claims (DESIGN.md §2) as data, checked on summary tables.

Each claim compares one statistic of one quantity between variants as a ratio
    ratio = stat(subject) / reference(stat(others))
and holds when low <= ratio <= high. "Significantly smaller" is read as at most half
(ratio <= 0.5), "better" as ratio < 1, "comparable" as within a factor 2, "about equal" ("almost
the same performance", Sec. III) as within a factor 1.5 either way, and "negligible compared to"
as at most a fifth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd


@dataclass(frozen=True)
class Claim:
    scenario: str
    text: str  # the paper's words
    quantity: str
    stat: str  # peak | rms | steady_state
    subject: tuple[str, ...]  # ratio numerator: the largest of these
    others: tuple[str, ...]  # ratio denominator: the smallest of these
    low: float
    high: float


CLAIMS: tuple[Claim, ...] = (
    Claim("com_step", "Int-over-CoM: right-hand position error significantly smaller than HRO and CoM-over-Int",
          "hand_r_pos_err", "peak", ("int_over_com",), ("hro", "com_over_int"), 0.0, 0.5),
    Claim("com_step", "Int-over-CoM: right-hand orientation error significantly smaller than HRO and CoM-over-Int",
          "hand_r_rot_err", "peak", ("int_over_com",), ("hro", "com_over_int"), 0.0, 0.5),
    Claim("com_step", "CoM-over-Int a bit worse than HRO, but comparable",
          "hand_r_pos_err", "peak", ("com_over_int",), ("hro",), 1.0, 2.0),
    Claim("com_rotation", "Int-over-CoM and HRO both better than CoM-over-Int (right hand)",
          "hand_r_pos_err", "rms", ("int_over_com", "hro"), ("com_over_int",), 0.0, 1.0),
    Claim("com_rotation", "Int-over-CoM about equal to HRO (experiment: difference not as evident as in simulation)",
          "hand_r_pos_err", "rms", ("int_over_com",), ("hro",), 2 / 3, 1.5),
    Claim("hand_step", "CoM-over-Int: CoM position error significantly smaller than the other two",
          "com_pos_err", "peak", ("com_over_int",), ("hro", "int_over_com"), 0.0, 0.5),
    Claim("hand_trajectory", "CoM-over-Int best in CoM position error",
          "com_pos_err", "rms", ("com_over_int",), ("hro", "int_over_com"), 0.0, 1.0),
    Claim("hand_trajectory", "CoM-frame orientation error about equal for all three",
          "com_rot_err", "rms", ("hro", "int_over_com", "com_over_int"), ("hro", "int_over_com", "com_over_int"),
          0.0, 1.5),
    Claim("hand_loads", "HRO and Int-over-CoM: steady-state CoM error negligible compared to CoM-over-Int",
          "com_pos_err", "steady_state", ("hro", "int_over_com"), ("com_over_int",), 0.0, 0.2),
)  # fmt: skip


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    ratio: float  # NaN when a variant is missing
    held: bool | None  # None: not evaluated (missing runs)

    @property
    def label(self) -> str:
        return {True: "held", False: "NOT held", None: "not run"}[self.held]


def evaluate(claim: Claim, summary: pd.DataFrame) -> Verdict:
    """summary: rows of summary.csv (any scenarios). The ratio's numerator is the largest
    subject value, its denominator the smallest of the others (for 'about equal for all': max/min)."""
    rows = summary[(summary["scenario"] == claim.scenario) & (summary["quantity"] == claim.quantity)]
    values = dict(zip(rows["variant"], rows[claim.stat], strict=True))
    if any(v not in values for v in claim.subject + claim.others):
        return Verdict(claim, math.nan, None)
    num = max(values[v] for v in claim.subject)
    den = min(values[v] for v in claim.others)
    ratio = num / den if den > 0 else math.inf
    return Verdict(claim, ratio, claim.low <= ratio <= claim.high)


def evaluate_all(summary: pd.DataFrame) -> list[Verdict]:
    return [evaluate(c, summary) for c in CLAIMS]
