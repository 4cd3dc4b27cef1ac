"""Time series -> the summary table (pure functions, no I/O).

The errors are computed by the run loop (experiment/quantities.py). The summary (DESIGN.md §10,
summary.csv) uses the rows with t >= 0 only, i.e. after the settling phase. A per-run quantity
(quantities.PER_RUN: com_recovery_time) is one number, written in the peak column, rms and
steady_state left empty; cop_excursion's rows without a loaded contact (NaN) are left out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from hwbc_cli.experiment.quantities import PER_RUN, QUANTITIES, recovery_time

SUMMARY_COLUMNS = ("scenario", "variant", "quantity", "unit", "peak", "rms", "steady_state")
# summary.csv: the statistics, then the run's status and the joints that touched a limit ("+"-joined)
RUN_COLUMNS = ("status", "joint_limits")
_TIME_TOL = 1e-9  # s, so a sample exactly at t_end - window is inside the window despite round-off


def summarize(
    df: pd.DataFrame,
    scenario: str,
    variant: str,
    quantities: Sequence[str],
    steady_state_window: float,
    push_end: float | None = None,
) -> pd.DataFrame:
    """One row per quantity: peak = max |e|, rms = sqrt(mean e²), steady_state = mean e over the last
    `steady_state_window` seconds; all over the rows with t >= 0. `df` has a column `t` [s] and one column per
    quantity. Without rows at t >= 0 the statistics are NaN. com_recovery_time: quantities.recovery_time
    of com_pos_err after push_end (the scenario's last push's end; NaN without one), as the peak.
    """
    if "t" not in df.columns:
        raise ValueError("summarize: the time series has no column 't'")
    if steady_state_window <= 0.0:
        raise ValueError(f"summarize: steady_state_window must be > 0, got {steady_state_window}")
    run = df[df["t"] >= 0.0]
    t = run["t"].to_numpy(dtype=float)
    rows: list[dict[str, Any]] = []
    for q in quantities:
        if q not in QUANTITIES:
            raise ValueError(f"summarize: unknown quantity {q!r}; known: {', '.join(QUANTITIES)}")
        if q in PER_RUN:
            after = math.nan if push_end is None else push_end
            peak = recovery_time(t, run["com_pos_err"].to_numpy(dtype=float), after)
            rows.append({"scenario": scenario, "variant": variant, "quantity": q, "unit": QUANTITIES[q],
                         "peak": peak, "rms": math.nan, "steady_state": math.nan})  # fmt: skip
            continue
        if q not in df.columns:
            raise ValueError(f"summarize: the time series has no column {q!r}")
        e = run[q].to_numpy(dtype=float)
        if q == "cop_excursion":  # rows where no contact carried load have no CoP
            keep = ~np.isnan(e)
            e, t_q = e[keep], t[keep]
            if e.size == 0:
                peak = rms = steady = float("nan")
            else:
                peak, rms = float(np.max(e)), float(np.sqrt(np.mean(e**2)))
                steady = float(np.mean(e[t_q >= t.max() - steady_state_window - _TIME_TOL]))
        elif e.size == 0:
            peak = rms = steady = float("nan")
        else:
            peak = float(np.max(np.abs(e)))
            rms = float(np.sqrt(np.mean(e**2)))
            steady = float(np.mean(e[t >= t.max() - steady_state_window - _TIME_TOL]))
        rows.append(
            {
                "scenario": scenario,
                "variant": variant,
                "quantity": q,
                "unit": QUANTITIES[q],
                "peak": peak,
                "rms": rms,
                "steady_state": steady,
            }
        )
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
