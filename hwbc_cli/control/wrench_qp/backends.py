"""Backend plumbing of the wrench QP (solver.py, tick.py): qpOASES through casadi, DAQP, Clarabel.

Each stage QP arrives here scaled and shifted: min 1/2 |u|^2 s.t. lb <= A u <= ub, lbz <= u <= ubz
(rows with lb == ub are equalities). The solvers return (u, status): u is None when the backend reports
failure, status is the backend's own word for the outcome; problem.feasible checks every returned u itself.
"""

from __future__ import annotations

import ctypes
import io
import os
import sys
from contextlib import contextmanager, redirect_stdout
from typing import Any

import casadi as ca
import clarabel
import daqp
import numpy as np
import scipy.sparse as sp

# DAQP: the primal tolerance is absolute on the normalized rows; its default 1e-6 lets an inequality
# be violated by that much before it is activated, which moved F_bal by ~1e-7 relative. Dual
# tolerance stays at its default (1e-12).
DAQP_SETTINGS = {"primal_tol": 1e-9}
DAQP_EQ = 5  # sense flag: equality (immutable + active)
DAQP_FLAGS = {1: "optimal", 2: "soft optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
              -4: "iteration limit", -5: "nonconvex", -6: "initial point infeasible"}  # fmt: skip
Solved = tuple[np.ndarray | None, str]  # (u or None, the backend's status)


