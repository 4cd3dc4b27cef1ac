"""Contact transitions: a support contact engaged and released during a run (issue 17, step 4).

A scheduled support contact (model/supports.SupportContact: engage, release, ramp, f_max, lift)
changes the task structure of Table I twice. Before `engage` its role is an interaction role (its
references move its contact point onto the support); from `engage` it is a balancing contact, its
rows in J_bal and its wrench in F_bal; from release + ramp it interacts again, its reference the
pose it let go at, raised by `lift` over `ramp`. Each structure is a Controller of its own (a robot
from model/supports.releasing: ψ, the QP's sizes, the hierarchy's row blocks and the interaction
task's frames are fixed per Controller), built before the run; a tick uses the structure of its time.

Why two structures and not one with ψ = 3 throughout: a hand that is in J_bal is projected out of
every lower level (N_2 J_int^T F_int = 0 for its rows), so while "released" nothing but the QP would
move it, and a point contact's wrench cannot hold its orientation. Honest interaction control needs
the hand's rows in the interaction task.

Why the switches do not jump: the load ramp scales the contact's normal-force bounds and its F_bal^d
share, [s f_min, s f_max] and s f_des, with s 0 → 1 over [engage, engage + ramp] and 1 → 0 over
[release, release + ramp] (Controller.scale_contact_loads). At s = 0 the contact's force is pinned to
0 (f_min = f_max = 0, and through the friction rows its tangential force too), so at either switch
the balancing structure commands what the interaction structure would, but for the task wrenches the
switch moves between levels: the hand's interaction wrench (its spring pressing it onto the support)
and the re-projected CoM and posture tasks. Between the switches the cap s f_max makes the load rise
and fall no faster than f_max / ramp (without a cap the QP would load the hand to its optimum, often
> 100 N, in the first tick: tests/multi_contact/test_transitions.py measures both).

The logged wrenches are in the full contact set's layout: a released contact's F_cmd is 0.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hwbc_cli.control.controller import Controller, TickResult
from hwbc_cli.control.params import ControllerParams
from hwbc_cli.control.tasks import Reference
from hwbc_cli.model.robot import Robot
from hwbc_cli.model.supports import SupportContact, releasing


class ContactSchedule:
    """A controller for a robot with scheduled support contacts: one Controller per task structure
    (the set of released contacts), switched and load-scaled by `prepare(t, q, ref)` before each
    tick. `robot` is the robot as the log sees it: every contact (its wrench columns) and every role
    that interacts at some time (its pose columns; a scheduled role's pose is its contact point's)."""

    def __init__(
        self,
        robot: Robot,
        variant: str,
        params: ControllerParams | None,
        supports: tuple[SupportContact, ...],
    ) -> None:
        """robot: with_supports of every support contact (the plant's scene and contact set)."""
        self.scheduled = tuple(s for s in supports if s.scheduled)
        if not self.scheduled:
            raise ValueError("ContactSchedule needs a scheduled support contact (engage or release)")
        all_off = tuple(s.role for s in self.scheduled)
        self.robot = replace(robot, hands=releasing(robot, all_off).hands)
        # the structures the run visits: before, between and after the switches (and all released,
        # whose capture_reference gives every role's pose at t = 0)
        times = {-np.inf, *(s.engage for s in self.scheduled if s.engage is not None)}
        times |= {s.release + s.ramp_s for s in self.scheduled if s.release is not None}
        sets = {self._released(t) for t in times} | {frozenset(all_off)}
        self.structures = {
            off: Controller(releasing(robot, tuple(r for r in all_off if r in off)), variant, params)
            for off in sorted(sets, key=sorted)
        }
        names = robot.contacts.names
        self._columns = {
            off: np.array([6 * names.index(c) + j for c in ctrl.contacts.names for j in range(6)])
            for off, ctrl in self.structures.items()
        }
        self._nF = 6 * len(names)
        self._released_at: dict[str, tuple[np.ndarray, np.ndarray, float]] = {}  # role → (p, R, t)
        self.off = self._released(-np.inf)
        self.ctrl = self.structures[self.off]
        self._scales: dict[str, float] = {}
        self.switches: list[tuple[float, str, str]] = []  # (t, role, "engage" | "release")

    def _released(self, t: float) -> frozenset[str]:
        return frozenset(s.role for s in self.scheduled if not s.engaged(t))

    def capture_reference(self, q: np.ndarray) -> Reference:
        """The current poses as references: every role's, a scheduled one's at its contact point."""
        return self.structures[frozenset(s.role for s in self.scheduled)].capture_reference(q)

    def prepare(self, t: float, q: np.ndarray, ref: Reference) -> Reference:
        """Select the structure of time t and set its contacts' load scale; returns the reference the
        tick should use: `ref`, with a role released since t = 0 held at its pose of release, lifted."""
        off = self._released(t)
        if off != self.off:
            ctrl = self.structures[off]
            for role in sorted(off - self.off):  # released now: its pose as it lets go
                p, R = ctrl.capture_reference(q).hands[role]
                self._released_at[role] = (p, R, t)
                self.switches.append((t, role, "release"))
            self.switches += [(t, role, "engage") for role in sorted(self.off - off)]
            self.off, self.ctrl, self._scales = off, ctrl, {}
        scales = {s.role: s.load_scale(t) for s in self.scheduled if s.role not in off}
        if scales != self._scales:
            self.ctrl.scale_contact_loads(scales)
            self._scales = scales
        if not self._released_at:
            return ref
        hands = dict(ref.hands)
        for s in self.scheduled:
            if s.role in self._released_at and s.role in off:
                p, R, t0 = self._released_at[s.role]
                rise = (s.lift or 0.0) * min(1.0, max(0.0, (t - t0) / s.ramp_s))
                hands[s.role] = (p + np.array([0.0, 0.0, rise]), R)
        return replace(ref, hands=hands)

    def tick(self, q: np.ndarray, v: np.ndarray, ref: Reference) -> TickResult:
        """The tick of the current structure, its F_bal in the full contact set's layout."""
        res = self.ctrl.tick(q, v, ref)
        F = np.zeros(self._nF)
        F[self._columns[self.off]] = res.F_bal
        res.F_bal = F
        return res
