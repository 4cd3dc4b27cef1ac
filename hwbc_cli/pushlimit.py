"""The largest push each variant survives (README "Pushes"; `hwbc push-limit`).

A push of fixed duration on the floating base (the pelvis), in one horizontal direction, is scaled by
a bisection over its impulse until the largest impulse the robot survives (the run ends `ok`) and
the smallest it does not (`fell`) are within the tolerance. Each evaluation is one short run
through the Python API (api.run, the scenario file with `pushes` and the timing overridden), so it
is recorded like any run (run.json; the time series is deleted unless kept: ~1 MB each).

The bisection assumes survival is monotone in the impulse (a larger push in the same direction
never helps); `bisect_threshold` is the search alone, testable on any monotone criterion.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from hwbc_cli import api
from hwbc_cli.errors import HwbcError
from hwbc_cli.results.store import write_atomic

# world-frame unit directions; both robots stand facing +x (their soles reach further to +x), left is +y
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "forward": (1.0, 0.0, 0.0),
    "backward": (-1.0, 0.0, 0.0),
    "sideways": (0.0, 1.0, 0.0),
}
# short runs keep a bisection affordable (~4 s of simulated time, 5-10 s of wall time per run)
SETTLE_TIME = 1.0  # s before t = 0
PUSH_START = 0.5  # s
PUSH_DURATION = 0.1  # s
RUN_DURATION = 3.0  # s after t = 0: the push is over at 0.6 s; a robot that is still up at 3 s has recovered
MAX_IMPULSE = 1000.0  # N·s: the scenario schema's bound on a push's impulse


@dataclass
class Threshold:
    """The result of a bisection: `survived` (largest value seen to survive), `failed` (smallest seen
    to fail; inf if even max_value survived), and every evaluation in order."""

    survived: float
    failed: float
    evaluations: list[tuple[float, bool]] = field(default_factory=list)

    @property
    def width(self) -> float:
        return self.failed - self.survived


def bisect_threshold(
    survives: Callable[[float], bool],
    first: float,
    *,
    abs_tol: float = 0.5,
    rel_tol: float = 0.02,
    max_value: float = MAX_IMPULSE,
) -> Threshold:
    """The threshold of a criterion that holds below it and fails above it (monotone), to within
    max(abs_tol, rel_tol · survived): `first` is the first value tried; while it survives the value
    doubles (up to max_value), then the bracket [survived, failed] is halved. 0 counts as surviving
    (no push) without an evaluation."""
    if not (0.0 < first <= max_value and 0.0 < abs_tol < math.inf and 0.0 <= rel_tol < 1.0):
        raise ValueError(f"bisect_threshold: need 0 < first <= max_value ({max_value:g}), 0 < abs_tol < inf and "
                         f"0 <= rel_tol < 1, got first {first:g}, abs_tol {abs_tol:g}, rel_tol {rel_tol:g}")  # fmt: skip
    evaluations: list[tuple[float, bool]] = []

    def test(x: float) -> bool:
        ok = bool(survives(x))
        evaluations.append((x, ok))
        return ok

    lo, hi, x = 0.0, math.inf, first
    while hi == math.inf:
        if test(x):
            lo = x
            if x >= max_value:
                return Threshold(lo, math.inf, evaluations)
            x = min(2.0 * x, max_value)
        else:
            hi = x
    while hi - lo > max(abs_tol, rel_tol * lo):
        mid = 0.5 * (lo + hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return Threshold(lo, hi, evaluations)


def check_options(first: float, abs_tol: float, rel_tol: float) -> None:
    """`hwbc push-limit`'s --first, --tol and --rel-tol as bisect_threshold needs them; HwbcError (one
    line naming the option) otherwise."""
    if not 0.0 < first <= MAX_IMPULSE:  # also NaN
        raise HwbcError(
            f"--first: {first:g} N·s must be > 0 and <= {MAX_IMPULSE:g} (the first impulse tried)"
        )
    if not 0.0 < abs_tol < math.inf:
        raise HwbcError(f"--tol: {abs_tol:g} N·s must be > 0 and finite (the bracket's final width)")
    if not 0.0 <= rel_tol < 1.0:
        raise HwbcError(f"--rel-tol: {rel_tol:g} must be >= 0 and < 1 (a fraction of the impulse survived)")


@dataclass(frozen=True)
class Cell:
    """One bisection: a scenario file run on `robot` with `variant`, pushed in `direction`."""

    scenario: str
    robot: str
    variant: str
    direction: str
    first: float = 16.0  # N·s
    abs_tol: float = 0.5
    rel_tol: float = 0.02
    duration: float = PUSH_DURATION
    keep_series: bool = False


def overrides(direction: str, impulse: float, duration: float = PUSH_DURATION) -> dict[str, Any]:
    """The --set values of one evaluation: one push on the base, and the short run's timing."""
    u = DIRECTIONS[direction]
    push = {"frame": "base", "impulse": [impulse * c for c in u], "start": PUSH_START, "duration": duration}
    return {"pushes": [push], "settle_time": SETTLE_TIME, "duration": RUN_DURATION}


