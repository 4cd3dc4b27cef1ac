"""Contacts: named surfaces through which the environment can carry the robot (DESIGN.md §8).

A Contact is a frame of the robot (a sole, or a hand on a support) with a rectangular surface in
that frame's x-y plane, a friction coefficient and a minimum normal force. A ContactSet is the
ordered collection the wrench QP distributes F_bal over (ψ = len(set)); the robot file gives the
default set (model/spec.py), a scenario may add support contacts (model/supports.py: a hand on a
table). Everything that used to mean "the feet" iterates a ContactSet: the QP rows, F_bal^d, the
measured-wrench columns and the fall check.

A point contact (a hand on a support: force only) is a contact with a zero rectangle, x = y = (0, 0):
the CoP rows (eq. 15) then pin m_x = m_y = 0 exactly. The QP has no row for the torsion m_z (a sole's
is free); a point contact's `Q_diag` weighs its m_z heavily instead, so the QP leaves it at ~0.
A contact that is not on the floor (`floor=False`: a support's) is not part of the fall check: a hand
that lifts off its support is no fall.
"""

from __future__ import annotations

import math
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
    floor: bool = True  # on the floor: the fall check calls it lifted above z = contact_lift a fall
    f_des: float | None = None  # normal force of F_bal^d [N]; None: an equal share of the rest of m g
    Q_diag: tuple[float, ...] | None = None  # its 6 QP weights; None: the controller's (Table II's)
    f_max: float = math.inf  # maximum normal force [N]: a support contact's load cap (inf: none)

    @property
    def point(self) -> bool:
        """Force only: a zero CoP rectangle."""
        return self.x == (0.0, 0.0) and self.y == (0.0, 0.0)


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
        """(ψ,) per-contact values of mu, f_min, f_max, x_min, x_max, y_min or y_max."""
        if field in ("x_min", "x_max", "y_min", "y_max"):
            axis, k = field[0], int(field.endswith("max"))
            return np.array([getattr(c, axis)[k] for c in self.contacts], dtype=float)
        return np.array([getattr(c, field) for c in self.contacts], dtype=float)

    def qp_constants(self) -> dict[str, np.ndarray]:
        """The per-contact fields of the wrench QP (WrenchProblem's mu, f_min, x_min … y_max, f_max)."""
        return {f: self.array(f) for f in ("mu", "f_min", "x_min", "x_max", "y_min", "y_max", "f_max")}

    def desired_wrenches(self, weight: float) -> np.ndarray:
        """F_bal^d (6ψ,): the normal forces, CoP at each contact's origin. A contact with f_des gets it;
        the others share the rest of the weight equally (all of it, the paper's default, if none has
        one: weight / ψ each, computed exactly so)."""
        psi = len(self.contacts)
        given = [c.f_des for c in self.contacts if c.f_des is not None]
        if not given:
            return np.tile([0.0, 0.0, weight / psi, 0.0, 0.0, 0.0], psi)
        share = (weight - sum(given)) / max(1, psi - len(given))
        out = np.zeros(6 * psi)
        out[2::6] = [share if c.f_des is None else c.f_des for c in self.contacts]
        return out

    def q_diag(self, default: tuple[float, ...]) -> np.ndarray:
        """The QP weights (6ψ,): each contact's own Q_diag, else `default`."""
        return np.concatenate([np.array(c.Q_diag or default, dtype=float) for c in self.contacts])

    @property
    def on_floor(self) -> ContactSet | None:
        """The contacts on the floor (what the fall check watches), or None if there is none."""
        floor = tuple(c for c in self.contacts if c.floor)
        return ContactSet(floor) if floor else None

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
