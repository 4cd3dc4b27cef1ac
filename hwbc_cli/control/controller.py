"""One controller for the three variants: state in → τ out (eq. 10–17, 21).

The variant is data (variants.REGISTRY). A tick is the pinocchio passes (dynamics.kinematics), one
compiled call from there to the wrench QP's rows (kernels.tick_kernel: CoM coordinates, task
wrenches, hierarchy, G, with the kernels that dynamics.compute, tasks.Tasks and
hierarchy.task_columns call one by one), the hard stage and its check; the staged solver only when
the hard stage fails. References are given per tick as a `Reference` (tasks.py). The balancing contacts are
the robot's ContactSet (the soles by default, plus a scenario's support contacts: model/supports.py),
with the scenario's mu/f_min overrides applied; the interaction task holds the robot's remaining hands.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from hwbc_cli.control import dynamics, kernels
from hwbc_cli.control.params import ControllerParams, for_robot
from hwbc_cli.control.tasks import Reference, Tasks
from hwbc_cli.control.variants import VARIANTS, get_variant
from hwbc_cli.control.wrench_qp import FixedWrenchQP, WrenchQP, WrenchQPError, WrenchSolution
from hwbc_cli.model.constants import GRAVITY
from hwbc_cli.model.contacts import Contact, ContactSet
from hwbc_cli.model.robot import Robot, available_robots, load_robot

__all__ = ["Controller", "Reference", "TickResult", "compile_kernels"]
log = logging.getLogger(__name__)


class TickResult:
    """One tick's output. `dyn` (the tick's dynamics in CoM coordinates) is made on first use, as
    views of the tick's buffer: the controller never needs it, the runner at its sample rate."""

    __slots__ = ("tau", "F_bal", "qp_status", "relaxed", "timing", "_source", "_dyn")

    def __init__(
        self, tau: np.ndarray, F_bal: np.ndarray, qp_status: str, relaxed: tuple[str, ...],
        timing: dict[str, float], source: tuple[Any, ...],
    ) -> None:  # fmt: skip
        self.tau = tau  # (n,) joint torques, pinocchio joint order
        self.F_bal = F_bal  # (6ψ,) commanded contact wrenches, each in its contact frame
        self.qp_status = qp_status  # optimal | relaxed | failed
        self.relaxed = relaxed
        self.timing = timing  # seconds per part
        self._source = source  # (TickBuffer, buffer, pin.Data, q, dof parents)
        self._dyn: dynamics.ComDynamics | None = None

    @property
    def dyn(self) -> dynamics.ComDynamics:
        """The tick's dynamics in CoM coordinates (views of the tick's buffer)."""
        if self._dyn is None:
            layout, buf, data, q, parent = self._source
            self._dyn = layout.dynamics(buf, data, q, parent)
        return self._dyn

    def raw(self) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
        """(buffer, offsets, frame index): the tick's buffer and its layout (kernels.tick_layout),
        for a compiled reader (the runner's logged row): x_c at buffer[off[0]:], R_c (3 × 3, row
        major) at off[1], frame i's placement (4 × 4, row major) at off[5] + 16 i."""
        layout, buf = self._source[0], self._source[1]
        return buf, layout.off, layout.frame_index

    def __repr__(self) -> str:
        return f"TickResult(qp_status={self.qp_status!r}, relaxed={self.relaxed!r}, tau={self.tau!r})"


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
        n, psi, nv = robot.n, len(self.contacts), robot.model.nv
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
        # the one-call tick (kernels.tick_kernel): its mode, layout and the workspace kept across ticks
        v = self.variant
        self._mode = 0 if not v.projected else (1 if v.order[0] == "int" else 2)
        self._task_names = (v.order[0], v.order[1], "pose") if v.projected else ("int", "com")
        self._buffer = dynamics.TickBuffer(robot, psi, 6 * len(self.hands))
        self._views = dynamics.views(robot, self.data)
        self._cols, self._G, self._r_sum = np.zeros((nv, 3)), np.zeros((nv, 6 * psi)), np.zeros(nv)
        self._hand_p, self._hand_R = np.zeros((len(self.hands), 3)), np.zeros((len(self.hands), 3, 3))
        self._no_M = np.zeros((0, 0))  # HRO never forms M
        self._last_buf = np.zeros(self._buffer.size)
        # each hand's eigenvectors of J_θ J_θᵀ, the warm start of the arm damping floor (kernels.sym_eigen6)
        self._arm_U = np.tile(np.eye(6), (len(self.hands), 1, 1))
        self._arm_count = np.zeros(1, dtype=np.int64)  # ticks, for the warm start's re-orthonormalization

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
        """τ for the state (q, v) (pinocchio) and the references; timing: seconds per part
        (pinocchio: its passes; kernel: kernels.tick_kernel, from there to the QP's rows; qp: the
        hard stage (qp_solve) and its check, or the staged solver when it fails)."""
        t0 = time.perf_counter()
        J_com, M = dynamics.kinematics(self.robot, self.data, q, with_M=self._mode != 0)
        t1 = time.perf_counter()
        for i, role in enumerate(self.hands):
            self._hand_p[i], self._hand_R[i] = ref.hands[role]
        buf, off, pv, tq, tk = (
            np.empty(self._buffer.size),
            self._buffer.off,
            self._views,
            self.tick_qp,
            self.tasks,
        )
        verdict = kernels.tick_kernel(
            pv.J, pv.placements(self.data), pv.frame_ids, self.robot.frame_support, J_com, pv.com, q, v,
            ref.x_c, ref.R_c, self._hand_p, self._hand_R, ref.theta,
            tk.hand_gains, tk.com_gains, tk.pose_gains[0], tk.pose_gains[1], tk.arm_floor, self._arm_U, self._arm_count,
            self._mode, self._no_M if M is None else M, pv.parent, len(self.contacts), self.params.posture_damping_reg,
            self.g_u, tq.D, tq.z_d, tq.lo_off, tq.hi_off,
            off, buf, self._cols, self._G, self._r_sum, tq.A, tq.lb, tq.ub, tq.act, tq.z,
        )  # fmt: skip
        self._last_buf = buf
        t2 = time.perf_counter()
        tq.t_solve = 0.0
        if verdict == kernels.TICK_SINGULAR:
            what = "J_θ J_θᵀ is not positive definite (HRO null space)" if self._mode == 0 else (
                "M or J_aug M̃⁻¹ J_augᵀ is not positive definite"
            )  # fmt: skip
            self._complain(f"wrench QP could not be solved (LinAlgError: {what})")
            tau, F_bal, status, relaxed = self._output(None, None)
        elif verdict == kernels.TICK_NONFINITE:
            self._complain("non-finite state")
            tau, F_bal, status, relaxed = self._output(None, None)
        else:  # TICK_SOLVED: the previous tick's active set is this one's optimum, F_bal and τ are in buf
            hard = kernels.HARD_OPTIMAL if verdict == kernels.TICK_SOLVED else self._solve_hard(buf)
            if hard == kernels.HARD_OPTIMAL:
                tau, F_bal, status, relaxed = buf[self._buffer.tau], buf[self._buffer.F_bal], "optimal", ()
                self._last_tau, self._last_F_bal = tau, F_bal
            elif hard == kernels.HARD_NONFINITE:
                self._complain("non-finite torque")
                tau, F_bal, status, relaxed = self._output(None, None)
            else:
                tau, F_bal, status, relaxed = self._output(
                    self._staged(), self._buffer.parts(buf)["tau_after"]
                )
        t3 = time.perf_counter()
        timing = {
            "pinocchio": t1 - t0,
            "kernel": t2 - t1,
            "qp_solve": tq.t_solve,
            "qp": t3 - t2,
            "tick": t3 - t0,
        }
        source = (self._buffer, buf, self.data, q.copy(), pv.parent)
        return TickResult(tau, F_bal, status, relaxed, timing, source)

    def qp_inputs(self) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """The last tick's wrench-QP data (copies): G, the known task columns r_k = N_k J_kᵀ F_k (eq.
        10, keyed by task), g_u, and the torque added after the QP (HRO's −N_null τ_pose, eq. 21)."""
        return self._G.copy(), {k: x.copy() for k, x in self._r_tasks().items()}, self.g_u.copy(), (
            self._buffer.parts(self._last_buf)["tau_after"].copy()
        )  # fmt: skip

    def _r_tasks(self) -> dict[str, np.ndarray]:
        return {k: self._cols[:, i] for i, k in enumerate(self._task_names)}

    def _solve_hard(self, buf: np.ndarray) -> int:
        """The fixed hard stage on the rows tick_kernel wrote; F_bal and τ into buf if it is optimal
        (kernels.tick_finish's codes)."""
        try:
            return self.tick_qp.solve_prepared(self._G, self._r_sum, self._buffer.off, buf)
        except (np.linalg.LinAlgError, RuntimeError, ValueError) as exc:  # solver abort: the staged solver
            log.debug("hard stage failed (%s: %s)", type(exc).__name__, exc)
            return kernels.HARD_FAILED

    def _staged(self) -> WrenchSolution | None:
        """The staged solver (wrench_qp.solver) on this tick's data, or None if even it fails."""
        try:
            return self.tick_qp.solve_staged(self._G.copy(), self._r_tasks(), self.g_u)
        except WrenchQPError as exc:
            self._complain(str(exc), "applying the clipped fallback torque (F_bal^d, eq. 17)")
            return exc.fallback
        except (np.linalg.LinAlgError, RuntimeError, ValueError) as exc:  # singular Λ, solver abort
            self._complain(f"wrench QP could not be solved ({type(exc).__name__}: {exc})")
            return None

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
    will do; default the first of the robots folder). Returns the seconds it took (~30-40 s on a new
    machine, < 1 s once cached). `make install` calls it."""
    t0 = time.perf_counter()
    if robot is None:
        robot = available_robots()[0]
    rob = load_robot(robot) if isinstance(robot, str) else robot
    rob.state_map.to_pin(*rob.standing_mj_state())  # the plant-side kernel (model/state.py)
    q, v = rob.q_stand.copy(), np.zeros(rob.model.nv)
    for variant in VARIANTS:
        ctrl = Controller(rob, variant)
        ctrl.tick(q, v, ctrl.capture_reference(q))
        G, r_tasks, g_u, _ = ctrl.qp_inputs()
        ctrl.tick_qp.solve(G, r_tasks, g_u)  # the step-by-step QP path (tests, readers): qp_result
    return time.perf_counter() - t0
