"""The per-tick wrench QP of a controller (the hard stage with its workspace kept between ticks)."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from hwbc_cli.control import kernels
from hwbc_cli.control.wrench_qp.backends import DAQP_EQ, CasadiBuffer, DaqpWarm, Solved, qpoases_conic
from hwbc_cli.control.wrench_qp.problem import FEAS_TOL, WrenchProblem, WrenchSolution, contact_rows, scale
from hwbc_cli.control.wrench_qp.solver import WrenchQP

EQ11_ROWS = 6  # the hard stage's first rows: eq. (11), the equalities (G rows of the base)


class FixedWrenchQP:
    """The per-tick wrench QP of a controller: the constants of eq. (12)-(16) (tau_max, F_bal^d, Q,
    contact parameters) are fixed at construction, so the hard stage keeps its matrices and its
    solver workspace and only the rows of G and the bounds are rewritten each tick (DAQP also warm
    starts from the previous active set). It is the same scaled QP as `WrenchQP._assemble(p, "hard")`
    with the rows reordered (G rows first, then the constant contact rows). When the hard stage is
    infeasible the full `WrenchProblem` is built and `WrenchQP.solve` runs every stage from scratch.

    Timing of the last call: `t_build`, `t_solve` (s).
    """

    def __init__(self, qp: WrenchQP, **constants: Any) -> None:
        """constants: the WrenchProblem fields other than G, r_tasks, g_u."""
        psi, n = qp.psi, qp.n
        self.qp, self.constants = qp, constants
        dummy = WrenchProblem(
            G=np.zeros((6 + n, 6 * psi)), r_tasks={t: np.zeros(6 + n) for t in qp.tasks}, g_u=np.zeros(6), **constants
        )  # fmt: skip
        self.F_des = np.asarray(constants["F_des"], float)
        self.tau_max = np.asarray(constants["tau_max"], float)
        self.D = np.sqrt(np.asarray(constants["Q_diag"], float))
        self.z_d = self.D * self.F_des
        C, lbC, ubC = scale(*contact_rows(dummy, qp.friction), self.D, self.z_d)
        nG, m, nx = 6 + n, 6 + n + len(C), 6 * psi
        self.nG = nG
        self.lo_off = np.concatenate([np.zeros(6), -self.tau_max])  # eq. (11) rows, then eq. (16)
        self.hi_off = np.concatenate([np.zeros(6), self.tau_max])
        if qp.backend == "qpoases":
            self._buf = CasadiBuffer(qpoases_conic("wrench_tick", nx, m), nx, m)
            self.A, self.lb, self.ub = self._buf.A, self._buf.lb, self._buf.ub
            self._buf.lbx[:], self._buf.ubx[:] = -np.inf, np.inf
        else:
            self.A, self.lb, self.ub = np.zeros((m, nx)), np.zeros(m), np.zeros(m)
        self.A[nG:], self.lb[nG:], self.ub[nG:] = C, lbC, ubC
        self._lbz, self._ubz = np.full(nx, -np.inf), np.full(nx, np.inf)  # no box bounds on the variables
        self._dummy = dummy  # the constants as a problem (clarabel's cone rows read mu from it)
        sense = np.zeros(m, dtype=np.int32)
        sense[:EQ11_ROWS] = DAQP_EQ
        self._daqp = DaqpWarm(sense)
        self._is_daqp = qp.backend == "daqp"
        # the active set of the last hard stage DAQP solved (kernels.active_set_from_duals), which
        # the next tick tries first (kernels.qp_on_active_set); empty for the other backends
        self.act = np.zeros(m + 1, dtype=np.int64)
        self.z = np.zeros(nx)  # that try's solution
        self.t_build = self.t_solve = 0.0

    def set_contact_bounds(self, F_des: np.ndarray, f_min: np.ndarray, f_max: np.ndarray) -> None:
        """New F_bal^d and normal-force bounds (eq. 13) from the next tick on: a support contact whose
        load is ramped in or out (experiment/transitions.py). Rewrites the constant contact rows and
        the shift z_d = D F_bal^d in place (the sizes, Q and the solver workspace stay)."""
        self.constants = {**self.constants, "F_des": F_des, "f_min": f_min, "f_max": f_max}
        self.F_des = np.asarray(F_des, float)
        self.z_d = self.D * self.F_des
        self._dummy = replace(self._dummy, F_des=self.F_des, f_min=f_min, f_max=f_max)
        C, lbC, ubC = scale(*contact_rows(self._dummy, self.qp.friction), self.D, self.z_d)
        nG = self.nG
        self.A[nG:], self.lb[nG:], self.ub[nG:] = C, lbC, ubC

    def _solve_hard(self) -> Solved:
        if self.qp.backend == "qpoases":
            return self._buf.solve()
        if self.qp.backend == "daqp":
            return self._daqp.solve(self.A, self.lb, self.ub)
        return self.qp._solve_clarabel(
            self._dummy, self.A, self.lb, self.ub, self._lbz, self._ubz, self.z_d, self.D
        )

    def solve_prepared(self, G: np.ndarray, r_sum: np.ndarray, off: np.ndarray, buf: np.ndarray) -> int:
        """The hard stage on the rows that kernels.tick_kernel wrote (the first 6+n rows of A, lb,
        ub) for G and Σ r_k = r_sum; F_bal and τ into the tick's buffer (kernels.tick_finish: its
        verdict)."""
        t1 = time.perf_counter()
        z = self._daqp.solve_x(self.A, self.lb, self.ub) if self._is_daqp else self._solve_hard()[0]
        self.t_solve = time.perf_counter() - t1
        if z is None:
            return kernels.HARD_FAILED
        verdict = int(kernels.tick_finish(
            self.A, self.lb, self.ub, self._lbz, self._ubz, z, self.z_d, self.D, G, r_sum, FEAS_TOL, off, buf
        ))  # fmt: skip
        if self._is_daqp and verdict == kernels.HARD_OPTIMAL:
            kernels.active_set_from_duals(self._daqp.lam, EQ11_ROWS, self.act)
        return verdict

    def solve_staged(self, G: np.ndarray, r_tasks: dict[str, np.ndarray], g_u: np.ndarray) -> WrenchSolution:
        """Every stage from scratch (WrenchQP.solve) with this QP's current constants."""
        t1 = time.perf_counter()
        p = WrenchProblem(G=G, r_tasks=dict(r_tasks), g_u=np.array(g_u, float), **self.constants)
        sol = self.qp.solve(p)
        self.t_solve += time.perf_counter() - t1
        return sol

    def solve(self, G: np.ndarray, r_tasks: dict[str, np.ndarray], g_u: np.ndarray) -> WrenchSolution:
        """As `WrenchQP.solve(WrenchProblem(G, r_tasks, g_u, **constants))`. G: (6+n, 6 psi)."""
        t0 = time.perf_counter()
        r = iter(r_tasks.values())
        r_sum = next(r).copy()
        for r_k in r:
            r_sum += r_k
        nG = self.nG
        kernels.qp_rows(
            G, r_sum, g_u, self.D, self.z_d, self.lo_off, self.hi_off, self.A[:nG], self.lb, self.ub
        )
        A = self.A
        t1 = time.perf_counter()
        z, _ = self._solve_hard()  # a failed hard stage goes to the staged solver, which reports why
        t2 = time.perf_counter()
        self.t_build, self.t_solve = t1 - t0, t2 - t1
        if z is not None:
            ok, F_bal, Xi_F = kernels.qp_result(
                A, self.lb, self.ub, self._lbz, self._ubz, z, self.z_d, self.D, G, r_sum, FEAS_TOL
            )
            if ok:
                return WrenchSolution(
                    F_bal=F_bal, tau=-Xi_F[6:], status="optimal", relaxed=(),
                    alpha=dict.fromkeys(self.qp.tasks, 1.0), eq11_residual=Xi_F[:6] - g_u,
                )  # fmt: skip
        return self.solve_staged(G, r_tasks, g_u)