@contextmanager
def quiet_stdout():
    """qpOASES prints its copyright banner when constructed, whatever printLevel says. casadi routes
    it through Python's sys.stdout when that is replaced (pytest), else through C stdio on fd 1."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as devnull, redirect_stdout(io.StringIO()):
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            ctypes.CDLL(None).fflush(None)  # C stdio buffers the banner when stdout is not a tty
            os.dup2(saved, 1)
            os.close(saved)


class CasadiBuffer:
    """A casadi conic called through `Function.buffer()`: the arguments live in fixed numpy arrays in
    casadi's column-major layout, which skips the per-call conversion of every numpy argument
    (~50 µs each through the normal call, DESIGN.md §8). `A` is a (m, nx) view into argument "a"."""

    def __init__(self, fn: ca.Function, nx: int, m: int) -> None:
        self.fn = fn
        with quiet_stdout():  # each buffer has its own qpOASES instance, and its own banner
            self._buf, self._eval = fn.buffer()
        self.arg = {name: np.zeros(fn.sparsity_in(i).nnz()) for i, name in enumerate(fn.name_in())}
        self.res = {name: np.zeros(fn.sparsity_out(i).nnz()) for i, name in enumerate(fn.name_out())}
        buf: Any = self._buf  # casadi's stubs want a size argument that the binding rejects
        for i, name in enumerate(fn.name_in()):
            if self.arg[name].size:
                buf.set_arg(i, self.arg[name].data)
        for i, name in enumerate(fn.name_out()):
            if self.res[name].size:
                buf.set_res(i, self.res[name].data)
        self.arg["h"][:] = np.eye(nx).ravel()  # the scaled cost is 1/2 |u|^2
        self.A = self.arg["a"].reshape(nx, m).T
        self.lb, self.ub, self.lbx, self.ubx = (self.arg[k] for k in ("lba", "uba", "lbx", "ubx"))

    def solve(self) -> Solved:
        self._eval()
        stats = self._buf.stats()
        status = str(stats.get("return_status", "success" if stats["success"] else "failed"))
        return (self.res["x"].copy() if stats["success"] else None), f"qpOASES {status}"


def qpoases_conic(name: str, nx: int, m: int) -> ca.Function:
    opts: dict[str, Any] = {"printLevel": "none", "error_on_fail": False, "hessian_type": "posdef"}
    sparsity = {"h": ca.Sparsity.dense(nx, nx), "a": ca.Sparsity.dense(m, nx)}
    with quiet_stdout():
        qp = ca.conic(name, "qpoases", sparsity, opts)
        qp(h=np.eye(nx), g=np.zeros(nx), a=np.zeros((m, nx)), lba=-1.0, uba=1.0)  # banner, again
    return qp


def _daqp_status(flag: int) -> str:
    return f"DAQP {DAQP_FLAGS.get(flag, f'exit flag {flag}')}"


def solve_daqp(A, lb, ub, lbz, ubz) -> Solved:
    """One cold DAQP solve of the stage QP."""
    nx = A.shape[1]
    sense = np.zeros(nx + len(lb), dtype=np.int32)
    sense[nx:][lb == ub] = DAQP_EQ
    bu, bl = np.concatenate([ubz, ub]), np.concatenate([lbz, lb])
    x, _, flag, _ = daqp.solve(
        np.eye(nx), np.zeros(nx), np.ascontiguousarray(A), bu, bl, sense, **DAQP_SETTINGS
    )
    return (np.asarray(x) if flag == 1 else None), _daqp_status(flag)


class DaqpWarm:
    """A daqp.Model set up on the first solve and updated afterwards, so DAQP warm starts from the
    previous active set; after a failure the next solve starts cold. `sense`: DAQP's row flags."""

    def __init__(self, sense: np.ndarray) -> None:
        self._sense = sense
        self._daqp: daqp.Model | None = None
        self.lam = np.zeros(len(sense))  # the last optimal solve's multipliers of the rows

    def solve(self, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> Solved:
        x, flag = self._run(A, lb, ub)
        return (None if x is None else np.asarray(x)), _daqp_status(flag)

    def solve_x(self, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray | None:
        """As solve, the solution only (None on failure): the per-tick path, which reads no status."""
        return self._run(A, lb, ub)[0]

    def _run(self, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> tuple[np.ndarray | None, int]:
        """(x or None, DAQP's exit flag); keeps the multipliers of an optimal solve in `lam`."""
        if self._daqp is None:
            self._daqp = daqp.Model()
            nx = A.shape[1]
            self._daqp.setup(np.eye(nx), np.zeros(nx), A, ub, lb, self._sense.copy())
            self._daqp.settings = DAQP_SETTINGS
        else:  # keeps the previous active set: the warm start
            self._daqp.update(A=A, bupper=ub, blower=lb)
        x, _, flag, info = self._daqp.solve()
        if flag != 1:
            self._daqp = None  # start the next tick cold
            return None, flag
        self.lam = info["lam"]
        return x, flag


def clarabel_settings() -> clarabel.DefaultSettings:
    """Clarabel settings of the wrench QP (quiet, no presolve, tight tolerances)."""
    s = clarabel.DefaultSettings()
    s.verbose, s.presolve_enable = False, False
    # Tight on purpose: the soft stage carries weights up to 1e8 next to Q = 1e-3, and at 1e-10
    # F_bal differed from qpOASES by 1e-4 (relative) there; all tested problems still reach Solved.
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-14
    s.tol_ktratio = 1e-12
    s.tol_infeas_abs = s.tol_infeas_rel = 1e-9
    return s


def solve_clarabel(A, lb, ub, lbz, ubz, z_d, D, settings, mu=None) -> Solved:
    """The stage QP with Clarabel; with `mu` (per contact), also the friction cones of eq. (14)."""
    nx, eq = len(z_d), np.flatnonzero(lb == ub)
    up, lo = np.flatnonzero(np.isfinite(ub) & (lb != ub)), np.flatnonzero(np.isfinite(lb) & (lb != ub))
    I = np.eye(nx)
    bu, bl = np.flatnonzero(np.isfinite(ubz)), np.flatnonzero(np.isfinite(lbz))
    blocks = [A[eq], A[up], -A[lo], I[bu], -I[bl]]
    b = [lb[eq], ub[up], -lb[lo], ubz[bu], -lbz[bl]]
    n_nonneg = len(up) + len(lo) + len(bu) + len(bl)
    cones = [clarabel.ZeroConeT(len(eq)), clarabel.NonnegativeConeT(n_nonneg)]
    if mu is not None:  # eq. (14) exactly: s = (mu f_z, f_x, f_y) in SOC
        for i in range(len(mu)):
            S = np.zeros((3, nx))
            S[0, 6 * i + 2], S[1, 6 * i], S[2, 6 * i + 1] = mu[i], 1.0, 1.0
            blocks.append(-S / D)
            b.append(S @ (z_d / D))
            cones.append(clarabel.SecondOrderConeT(3))
    P = sp.identity(nx, format="csc")
    solver = clarabel.DefaultSolver(
        P, np.zeros(nx), sp.csc_matrix(np.vstack(blocks)), np.concatenate(b), cones, settings
    )
    sol = solver.solve()
    ok = sol.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
    return (np.asarray(sol.x) if ok else None), f"Clarabel {sol.status}"
