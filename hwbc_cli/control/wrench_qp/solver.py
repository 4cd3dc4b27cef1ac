"""The staged wrench QP of eq. (11)-(17) with the soft constraints of Sec. II-E (problem.py has the
data and the rows).

Three stages, each solved only if the previous one is infeasible:
  hard      eq. (11)-(16) as printed.
  soft      r_k -> alpha_k r_k, alpha_k in [0, 1], cost + w_k (1 - alpha_k)^2 (Sec. II-E).
  fallback  eq. (11) in the least-squares sense, lexicographically: first min |s|^2 over (F_bal, alpha, s)
            with G F_bal + sum alpha_k r_k + s = m g0 and (13)-(16) hard (F_bal, alpha only weakly
            regularized), then the soft stage with m g0 - s* in place of m g0.
            One QP with a weight w_s >> w_k on s failed numerically (weights 1e-3 ... 1e14 in one Hessian).
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np

from hwbc_cli.control.params import FRICTION_MODELS, QP_BACKENDS, ControllerParams
from hwbc_cli.control.wrench_qp.backends import (
    CasadiBuffer,
    Solved,
    clarabel_settings,
    qpoases_conic,
    solve_clarabel,
    solve_daqp,
)
from hwbc_cli.control.wrench_qp.problem import (
    FEAS_TOL,
    ROWS_PER_CONTACT,
    WrenchProblem,
    WrenchQPError,
    WrenchSolution,
    contact_rows,
    feasible,
    scale,
)

log = logging.getLogger(__name__)

_STAGES = ("hard", "soft", "fallback")
FALLBACK_REG = 1e-2  # fallback step 1: regularization of F_bal (weight Q) and alpha (weight 1)


class WrenchQP:
    """Eq. (11)-(17) for fixed sizes (psi contacts, n joints, task names); reuse it every tick."""

    def __init__(
        self,
        n_contacts: int,
        n_joints: int,
        tasks: tuple[str, ...],
        backend: str = "qpoases",
        friction: str = "pyramid",
        soft_order: tuple[str, ...] | None = None,
        soft_weight_base: float | None = None,
    ):
        defaults = ControllerParams()
        soft_order = defaults.soft_order if soft_order is None else tuple(soft_order)
        base = defaults.soft_weight_base if soft_weight_base is None else soft_weight_base
        if backend not in QP_BACKENDS or friction not in FRICTION_MODELS:
            raise ValueError(f"backend must be one of {QP_BACKENDS}, friction one of {FRICTION_MODELS}")
        if backend != "clarabel" and friction == "cone":
            raise ValueError("friction='cone' (second-order cone) needs backend='clarabel'")
        if missing := [t for t in tasks if t not in soft_order]:
            raise ValueError(f"tasks {missing} are not in soft_order {soft_order}")
        self.psi, self.n, self.backend, self.friction = n_contacts, n_joints, backend, friction
        self.tasks = tuple(t for t in soft_order if t in tasks)  # column order of alpha
        self.w_soft = np.array([base * 100.0 ** soft_order.index(t) for t in self.tasks])
        self.sizes = {"hard": (0, 0), "soft": (len(self.tasks), 0), "fallback": (len(self.tasks), 6)}
        self.n_rows = 6 + ROWS_PER_CONTACT[friction] * n_contacts + n_joints  # rows of A
        self._buffers: dict[str, CasadiBuffer] = {}
        if backend == "qpoases":
            m = self.n_rows
            for stage in _STAGES:
                nx = 6 * n_contacts + sum(self.sizes[stage])
                self._buffers[stage] = CasadiBuffer(qpoases_conic(f"wrench_{stage}", nx, m), nx, m)
        elif backend == "clarabel":
            self._settings = clarabel_settings()

    def _assemble(self, p: WrenchProblem, stage: str):
        """Scaled, shifted stage QP: min 1/2 |u|^2, lb <= A u <= ub, lbz <= u <= ubz; x = (u + z_d) / D."""
        K, n_s = self.sizes[stage]
        nF = 6 * self.psi
        R = np.column_stack([p.r_tasks[t] for t in self.tasks]) if self.tasks else np.zeros((6 + self.n, 0))
        G_u, G_l, R_u, R_l = p.G[:6], p.G[6:], R[:6], R[6:]
        C, lbC, ubC = contact_rows(p, self.friction)
        Xi_u = np.hstack([G_u, R_u[:, :K], np.eye(6)[:, :n_s]])  # eq. (11), columns (F_bal, alpha, s)
        Xi_l = np.hstack([G_l, R_l[:, :K], np.zeros((self.n, n_s))])
        r_u, r_l = (R_u.sum(1), R_l.sum(1)) if K == 0 else (np.zeros(6), np.zeros(self.n))
        A = np.vstack([Xi_u, np.hstack([C, np.zeros((len(C), K + n_s))]), Xi_l])
        lb = np.concatenate([p.g_u - r_u, lbC, -p.tau_max - r_l])  # eq. (16)
        ub = np.concatenate([p.g_u - r_u, ubC, p.tau_max - r_l])
        D = np.sqrt(np.concatenate([p.Q_diag, self.w_soft[:K]]))
        if n_s:  # fallback step 1: the residual s of eq. (11), in N and Nm, dominates the cost
            D = np.concatenate([FALLBACK_REG * np.sqrt(p.Q_diag), np.full(K, FALLBACK_REG), np.ones(n_s)])
        z_d = D * np.concatenate([p.F_des, np.ones(K), np.zeros(n_s)])
        lbz = D * np.concatenate([np.full(nF, -np.inf), np.zeros(K), np.full(n_s, -np.inf)])
        ubz = D * np.concatenate([np.full(nF, np.inf), np.ones(K), np.full(n_s, np.inf)])
        A, lb, ub = scale(A, lb, ub, D, z_d)  # shift u = z - z_d: cost 1/2 |u|^2 is ~0 at the optimum,
        return A, lb, ub, lbz - z_d, ubz - z_d, z_d, D  # so gap tolerances bite

    def _solve_qpoases(self, stage, A, lb, ub, lbz, ubz) -> Solved:
        b = self._buffers[stage]
        b.A[:] = A
        b.lb[:], b.ub[:], b.lbx[:], b.ubx[:] = lb, ub, lbz, ubz
        return b.solve()

    def _solve_clarabel(self, p, A, lb, ub, lbz, ubz, z_d, D) -> Solved:
        mu = p.mu if self.friction == "cone" else None
        return solve_clarabel(A, lb, ub, lbz, ubz, z_d, D, self._settings, mu)

    def _feasible(self, p, z, A, lb, ub, lbz, ubz, z_d, D) -> bool:
        if not feasible(A, lb, ub, lbz, ubz, z, z_d):
            return False
        if self.friction == "cone":  # the second-order cones of eq. (14), not rows of A
            F = ((z + z_d)[: 6 * self.psi] / D[: 6 * self.psi]).reshape(-1, 6)
            cone = np.hypot(F[:, 0], F[:, 1]) - p.mu * F[:, 2]
            return bool(np.max(cone) <= FEAS_TOL * max(1.0, np.abs(F).max()))
        return True

    def solve(self, p: WrenchProblem) -> WrenchSolution:
        """F_bal from eq. (12) s.t. (11), (13)-(16); tau from eq. (17); soft stages only if infeasible."""
        if (p.n_contacts, p.n_joints) != (self.psi, self.n) or set(p.r_tasks) != set(self.tasks):
            raise ValueError(f"problem does not match this WrenchQP ({self.psi}, {self.n}, {self.tasks})")
        outcomes = []
        for stage in _STAGES if self.tasks else ("hard", "fallback"):
            x, why = self._step(p, stage)
            if x is None:
                log.debug("wrench QP stage %s not solved: %s", stage, why)
                outcomes.append(f"{stage}: {why}")
                continue
            if stage == "fallback":  # step 2: the soft stage on the part of m g0 that can be carried
                log.debug("wrench QP: eq. (11) cannot hold, residual %s", np.round(x[-6:], 3))
                x2, _ = self._step(replace(p, g_u=p.g_u - x[-6:]), "soft")
                x = x if x2 is None else x2
            return self._solution(p, stage, x)
        fb = self._solution(p, "failed", p.F_des.copy())
        raise WrenchQPError(f"wrench QP: no stage solved ({'; '.join(outcomes)})", p, fb)

    def _step(self, p: WrenchProblem, stage: str) -> tuple[np.ndarray | None, str]:
        """One stage: (x = (F_bal, alpha, s), "") if the backend succeeded and the result passes our
        own check, else (None, why)."""
        A, lb, ub, lbz, ubz, z_d, D = self._assemble(p, stage)
        if self.backend == "qpoases":
            z, status = self._solve_qpoases(stage, A, lb, ub, lbz, ubz)
        elif self.backend == "daqp":
            z, status = solve_daqp(A, lb, ub, lbz, ubz)
        else:
            z, status = self._solve_clarabel(p, A, lb, ub, lbz, ubz, z_d, D)
        if z is None:
            return None, status
        if not self._feasible(p, z, A, lb, ub, lbz, ubz, z_d, D):
            return (
                None,
                f"{status}, but the solution violates a constraint by more than {FEAS_TOL:g} (scaled)",
            )
        return (z + z_d) / D, ""

    def _solution(self, p: WrenchProblem, stage: str, x: np.ndarray) -> WrenchSolution:
        K, n_s = self.sizes.get(stage, (0, 0))
        nF = 6 * self.psi
        F_bal = x[:nF]
        alpha = np.clip(x[nF : nF + K], 0.0, 1.0) if K else np.ones(len(self.tasks))
        R = np.column_stack([p.r_tasks[t] for t in self.tasks]) if self.tasks else np.zeros((6 + self.n, 0))
        Xi_F = p.G @ F_bal + R @ alpha
        tau = -Xi_F[6:]  # eq. (17)
        if stage == "failed":
            tau = np.clip(tau, -p.tau_max, p.tau_max)
        relaxed = tuple(t for t, a in zip(self.tasks, alpha, strict=True) if a < 1.0 - 1e-6)
        status = {"hard": "optimal", "failed": "failed"}.get(stage, "relaxed")
        if status == "relaxed":
            log.debug("wrench QP %s: relaxed %s, alpha %s", stage, relaxed, np.round(alpha, 4))
        return WrenchSolution(
            F_bal=F_bal,
            tau=tau,
            status=status,
            relaxed=relaxed,
            alpha=dict(zip(self.tasks, map(float, alpha), strict=True)),
            eq11_residual=Xi_F[:6] - p.g_u,
        )
