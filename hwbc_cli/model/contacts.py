"""Contacts: named surfaces through which the environment can carry the robot (DESIGN.md §8).

A Contact is a frame of the robot (a sole, later a hand on a support) with a rectangular surface in
that frame's x-y plane, a friction coefficient and a minimum normal force. A ContactSet is the
ordered collection the wrench QP distributes F_bal over (ψ = len(set)); the robot file gives the
default set (model/spec.py). Everything that used to mean "the feet" iterates a ContactSet: the QP
rows, F_bal^d, the measured-wrench columns and the fall check.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class Contact:
    name: str  # names the contact's columns (F_cmd_<name>_fx …) and messages
    frame: str  # the robot's frame (MJCF site) at the surface's origin, z along the surface normal
    x: tuple[float, float]  # surface rectangle in the frame: x_min, x_max [m]
    y: tuple[float, float]  # y_min, y_max [m]
    mu: float  # friction coefficient of the pyramid / cone (eq. 14)
    f_min: float  # minimum normal force [N] (eq. 13)


@dataclass(frozen=True)
class ContactSet:
    contacts: tuple[Contact, ...]

    def __post_init__(self) -> None:
        names = [c.name for c in self.contacts]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"a contact set needs distinct names, got {names}")

    def __iter__(self) -> Iterator[Contact]:
        return iter(self.contacts)

    def __len__(self) -> int:
        return len(self.contacts)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.contacts)

    @property
    def frames(self) -> tuple[str, ...]:
        return tuple(c.frame for c in self.contacts)

    def array(self, field: str) -> np.ndarray:
        """(ψ,) per-contact values of mu, f_min, x_min, x_max, y_min or y_max."""
        if field in ("x_min", "x_max", "y_min", "y_max"):
            axis, k = field[0], int(field.endswith("max"))
            return np.array([getattr(c, axis)[k] for c in self.contacts], dtype=float)
        return np.array([getattr(c, field) for c in self.contacts], dtype=float)

    def qp_constants(self) -> dict[str, np.ndarray]:
        """The per-contact fields of the wrench QP (WrenchProblem's mu, f_min, x_min … y_max)."""
        return {f: self.array(f) for f in ("mu", "f_min", "x_min", "x_max", "y_min", "y_max")}

    def with_overrides(self, mu: float | None = None, f_min: float | None = None) -> ContactSet:
        """The same contacts with mu and/or f_min replaced on every one (a scenario's override)."""
        if mu is None and f_min is None:
            return self
        return ContactSet(
            tuple(
                replace(c, mu=c.mu if mu is None else mu, f_min=c.f_min if f_min is None else f_min)
                for c in self.contacts
            )
        )
