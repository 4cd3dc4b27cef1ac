"""The evaluated quantities (DESIGN.md §10): their names, units and the error measures behind them.

Names are by role (model/spec.ROLES), never by a robot's frame names, so every robot's results read
alike. Errors follow DESIGN.md §4: position error is the Euclidean distance, orientation error the
angle ‖log₃(R_dᵀ R)‖ ∈ [0, π].
"""

from __future__ import annotations

import math

import numpy as np

from hwbc_cli.model.spec import ROLES

QUANTITIES: dict[str, str] = {
    f"{who}_{what}": unit for who in (*ROLES, "com") for what, unit in (("pos_err", "m"), ("rot_err", "rad"))
}


def position_error(x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
    """‖x − x_d‖ over the last axis. x, x_d: (..., 3) → (...)."""
    return np.linalg.norm(np.asarray(x, dtype=float) - np.asarray(x_d, dtype=float), axis=-1)


def rotation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Angle ‖log₃(R_dᵀ R)‖ ∈ [0, π]. R, R_d: (..., 3, 3) → (...).

    θ = atan2(sin θ, cos θ) with sin θ = ‖vee(E − Eᵀ)‖/2 and cos θ = (tr E − 1)/2, E = R_dᵀ R: accurate to
    round-off over the whole range, where arccos alone loses half the digits near 0 and arcsin near π.
    """
    R = np.asarray(R, dtype=float)
    R_d = np.asarray(R_d, dtype=float)
    E = np.einsum("...ji,...jk->...ik", R_d, R)
    vee = np.stack(
        [E[..., 2, 1] - E[..., 1, 2], E[..., 0, 2] - E[..., 2, 0], E[..., 1, 0] - E[..., 0, 1]], axis=-1
    )
    sin = 0.5 * np.linalg.norm(vee, axis=-1)
    cos = 0.5 * (np.trace(E, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin, cos)


def rotation_angle(R: np.ndarray, R_d: np.ndarray) -> float:
    """rotation_error of one pair of 3×3 matrices, in plain floats (the run loop's per-row cost)."""
    E = R_d.T @ R
    sx, sy, sz = E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]
    return math.atan2(0.5 * math.sqrt(sx * sx + sy * sy + sz * sz), 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0))
