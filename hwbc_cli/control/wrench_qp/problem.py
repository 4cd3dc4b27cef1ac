"""The wrench distribution problem, eq. (11)-(16): its data, its solution, its rows, and the one
scaling and feasibility check that every stage and the per-tick path share.

Decision variable F_bal in R^{6 psi}: per contact the wrench (f; m) the ground exerts on the robot,
in the contact frame at its origin. The generalized force is Xi F = G F_bal + sum_k r_k, with
G = J_bal^T (contact rotations folded in) and r_k = N_k J_k^T F_k the known task contributions.
Variables are scaled so the cost is |z - z_d|^2 (z = D x, D = sqrt of the weights) and every
constraint row is normalized to unit inf-norm: the raw QP mixes forces ~1e3 N with weights 1e-3.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hwbc_cli.control import kernels
from hwbc_cli.errors import QPError

ROWS_PER_CONTACT = {"pyramid": 9, "cone": 5}  # f_z >= f_min, [4 pyramid rows], 4 CoP rows
FEAS_TOL = 1e-6  # accepted violation of a normalized constraint row, relative to max(1, |z|_inf)


@dataclass(frozen=True, eq=False)
class WrenchProblem:
    """Data of eq. (11)-(16). Per-contact values (ContactSet.qp_constants) may be given as floats; they
    are broadcast to (psi,)."""

    G: np.ndarray  # (6+n, 6 psi) = J_bal^T
    r_tasks: dict[str, np.ndarray]  # name -> (6+n,) N_k J_k^T F_k
    g_u: np.ndarray  # (6,) m g0
    tau_max: np.ndarray  # (n,)
    F_des: np.ndarray  # (6 psi,) F_bal^d
    Q_diag: np.ndarray  # (6 psi,)
    mu: np.ndarray | float
    f_min: np.ndarray | float
    x_min: np.ndarray | float
    x_max: np.ndarray | float
    y_min: np.ndarray | float
    y_max: np.ndarray | float
    # maximum normal force [N] (eq. 13's upper side, not in the paper: inf for the soles; a support
    # contact's load cap while it is ramped in or out, experiment/transitions.py)
    f_max: np.ndarray | float = np.inf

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
        for name in ("mu", "f_min", "x_min", "x_max", "y_min", "y_max", "f_max"):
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
    mu_, f_min, x_min, x_max, y_min, y_max, f_max = (
        np.asarray(getattr(p, f)) for f in ("mu", "f_min", "x_min", "x_max", "y_min", "y_max", "f_max")
    )  # (psi,) each: WrenchProblem broadcasts them
    C = np.zeros((k * p.n_contacts, 6 * p.n_contacts))
    lb, ub = np.full(len(C), -np.inf), np.zeros(len(C))
    for i in range(p.n_contacts):
        r, c = k * i, 6 * i
        mu, fx, fy, fz, mx, my = mu_[i], c, c + 1, c + 2, c + 3, c + 4
        C[r, fz], lb[r], ub[r] = 1.0, f_min[i], f_max[i]  # (13), with an optional cap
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


def scale(
    A_raw: np.ndarray, lo: np.ndarray, hi: np.ndarray, D: np.ndarray, z_d: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """lo <= A_raw x <= hi in the scaled, shifted variable u = D x - z_d: (A, lb, ub) with every row
    of A at unit inf-norm (kernels.scale_rows, the one implementation, also used per tick)."""
    A_raw = np.ascontiguousarray(A_raw, dtype=float)
    A, lb, ub = np.empty_like(A_raw), np.empty(len(A_raw)), np.empty(len(A_raw))
    kernels.scale_rows(A_raw, np.asarray(lo, float), np.asarray(hi, float), D, z_d, A, lb, ub)
    return A, lb, ub


def feasible(
    A: np.ndarray, lb: np.ndarray, ub: np.ndarray, lbz: np.ndarray, ubz: np.ndarray,
    z: np.ndarray | None, z_d: np.ndarray,
) -> bool:  # fmt: skip
    """Whether a backend's scaled solution z passes our own check (kernels.feasible, FEAS_TOL)."""
    return z is not None and bool(kernels.feasible(A, lb, ub, lbz, ubz, np.asarray(z, float), z_d, FEAS_TOL))