def survives(cell: Cell, impulse: float, out: Path) -> bool:
    """One run: True if it ended ok, False if it fell; any other ending (an error) is no answer."""
    folder = out / cell.robot / cell.direction / cell.variant / f"{impulse:.4f}"
    res = api.run(
        cell.scenario,
        variants=[cell.variant],
        robot=cell.robot,
        set=overrides(cell.direction, impulse, cell.duration),
        out=folder,
    )
    run = res.runs[0]
    if not cell.keep_series:
        (run.folder / "timeseries.csv").unlink(missing_ok=True)
    if run.status not in ("ok", "fell"):
        raise HwbcError(f"{run.folder}: the run ended {run.status} ({run.reason}), neither ok nor fell")
    return run.status == "ok"


def limit(cell: Cell, out: Path) -> dict[str, Any]:
    """The bisection of one cell, as a JSON-ready record."""
    th = bisect_threshold(
        lambda j: survives(cell, j, out), cell.first, abs_tol=cell.abs_tol, rel_tol=cell.rel_tol
    )
    return {**asdict(cell), "survived": th.survived, "failed": th.failed, "evaluations": th.evaluations}


def push_limits(cells: Sequence[Cell], out: Path, jobs: int = 1) -> list[dict[str, Any]]:
    """Every cell's bisection (cells in parallel processes with jobs > 1); writes out/push_limit.json
    and out/push_limit.md (the table) and returns the records."""
    out.mkdir(parents=True, exist_ok=True)
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            records = list(pool.map(limit, cells, [out] * len(cells)))
    else:
        records = [limit(c, out) for c in cells]
    write_atomic(out / "push_limit.json", json.dumps(records, indent=2) + "\n", out)  # never through a link
    write_atomic(out / "push_limit.md", table(records), out)
    return records


def table(records: Sequence[dict[str, Any]]) -> str:
    """Markdown: one row per robot and variant, one column per direction: the largest impulse
    survived [N·s] and the smallest that fell."""
    directions = list(dict.fromkeys(r["direction"] for r in records))
    keys = list(dict.fromkeys((r["robot"], r["variant"]) for r in records))
    by = {(r["robot"], r["variant"], r["direction"]): r for r in records}
    lines = [
        "| robot | variant | " + " | ".join(f"{d} [N·s]" for d in directions) + " |",
        "|---|---|" + "---|" * len(directions),
    ]
    for robot, variant in keys:
        cells = []
        for d in directions:
            r = by.get((robot, variant, d))
            cells.append("" if r is None else f"{r['survived']:.1f} (falls at {r['failed']:.1f})")
        lines.append(f"| {robot} | {variant} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
