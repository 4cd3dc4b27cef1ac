"""Joint limits seen: which joints come within a margin of their mechanical stops, when, how long.

A run whose joints rest on their stops is not a run of the controller alone (the stop carries what
the controller should): run.json records it, the run warns on stderr, summary.csv and `hwbc compare`
flag it, and a claim resting on such a run is `invalid` (results/claims.py).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

LIMIT_MARGIN = 0.02  # rad: a joint closer than this to a stop counts as at its limit


class JointLimitMonitor:
    """Fed the joint positions every control period (`update`); `report` says what it saw."""

    def __init__(self, names: tuple[str, ...], q_range: np.ndarray, dt: float, margin: float = LIMIT_MARGIN):
        self.names, self.dt, self.margin = names, dt, margin
        self.q_min, self.q_max = q_range[:, 0], q_range[:, 1]
        n = len(names)
        # rows: the margin's bounds, then the extremes of each joint's angle seen so far [rad] (one
        # array: the compiled update's call costs per argument)
        self._bounds = np.array(
            [self.q_min + margin, self.q_max - margin, np.full(n, np.inf), np.full(n, -np.inf)]
        )
        self._lo, self._hi, self.lowest, self.highest = self._bounds
        self.ticks = np.zeros(n, dtype=int)  # control periods spent within the margin
        self.first = np.full(n, math.nan)  # first time within the margin (scenario clock)
        self.sides: list[set[str]] = [set() for _ in range(n)]
        self._all = np.arange(n)

    @property
    def closest(self) -> np.ndarray:
        """Smallest distance to a stop seen per joint [rad]: min over t of min(θ − θ_min, θ_max − θ),
        which is min(lowest − θ_min, θ_max − highest) exactly (subtracting a constant is monotonic)."""
        return np.minimum(self.lowest - self.q_min, self.q_max - self.highest)

    def update(self, t: float, theta: np.ndarray, index: np.ndarray | None = None) -> None:
        """Every control period: the joint angles theta (theta[index] if an index is given, so the
        caller can pass MuJoCo's whole qpos). One compiled pass over the joints: numpy's per-call
        cost, six calls a tick, was a tenth of the controller's."""
        if index is None:
            index = self._all
        if not _extremes(theta, index, self._bounds):
            return
        theta = theta[index]  # rare: the bookkeeping only then
        below, above = theta < self._lo, theta > self._hi
        for k in np.flatnonzero(below | above):
            if self.ticks[k] == 0:
                self.first[k] = t
            self.ticks[k] += 1
            self.sides[k].add("lower" if below[k] else "upper")

    @property
    def touched(self) -> list[str]:
        return [n for n, c in zip(self.names, self.ticks, strict=True) if c]

    def report(self) -> dict[str, Any]:
        """run.json's `joint_limits`: the margin, the joints that came within it (side, first time,
        time spent there), and every joint's closest approach to a stop."""
        touched = {
            self.names[k]: {
                "side": "+".join(sorted(self.sides[k])),
                "first_t": round(float(self.first[k]), 6),
                "duration_s": round(float(self.ticks[k] * self.dt), 6),
            }
            for k in np.flatnonzero(self.ticks)
        }
        closest = {
            n: round(float(c), 6) for n, c in zip(self.names, self.closest, strict=True) if math.isfinite(c)
        }
        return {"margin_rad": self.margin, "touched": touched, "closest_rad": closest}

    def warning(self) -> str:
        """One line naming the joints at their limits, or "" if none."""
        parts = [
            f"{n} ({v['side']}, from t = {v['first_t']:.2f} s for {v['duration_s']:.2f} s)"
            for n, v in self.report()["touched"].items()
        ]
        return f"joints within {self.margin:g} rad of their limits: {', '.join(parts)}" if parts else ""


@njit(cache=True, nogil=True)
def _extremes(x: np.ndarray, index: np.ndarray, bounds: np.ndarray) -> bool:
    """bounds' rows 2, 3 (lowest, highest) updated in place with x[index]; whether any x[index] is
    outside [bounds[0], bounds[1]]."""
    hit = False
    for k in range(index.shape[0]):
        v = x[index[k]]
        if v < bounds[2, k]:
            bounds[2, k] = v
        if v > bounds[3, k]:
            bounds[3, k] = v
        if v < bounds[0, k] or v > bounds[1, k]:
            hit = True
    return hit
