"""Joint limits seen: which joints come within a margin of their mechanical stops, when, how long.

A run whose joints rest on their stops is not a run of the controller alone (the stop carries what
the controller should): run.json records it, the run warns on stderr, summary.csv and `hwbc compare`
flag it, and a claim resting on such a run is `invalid` (results/claims.py).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

LIMIT_MARGIN = 0.02  # rad: a joint closer than this to a stop counts as at its limit


class JointLimitMonitor:
    """Fed the joint positions every control period (`update`); `report` says what it saw."""

    def __init__(self, names: tuple[str, ...], q_range: np.ndarray, dt: float, margin: float = LIMIT_MARGIN):
        self.names, self.dt, self.margin = names, dt, margin
        self.q_min, self.q_max = q_range[:, 0], q_range[:, 1]
        self._lo, self._hi = self.q_min + margin, self.q_max - margin
        n = len(names)
        self.ticks = np.zeros(n, dtype=int)  # control periods spent within the margin
        self.first = np.full(n, math.nan)  # first time within the margin (scenario clock)
        self.sides: list[set[str]] = [set() for _ in range(n)]
        self.closest = np.full(n, np.inf)  # smallest distance to a stop seen [rad]

    def update(self, t: float, theta: np.ndarray) -> None:
        np.minimum(self.closest, np.minimum(theta - self.q_min, self.q_max - theta), out=self.closest)
        below, above = theta < self._lo, theta > self._hi
        hit = below | above
        if hit.any():  # rare: the bookkeeping only then
            for k in np.flatnonzero(hit):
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
