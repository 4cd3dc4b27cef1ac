"""Wrench distribution QP, eq. (11)-(17), with the soft constraints of Sec. II-E.

Decision variable F_bal in R^{6 psi}: per contact the wrench (f; m) the ground exerts on the robot,
in the sole frame at the sole origin. The generalized force is Xi F = G F_bal + sum_k r_k, with
G = J_bal^T (sole rotations folded in) and r_k = N_k J_k^T F_k the known task contributions.

Three stages, each solved only if the previous one is infeasible:
  hard      eq. (11)-(16) as printed.
  soft      r_k -> alpha_k r_k, alpha_k in [0, 1], cost + w_k (1 - alpha_k)^2 (Sec. II-E).
  fallback  eq. (11) in the least-squares sense, lexicographically: first min |s|^2 over (F_bal, alpha, s)
            with G F_bal + sum alpha_k r_k + s = m g0 and (13)-(16) hard (F_bal, alpha only weakly
            regularized), then the soft stage with m g0 - s* in place of m g0.
            One QP with a weight w_s >> w_k on s failed numerically (weights 1e-3 ... 1e14 in one Hessian).
Variables are scaled so the cost is |z - z_d|^2 (z = D x, D = sqrt of the weights) and every
constraint row is normalized to unit inf-norm: the raw QP mixes forces ~1e3 N with weights 1e-3.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hwbc_cli import kernels
from hwbc_cli.errors import QPError
from hwbc_cli.params import FRICTION_MODELS, QP_BACKENDS, ControllerParams
from hwbc_cli.qp_backends import (
    DAQP_EQ,
    CasadiBuffer,
    DaqpWarm,
    clarabel_settings,
    qpoases_conic,
    solve_clarabel,
    solve_daqp,
)
from hwbc_cli.qp_backends import DAQP_SETTINGS as DAQP_SETTINGS  # re-exported: it was defined here

log = logging.getLogger(__name__)

ROWS_PER_CONTACT = {"pyramid": 9, "cone": 5}  # f_z >= f_min, [4 pyramid rows], 4 CoP rows
FEAS_TOL = 1e-6  # accepted violation of a normalized constraint row, relative to max(1, |z|_inf)
_STAGES = ("hard", "soft", "fallback")
FALLBACK_REG = 1e-2  # fallback step 1: regularization of F_bal (weight Q) and alpha (weight 1)


@dataclass(frozen=True, eq=False)
class WrenchProblem:
    """Data of eq. (11)-(16). Per-contact scalars may be given as floats; they are broadcast to (psi,)."""

    G: np.ndarray  # (6+n, 6 psi) = J_bal^T
    r_tasks: dict[str, np.ndarray]  # name -> (6+n,) N_k J_k^T F_k
    g_u: np.ndarray  # (6,) m g0
    tau_max: np.ndarray  # (n,)
    F_des: np.ndarray  # (6 psi,) F_bal^d
    Q_diag: np.ndarray  # (6 psi,)
    mu: np.ndarray | float = 0.4
    f_min: np.ndarray | float = 50.0
    x_min: np.ndarray | float = -0.07
    x_max: np.ndarray | float = 0.13
    y_min: np.ndarray | float = -0.045
    y_max: np.ndarray | float = 0.045

    def __post_init__(self) -> None:
        n_gen, n_F = np.shape(self.G)
        if n_F % 6 or n_gen < 6:
            raise ValueError(f"G must be (6+n, 6 psi), got {np.shape(self.G)}")
        psi, n = n_F // 6, n_gen - 6
        shapes = {"g_u": (6,), "tau_max": (n,), "F_des": (n_F,), "Q_diag": (n_F,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"{name} must have shape {shape}, got {np.shape(getattr(self, name))}")
        for name, r in self.r_tasks.items():
            if np.shape(r) != (n_gen,):
                raise ValueError(f"r_tasks[{name!r}] must have shape ({n_gen},), got {np.shape(r)}")
        for name in ("mu", "f_min", "x_min", "x_max", "y_min", "y_max"):
            object.__setattr__(self, name, np.broadcast_to(np.asarray(getattr(self, name), float), (psi,)))

    @property
    def n_contacts(self) -> int:
        return self.G.shape[1] // 6

    @property
    def n_joints(self) -> int:
        return self.G.shape[0] - 6

    def save(self, path: str | os.PathLike) -> None:
        """Write every field to an .npz file (task vectors as r_<name>)."""
        arrays: dict[str, Any] = {
            k: np.asarray(getattr(self, k)) for k in self.__dataclass_fields__ if k != "r_tasks"
        }
        arrays.update({f"r_{k}": v for k, v in self.r_tasks.items()})
        np.savez(path, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> WrenchProblem:
        with np.load(path) as d:
            r = {k[2:]: d[k] for k in d.files if k.startswith("r_")}
            return cls(r_tasks=r, **{k: d[k] for k in d.files if not k.startswith("r_")})


@dataclass(frozen=True, eq=False)
class WrenchSolution:
    F_bal: np.ndarray  # (6 psi,)
    tau: np.ndarray  # (n,) eq. (17)
    status: str  # "optimal" | "relaxed" | "failed"
    relaxed: tuple[str, ...]  # tasks with alpha_k < 1, in soft order
    alpha: dict[str, float]
    solve_time_s: float
    backend: str
    eq11_residual: np.ndarray = field(default_factory=lambda: np.zeros(6))  # nonzero only in fallback


class WrenchQPError(QPError):
    """Even the fallback QP failed. Keeps the problem and a finite safe `fallback` solution."""

    def __init__(self, message: str, problem: WrenchProblem, fallback: WrenchSolution):
        super().__init__(message)
        self.problem, self.fallback = problem, fallback

    def save(self, path: str | os.PathLike) -> None:
        self.problem.save(path)


def contact_rows(p: WrenchProblem, friction: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear rows of eq. (13)-(15) per contact in the sole frame: lb <= C F_bal <= ub."""
    k = ROWS_PER_CONTACT[friction]
    mu_, f_min, x_min, x_max, y_min, y_max = (
        np.broadcast_to(np.asarray(getattr(p, f), float), (p.n_contacts,))
        for f in ("mu", "f_min", "x_min", "x_max", "y_min", "y_max")
    )
    C = np.zeros((k * p.n_contacts, 6 * p.n_contacts))
    lb, ub = np.full(len(C), -np.inf), np.zeros(len(C))
    for i in range(p.n_contacts):
        r, c = k * i, 6 * i
        mu, fx, fy, fz, mx, my = mu_[i], c, c + 1, c + 2, c + 3, c + 4
        C[r, fz], lb[r], ub[r] = 1.0, f_min[i], np.inf  # (13)
        pyramid = [{fx: 1, fz: -mu}, {fx: -1, fz: -mu}, {fy: 1, fz: -mu}, {fy: -1, fz: -mu}]  # (14)
        rows = [] if friction == "cone" else pyramid
        rows += [  # (15): x_min f_z <= -m_y <= x_max f_z, y_min f_z <= m_x <= y_max f_z
            {my: -1, fz: -x_max[i]},
            {my: 1, fz: x_min[i]},
            {mx: 1, fz: -y_max[i]},
            {mx: -1, fz: y_min[i]},
        ]
        for j, row in enumerate(rows, start=r + 1):
            for col, v in row.items():
                C[j, col] = v
    return C, lb, ub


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
        A = A / D
        rn = np.abs(A).max(axis=1)
        rn[rn == 0] = 1.0
        A, Az_d = A / rn[:, None], (A @ z_d) / rn  # shift u = z - z_d: cost 1/2 |u|^2 is ~0 at the optimum,
        return A, lb / rn - Az_d, ub / rn - Az_d, lbz - z_d, ubz - z_d, z_d, D  # so gap tolerances bite

    def _solve_qpoases(self, stage, A, lb, ub, lbz, ubz) -> np.ndarray | None:
        b = self._buffers[stage]
        b.A[:] = A
        b.lb[:], b.ub[:], b.lbx[:], b.ubx[:] = lb, ub, lbz, ubz
        return b.solve()

    def _solve_clarabel(self, p, A, lb, ub, lbz, ubz, z_d, D) -> np.ndarray | None:
        mu = p.mu if self.friction == "cone" else None
        return solve_clarabel(A, lb, ub, lbz, ubz, z_d, D, self._settings, mu)

    def _feasible(self, p, z, A, lb, ub, lbz, ubz, z_d, D) -> bool:
        if z is None or not np.all(np.isfinite(z)):
            return False
        tol = FEAS_TOL * max(1.0, np.abs(z + z_d).max())
        Az = A @ z
        viol = max(np.max(lb - Az), np.max(Az - ub), np.max(lbz - z), np.max(z - ubz))
        if self.friction == "cone":
            F = ((z + z_d)[: 6 * self.psi] / D[: 6 * self.psi]).reshape(-1, 6)
            cone = np.hypot(F[:, 0], F[:, 1]) - p.mu * F[:, 2]
            if np.max(cone) > FEAS_TOL * max(1.0, np.abs(F).max()):
                return False
        return viol <= tol

    def solve(self, p: WrenchProblem) -> WrenchSolution:
        """F_bal from eq. (12) s.t. (11), (13)-(16); tau from eq. (17); soft stages only if infeasible."""
        if (p.n_contacts, p.n_joints) != (self.psi, self.n) or set(p.r_tasks) != set(self.tasks):
            raise ValueError(f"problem does not match this WrenchQP ({self.psi}, {self.n}, {self.tasks})")
        t0 = time.perf_counter()
        for stage in _STAGES if self.tasks else ("hard", "fallback"):
            x = self._step(p, stage)
            if x is None:
                log.debug("wrench QP stage %s infeasible (%s)", stage, self.backend)
                continue
            if stage == "fallback":  # step 2: the soft stage on the part of m g0 that can be carried
                log.debug("wrench QP: eq. (11) cannot hold, residual %s", np.round(x[-6:], 3))
                x2 = self._step(replace(p, g_u=p.g_u - x[-6:]), "soft")
                x = x if x2 is None else x2
            return self._solution(p, stage, x, time.perf_counter() - t0)
        fb = self._solution(p, "failed", p.F_des.copy(), time.perf_counter() - t0)
        raise WrenchQPError(f"wrench QP infeasible even with soft constraints ({self.backend})", p, fb)

    def _step(self, p: WrenchProblem, stage: str) -> np.ndarray | None:
        """One stage: x = (F_bal, alpha, s) if the backend succeeded and the result passes our own check."""
        A, lb, ub, lbz, ubz, z_d, D = self._assemble(p, stage)
        if self.backend == "qpoases":
            z = self._solve_qpoases(stage, A, lb, ub, lbz, ubz)
        elif self.backend == "daqp":
            z = solve_daqp(A, lb, ub, lbz, ubz)
        else:
            z = self._solve_clarabel(p, A, lb, ub, lbz, ubz, z_d, D)
        return (z + z_d) / D if self._feasible(p, z, A, lb, ub, lbz, ubz, z_d, D) else None

    def _solution(self, p: WrenchProblem, stage: str, x: np.ndarray, dt: float) -> WrenchSolution:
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
            solve_time_s=dt,
            backend=self.backend,
            eq11_residual=Xi_F[:6] - p.g_u,
        )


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
        C, lbC, ubC = contact_rows(dummy, qp.friction)
        C = C / self.D
        rnC = np.abs(C).max(axis=1)
        rnC[rnC == 0] = 1.0
        C, Cz_d = C / rnC[:, None], (C @ self.z_d) / rnC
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
        self.A[nG:], self.lb[nG:], self.ub[nG:] = C, lbC / rnC - Cz_d, ubC / rnC - Cz_d
        self._dummy = dummy  # the constants as a problem (clarabel's cone rows read mu from it)
        sense = np.zeros(m, dtype=np.int32)
        sense[:6] = DAQP_EQ
        self._daqp = DaqpWarm(sense)
        self.t_build = self.t_solve = 0.0

    def _solve_hard(self) -> np.ndarray | None:
        if self.qp.backend == "qpoases":
            return self._buf.solve()
        if self.qp.backend == "daqp":
            return self._daqp.solve(self.A, self.lb, self.ub)
        inf = np.full(self.A.shape[1], np.inf)
        return self.qp._solve_clarabel(self._dummy, self.A, self.lb, self.ub, -inf, inf, self.z_d, self.D)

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
        z = self._solve_hard()
        t2 = time.perf_counter()
        self.t_build, self.t_solve = t1 - t0, t2 - t1
        if z is not None:
            ok, F_bal, Xi_F = kernels.qp_result(A, self.lb, self.ub, z, self.z_d, self.D, G, r_sum, FEAS_TOL)
            if ok:
                return WrenchSolution(
                    F_bal=F_bal, tau=-Xi_F[6:], status="optimal", relaxed=(),
                    alpha=dict.fromkeys(self.qp.tasks, 1.0), solve_time_s=t2 - t0,
                    backend=self.qp.backend, eq11_residual=Xi_F[:6] - g_u,
                )  # fmt: skip
        p = WrenchProblem(G=G, r_tasks=dict(r_tasks), g_u=np.array(g_u, float), **self.constants)
        sol = self.qp.solve(p)
        self.t_solve = time.perf_counter() - t1
        return sol


_CACHE: dict[tuple, WrenchQP] = {}


def solve(
    problem: WrenchProblem,
    backend: str = "qpoases",
    friction: str = "pyramid",
    soft_order: tuple[str, ...] | None = None,
    soft_weight_base: float | None = None,
) -> WrenchSolution:
    """Solve eq. (11)-(17) for one problem; the WrenchQP for its sizes is built once and cached."""
    key = (
        problem.n_contacts,
        problem.n_joints,
        tuple(sorted(problem.r_tasks)),
        backend,
        friction,
        soft_order,
        soft_weight_base,
    )
    if key not in _CACHE:
        _CACHE[key] = WrenchQP(*key[:3], backend, friction, soft_order, soft_weight_base)
    return _CACHE[key].solve(problem)
