"""One controller for the three variants: state in → τ out (eq. 10–17, 21).

The variant is data (hierarchy.REGISTRY); this class only wires dynamics → tasks → hierarchy →
wrench QP. References are given per tick as a `Reference`.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from . import dynamics, kernels
from .hierarchy import get_variant, task_columns
from .params import ControllerParams, com_damping
from .robot import Robot
from .tasks import gain_rows
from .wrench_qp import FixedWrenchQP, WrenchQP, WrenchQPError, WrenchSolution

log = logging.getLogger(__name__)


@dataclass
class Reference:
    """Desired poses at one instant: CoM frame C, each hand frame, the joint posture."""

    x_c: np.ndarray
    R_c: np.ndarray
    hands: dict[str, tuple[np.ndarray, np.ndarray]]  # frame name → (p_d, R_d)
    theta: np.ndarray


@dataclass
class TickResult:
    tau: np.ndarray  # (n,) joint torques, pinocchio joint order
    F_bal: np.ndarray  # (6ψ,) commanded ground wrenches in the sole frames
    qp_status: str  # optimal | relaxed | failed
    relaxed: tuple[str, ...]
    dyn: dynamics.ComDynamics
    timing: dict[str, float] = field(default_factory=dict)  # seconds per part


class Controller:
    def __init__(self, robot: Robot, variant: str, params: ControllerParams | None = None) -> None:
        self.robot = robot
        self.variant = get_variant(variant)
        self.params = params or ControllerParams()
        self.data = robot.model.createData()
        g = self.params.gains
        # The compliance gains (K, D, L, B) as the (4, 3) rows kernels.cartesian_wrench takes.
        self._hand_gains = gain_rows(g.K_hand, g.D_hand, g.L_hand, g.B_hand)
        self._com_gains = gain_rows(g.K_c, com_damping(self.params, robot.mass), g.L_c, g.B_c)
        self.feet = tuple(robot.feet.values())
        self.hands = tuple(robot.hands.values())
        n, psi = robot.n, len(self.feet)
        tasks = ("int", "com", "pose") if self.variant.projected else ("int", "com")
        c = self.params.contact
        self.qp = WrenchQP(
            psi, n, tasks, self.params.qp_backend, self.params.friction,
            self.params.soft_order, self.params.soft_weight_base,
        )  # fmt: skip
        w = robot.mass * 9.81 / psi  # F_bal^d: the weight shared equally, CoP at the sole origins
        self.F_des = np.tile([0.0, 0.0, w, 0.0, 0.0, 0.0], psi)
        self.Q_diag = np.tile(np.array(c.Q_diag), psi)
        x_min, x_max, y_min, y_max = robot.contact_rectangle
        self._qp_consts: dict[str, Any] = dict(
            tau_max=robot.tau_max, F_des=self.F_des, Q_diag=self.Q_diag, mu=c.mu, f_min=c.f_min,
            x_min=x_min, x_max=x_max, y_min=y_min, y_max=y_max,
        )  # fmt: skip
        self.tick_qp = FixedWrenchQP(self.qp, **self._qp_consts)
        # g̃ = T⁻ᵀ g = (m g₀, 0, ..., 0) (DESIGN.md §5): the upper six rows of eq. (11)'s right side.
        m_total = pin.computeTotalMass(robot.model)
        self.g_u = np.concatenate([-m_total * robot.model.gravity.linear, np.zeros(3)])
        self._last_tau = np.zeros(n)
        self._last_F_bal = self.F_des.copy()
        self._failures = 0
        self._g = (float(g.K_pose), float(g.D_pose))
        self._nF, self._nI = 6 * psi, 6 * len(self.hands)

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
        """τ for the state (q, v) (pinocchio) and the references. timing: seconds per part."""
        timing: dict[str, float] = {}
        t0 = time.perf_counter()
        # A sum of finite numbers is finite (short of overflow at ~1e308): one reduction per vector.
        finite_state = math.isfinite(q.sum()) and math.isfinite(v.sum())
        d = dynamics.compute(self.robot, self.data, q, v, timing)
        t1 = time.perf_counter()
        # dynamics.compute stacks the frames in robot.frame_ids order: feet, then hands.
        F_int = np.empty(self._nI)
        H, tw = d.H, d.twists
        for i, k in enumerate(range(len(self.feet), len(d.frames))):
            p_d, R_d = ref.hands[self.hands[i]]
            out = F_int[6 * i : 6 * i + 6]
            kernels.cartesian_wrench(
                H[k, :3, 3], H[k, :3, :3], tw[6 * k : 6 * k + 6], p_d, R_d, self._hand_gains, out
            )
        F_c = np.empty(6)
        kernels.cartesian_wrench(d.x_c, d.R_c, d.xi[:6], ref.x_c, ref.R_c, self._com_gains, F_c)
        tau_pose = kernels.posture_torque(q[7:], v[6:], ref.theta, *self._g)
        t2 = time.perf_counter()
        nF = self._nF
        J_bal, R_feet = d.J_t_stack[:nF], d.R_stack[: len(self.feet)]
        F = {"int": F_int, "com": F_c, "pose": tau_pose}
        sol: WrenchSolution | None = None
        tau_after: np.ndarray | None = None
        t3 = t2
        try:
            r, tau_after = task_columns(self.variant, d, nF, F)
            G = kernels.wrench_map(J_bal, R_feet)  # J_balᵀ diag(R_f, R_f, ...) (DESIGN.md §4)
            t3 = time.perf_counter()
            if finite_state:  # finite (q, v) give finite QP data; a singular Λ raises below
                sol = self.tick_qp.solve(G, r, self.g_u)
            else:
                self._complain("non-finite state")
        except WrenchQPError as exc:
            self._complain(f"{exc}; using its clipped fallback")
            sol = exc.fallback
        except (np.linalg.LinAlgError, RuntimeError, ValueError) as exc:  # singular Λ, solver abort
            self._complain(f"wrench QP could not be solved ({type(exc).__name__}: {exc})")
        t4 = time.perf_counter()
        tau = self._last_tau if sol is None or tau_after is None else sol.tau + tau_after
        if sol is not None and math.isfinite(tau.sum()):
            F_bal, status, relaxed = sol.F_bal, sol.status, sol.relaxed
        else:
            if sol is not None:
                self._complain("non-finite torque")
            tau, F_bal, status, relaxed = self._last_tau.copy(), self._last_F_bal, "failed", ()
        self._last_F_bal = F_bal
        self._last_tau = tau
        t5 = time.perf_counter()
        timing.update(
            dynamics=t1 - t0, tasks=t2 - t1, hierarchy=t3 - t2, qp_build=self.tick_qp.t_build,
            qp_solve=self.tick_qp.t_solve, qp=t4 - t3, tick=t5 - t0,
        )  # fmt: skip
        return TickResult(tau=tau, F_bal=F_bal, qp_status=status, relaxed=relaxed, dyn=d, timing=timing)

    def _complain(self, msg: str) -> None:
        """Log a failed tick: the first one, then every 1000th (a bad run must not flood the log)."""
        self._failures += 1
        if self._failures == 1 or self._failures % 1000 == 0:
            log.error("%s; holding the previous torque (failed ticks so far: %d)", msg, self._failures)
