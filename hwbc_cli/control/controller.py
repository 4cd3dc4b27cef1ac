"""One controller for the three variants: state in → τ out (eq. 10–17, 21).

The variant is data (variants.REGISTRY); this class only wires dynamics → tasks → hierarchy →
wrench QP. References are given per tick as a `Reference` (tasks.py). The balancing contacts are
the robot's ContactSet (the soles by default, plus a scenario's support contacts: model/supports.py),
with the scenario's mu/f_min overrides applied; the interaction task holds the robot's remaining hands.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hwbc_cli.control import dynamics, kernels
from hwbc_cli.control.hierarchy import task_columns
from hwbc_cli.control.params import ControllerParams, for_robot
from hwbc_cli.control.tasks import Reference, Tasks
from hwbc_cli.control.variants import VARIANTS, get_variant
from hwbc_cli.control.wrench_qp import FixedWrenchQP, WrenchQP, WrenchQPError, WrenchSolution
from hwbc_cli.model.constants import GRAVITY
from hwbc_cli.model.contacts import Contact, ContactSet
from hwbc_cli.model.robot import Robot, available_robots, load_robot

__all__ = ["Controller", "Reference", "TickResult", "compile_kernels"]
log = logging.getLogger(__name__)


@dataclass
class TickResult:
    tau: np.ndarray  # (n,) joint torques, pinocchio joint order
    F_bal: np.ndarray  # (6ψ,) commanded contact wrenches, each in its contact frame
    qp_status: str  # optimal | relaxed | failed
    relaxed: tuple[str, ...]
    dyn: dynamics.ComDynamics
    timing: dict[str, float] = field(default_factory=dict)  # seconds per part


class Controller:
    def __init__(self, robot: Robot, variant: str, params: ControllerParams | None = None) -> None:
        """params: None is the robot's defaults (control.params.for_robot)."""
        self.robot = robot
        self.variant = get_variant(variant)
        self.params = params or for_robot(robot.spec)
        self.data = robot.model.createData()
        c = self.params.contact
        self.contacts = robot.contacts.with_overrides(mu=c.mu, f_min=c.f_min)
        self.hands = robot.hands
        n, psi = robot.n, len(self.contacts)
        self.tasks = Tasks(self.params, robot.mass, psi, self.hands)
        tasks = ("int", "com", "pose") if self.variant.projected else ("int", "com")
        self.qp = WrenchQP(
            psi, n, tasks, self.params.qp_backend, self.params.friction,
            self.params.soft_order, self.params.soft_weight_base,
        )  # fmt: skip
        # F_bal^d: the weight shared equally (a contact with f_des, a hand on a support, gets that),
        # CoP at the contact origins (model/contacts.py)
        self.F_des = self.contacts.desired_wrenches(robot.mass * GRAVITY)
        self._qp_consts: dict[str, Any] = dict(
            tau_max=robot.tau_max, F_des=self.F_des, Q_diag=self.contacts.q_diag(c.Q_diag),
            **self.contacts.qp_constants(),
        )  # fmt: skip
        self.tick_qp = FixedWrenchQP(self.qp, **self._qp_consts)
        # g̃ = T⁻ᵀ g = (m g₀, 0, ..., 0) (DESIGN.md §5): the upper six rows of eq. (11)'s right side.
        self.g_u = np.concatenate([-robot.mass * robot.model.gravity.linear, np.zeros(3)])
        self._last_tau = np.zeros(n)
        self._last_F_bal = self.F_des.copy()
        self._failures = 0
        self._nF = 6 * psi

    def scale_contact_loads(self, scales: Mapping[str, float]) -> None:
        """From the next tick on, the named contacts' f_min, f_des and f_max times s in [0, 1] (the
        others as built): a support contact whose load is ramped in or out (experiment/transitions.py).
        At s = 0 the contact's normal force is pinned to 0 (f_min = f_max = 0) and with it, through
        the friction rows, its tangential force; the soles share the rest of the weight in F_bal^d."""
        if unknown := set(scales) - set(self.contacts.names):
            raise ValueError(f"{sorted(unknown)}: not contacts of this controller ({self.contacts.names})")

        def scaled(c: Contact, s: float) -> Contact:
            f_des = None if c.f_des is None else s * c.f_des
            return replace(
                c, f_min=s * c.f_min, f_des=f_des, f_max=s * c.f_max if c.f_max < math.inf else c.f_max
            )

        cs = ContactSet(tuple(scaled(c, scales[c.name]) if c.name in scales else c for c in self.contacts))
        self.F_des = cs.desired_wrenches(self.robot.mass * GRAVITY)
        self.tick_qp.set_contact_bounds(self.F_des, cs.array("f_min"), cs.array("f_max"))

    def capture_reference(self, q: np.ndarray) -> Reference:
        """The current poses as references (done after the robot has settled)."""
        d = dynamics.compute(self.robot, self.data, q, np.zeros(self.robot.model.nv))
        return Reference(
            x_c=d.x_c.copy(),
            R_c=d.R_c.copy(),
            hands={h: (d.p[h].copy(), d.R[h].copy()) for h in self.hands},
            theta=q[7:].copy(),
        )

    def tick(self, q: np.ndarray, v: np.ndarray, ref: Reference) -> TickResult:
        """τ for the state (q, v) (pinocchio) and the references; timing: seconds per part."""
        timing: dict[str, float] = {}
        t0 = time.perf_counter()
        # A sum of finite numbers is finite (short of overflow at ~1e308): one reduction per vector.
        finite_state = math.isfinite(q.sum()) and math.isfinite(v.sum())
        d = dynamics.compute(self.robot, self.data, q, v, timing)
        t1 = time.perf_counter()
        F_int, F_c, tau_stiff, tau_damp = self.tasks.wrenches(d, ref, q, v)
        t2 = time.perf_counter()
        F = {"int": F_int, "com": F_c, "pose": tau_stiff, "pose_damping": tau_damp}
        sol, tau_after, t3 = self._distribute(d, F, finite_state)
        t4 = time.perf_counter()
        tau, F_bal, status, relaxed = self._output(sol, tau_after)
        t5 = time.perf_counter()
        timing.update(
            dynamics=t1 - t0, tasks=t2 - t1, hierarchy=t3 - t2, qp_build=self.tick_qp.t_build,
            qp_solve=self.tick_qp.t_solve, qp=t4 - t3, tick=t5 - t0,
        )  # fmt: skip
        return TickResult(tau=tau, F_bal=F_bal, qp_status=status, relaxed=relaxed, dyn=d, timing=timing)

    def _distribute(
        self, d: dynamics.ComDynamics, F: dict[str, np.ndarray], finite_state: bool
    ) -> tuple[WrenchSolution | None, np.ndarray | None, float]:
        """Hierarchy and wrench QP: (solution or None, torque added after the QP, end of the hierarchy)."""
        nF = self._nF
        sol: WrenchSolution | None = None
        tau_after: np.ndarray | None = None
        t3 = time.perf_counter()
        try:
            # r["pose"] is the whole projected posture torque (stiffness and damping part): the
            # relaxed stage scales it as one task.
            r, tau_after = task_columns(self.variant, d, nF, F, self.params.posture_damping_reg)
            # J_balᵀ diag(R_1, R_1, ...) (DESIGN.md §4): contact wrenches given in the contact frames
            G = kernels.wrench_map(d.J_t_stack[:nF], d.R_stack[: len(self.contacts)])
            t3 = time.perf_counter()
            if finite_state:  # finite (q, v) give finite QP data; a singular Λ raises below
                sol = self.tick_qp.solve(G, r, self.g_u)
            else:
                self._complain("non-finite state")
        except WrenchQPError as exc:
            self._complain(str(exc), "applying the clipped fallback torque (F_bal^d, eq. 17)")
            sol = exc.fallback
        except (np.linalg.LinAlgError, RuntimeError, ValueError) as exc:  # singular Λ, solver abort
            self._complain(f"wrench QP could not be solved ({type(exc).__name__}: {exc})")
        return sol, tau_after, t3

    def _output(
        self, sol: WrenchSolution | None, tau_after: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, str, tuple[str, ...]]:
        """τ = −Ξ_l F (+ HRO's N_null term), or the previous torque when the tick failed."""
        tau = self._last_tau if sol is None or tau_after is None else sol.tau + tau_after
        if sol is not None and math.isfinite(tau.sum()):
            F_bal, status, relaxed = sol.F_bal, sol.status, sol.relaxed
        else:
            if sol is not None:
                self._complain("non-finite torque")
            tau, F_bal, status, relaxed = self._last_tau.copy(), self._last_F_bal, "failed", ()
        self._last_F_bal = F_bal
        self._last_tau = tau
        return tau, F_bal, status, relaxed

    def _complain(self, msg: str, action: str = "holding the previous torque") -> None:
        """Log a failed tick and what the controller does instead: the first one, then every 1000th
        (a bad run must not flood the log)."""
        self._failures += 1
        if self._failures == 1 or self._failures % 1000 == 0:
            log.error("%s; %s (failed ticks so far: %d)", msg, action, self._failures)


def compile_kernels(robot: Robot | str | None = None) -> float:
    """One tick of every variant, so that numba compiles the kernels (kernels.py) for the argument
    types the controller passes and caches them on disk (the types, not the robot, decide: any robot
    will do; default the first of the robots folder). Returns the seconds it took (~10-25 s on a new
    machine, < 1 s once cached). `make install` calls it."""
    t0 = time.perf_counter()
    if robot is None:
        robot = available_robots()[0]
    rob = load_robot(robot) if isinstance(robot, str) else robot
    q, v = rob.q_stand.copy(), np.zeros(rob.model.nv)
    for variant in VARIANTS:
        ctrl = Controller(rob, variant)
        ctrl.tick(q, v, ctrl.capture_reference(q))
    return time.perf_counter() - t0
