"""Time series -> errors and the summary table (pure functions, no I/O).

Errors follow DESIGN.md §4: position error is the Euclidean distance, orientation error the angle
‖log₃(R_dᵀ R)‖ ∈ [0, π]. The summary (DESIGN.md §10, summary.csv) uses the rows with t >= 0 only, i.e.
after the settling phase.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

QUANTITIES: dict[str, str] = {
    "hand_r_pos_err": "m",
    "hand_r_rot_err": "rad",
    "hand_l_pos_err": "m",
    "hand_l_rot_err": "rad",
    "com_pos_err": "m",
    "com_rot_err": "rad",
}
SUMMARY_COLUMNS = ("scenario", "variant", "quantity", "unit", "peak", "rms", "steady_state")
_TIME_TOL = 1e-9  # s, so a sample exactly at t_end - window is inside the window despite round-off


def position_error(x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
    """‖x − x_d‖ over the last axis. x, x_d: (..., 3) → (...)."""
    return np.linalg.norm(np.asarray(x, dtype=float) - np.asarray(x_d, dtype=float), axis=-1)


def rotation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Angle ‖log₃(R_dᵀ R)‖ ∈ [0, π]. R, R_d: (..., 3, 3) → (...).

    θ = atan2(sin θ, cos θ) with sin θ = ‖vee(E − Eᵀ)‖/2 and cos θ = (tr E − 1)/2, E = R_dᵀ R: accurate to
    round-off over the whole range, where arccos alone loses half the digits near 0 and arcsin near π.
    """
    R = np.asarray(R, dtype=float)
    R_d = np.asarray(R_d, dtype=float)
    E = np.einsum("...ji,...jk->...ik", R_d, R)
    vee = np.stack(
        [E[..., 2, 1] - E[..., 1, 2], E[..., 0, 2] - E[..., 2, 0], E[..., 1, 0] - E[..., 0, 1]], axis=-1
    )
    sin = 0.5 * np.linalg.norm(vee, axis=-1)
    cos = 0.5 * (np.trace(E, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin, cos)


def summarize(
    df: pd.DataFrame, scenario: str, variant: str, quantities: Sequence[str], steady_state_window: float
) -> pd.DataFrame:
    """One row per quantity: peak = max |e|, rms = sqrt(mean e²), steady_state = mean e over the last
    `steady_state_window` seconds; all over the rows with t >= 0. `df` has a column `t` [s] and one column per
    quantity. Without rows at t >= 0 the statistics are NaN.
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
        if q not in df.columns:
            raise ValueError(f"summarize: the time series has no column {q!r}")
        e = run[q].to_numpy(dtype=float)
        if e.size == 0:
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
