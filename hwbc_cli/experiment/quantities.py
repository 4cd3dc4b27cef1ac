"""The evaluated quantities (DESIGN.md §10): their names, units and the error measures behind them.

Names are by role (model/spec.ROLES), never by a robot's frame names, so every robot's results read
alike. Errors follow DESIGN.md §4: position error is the Euclidean distance, orientation error the
angle ‖log₃(R_dᵀ R)‖ ∈ [0, π].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hwbc_cli.model.spec import ROLES

QUANTITIES: dict[str, str] = {
    f"{who}_{what}": unit for who in (*ROLES, "com") for what, unit in (("pos_err", "m"), ("rot_err", "rad"))
}
# Disturbance quantities (pushes, README "Pushes"): computed only when a scenario's `evaluate` lists
# them, so the paper scenarios' summaries and time series stay as they were.
# cop_excursion [1]: per logged row, how close the measured CoP came to its sole's edge (`cop_excursion`);
# a time series like the errors (the run loop logs it when evaluated), so peak, rms and steady_state apply.
# com_recovery_time [s]: one number per run (`recovery_time`), in summary.csv's peak column (rms and
# steady_state empty); inf if the CoM never settles back into RECOVERY_BAND.
QUANTITIES.update({"cop_excursion": "1", "com_recovery_time": "s"})
PER_RUN = frozenset({"com_recovery_time"})  # one number per run, not a time series
NEEDS_PUSH = ("com_recovery_time",)  # measured from the end of the last push
RECOVERY_BAND = 0.005  # m: the CoM position error counts as recovered within 5 mm
COP_MIN_FZ = 10.0  # N: a contact pressing less carries nothing; its CoP is noise and left out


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


_EPS = float(np.finfo(float).eps)
_PREC = _EPS ** (1.0 / 3.0)  # pinocchio's TaylorSeriesExpansion<double>::precision<2>()


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def log3_into(out, o, R):  # pragma: no cover (compiled)
    """out[o : o + 3] = log₃(R), the rotation vector, as pinocchio 4's log3 (spatial/log.hxx) forms
    it: R renormalized (Gram-Schmidt on its first two columns), θ = acos((tr − 1)/2) with its series
    near 0, vee(R − Rᵀ)/2 scaled by θ / sin θ; near π (cos θ < −1 + prec) the axis from the largest
    diagonal entry. Equal to pin.log3 to round-off (tests/experiment/test_quantities.py)."""
    a0, a1, a2 = R[0, 0], R[1, 0], R[2, 0]
    b0, b1, b2 = R[0, 1], R[1, 1], R[2, 1]
    na, nb = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2), math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    a0, a1, a2, b0, b1, b2 = a0 / na, a1 / na, a2 / na, b0 / nb, b1 / nb, b2 / nb
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0  # col 2 = col 0 × col 1
    a0, a1, a2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0  # col 0 = col 1 × col 2
    # Rn[i, j]: column j = (a, b, c)
    tr = a0 + b1 + c2
    cos_value = (tr - 1.0) / 2.0
    if cos_value < -1.0 + _PREC:  # θ near π: the axis from the largest of 2 Rn_ii − tr + 1
        v0, v1, v2 = 2.0 * a0 - tr + 1.0, 2.0 * b1 - tr + 1.0, 2.0 * c2 - tr + 1.0
        i0 = (0 if v0 >= v2 else 2) if v0 >= v1 else (1 if v1 >= v2 else 2)
        val = v0 if i0 == 0 else (v1 if i0 == 1 else v2)
        Rn = ((a0, b0, c0), (a1, b1, c1), (a2, b2, c2))
        i1, i2 = (i0 + 1) % 3, (i0 + 2) % 3
        sgn = 1.0 if Rn[i2][i1] >= Rn[i1][i2] else -1.0
        sq = math.sqrt(val + _EPS + _EPS * _EPS) * sgn
        ax = np.empty(3)
        ax[i0] = sq / 2.0
        ax[i1] = 1.0 / (2.0 * sq) * (Rn[i1][i0] + Rn[i0][i1])
        ax[i2] = 1.0 / (2.0 * sq) * (Rn[i2][i0] + Rn[i0][i2])
        w = 1.0 / (2.0 * sq) * (Rn[i2][i1] - Rn[i1][i2])
        norm = math.sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2])
        theta = 2.0 * math.atan2(norm, w)
        for k in range(3):
            out[o + k] = theta * (ax[k] / norm)
        return
    s0, s1, s2 = 0.5 * (b2 - c1), 0.5 * (c0 - a2), 0.5 * (a1 - b0)
    if tr <= 3.0 - _PREC:
        theta = (
            math.acos(cos_value)
            if tr >= -1.0 + _PREC
            else math.pi - math.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
        )
    else:
        theta = math.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
    if theta >= _PREC:
        t = theta / math.sin(theta)
    else:
        n2 = s0 * s0 + s1 * s1 + s2 * s2
        t = 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
    out[o], out[o + 1], out[o + 2] = t * s0, t * s1, t * s2


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def pose_columns(row, o, e, p_d, R_d, p, R):  # pragma: no cover (compiled)
    """One role's part of a logged row: row[o : o + 12] = p_d, log₃(R_d), p, log₃(R), and
    row[e], row[e + 1] = the position error ‖p − p_d‖ and the orientation error ‖log₃(R_dᵀ R)‖
    (rotation_angle)."""
    for k in range(3):
        row[o + k] = p_d[k]
        row[o + 6 + k] = p[k]
    log3_into(row, o + 3, R_d)
    log3_into(row, o + 9, R)
    dx, dy, dz = p[0] - p_d[0], p[1] - p_d[1], p[2] - p_d[2]
    row[e] = math.sqrt(dx * dx + dy * dy + dz * dz)
    row[e + 1] = rotation_angle(R, R_d)


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def rotation_angle(R, R_d):  # pragma: no cover (compiled)
    """rotation_error of one pair of 3×3 matrices, compiled (the run loop's per-row cost), with
    E = R_dᵀ R summed in index order: the same bits on every machine."""
    E = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            E[i, j] = R_d[0, i] * R[0, j] + R_d[1, i] * R[1, j] + R_d[2, i] * R[2, j]
    sx, sy, sz = E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]
    return math.atan2(0.5 * math.sqrt(sx * sx + sy * sy + sz * sz), 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0))


def cop_excursion(
    wrenches: np.ndarray, x: tuple[np.ndarray, np.ndarray], y: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    """How close each contact's CoP is to its rectangle's edge, the worst contact: 0 at the centre,
    1 on the edge, > 1 outside (the contact is tipping). NaN where no contact presses COP_MIN_FZ.

    wrenches: (..., 6ψ) measured contact wrenches, (force; moment about the frame origin) in each
    contact frame (the time series' F_meas_<contact>_*); x, y: the rectangles' (min, max) arrays, (ψ,)
    each (model/contacts.ContactSet.array). The CoP p of a force f on the plane z = 0 has m = p × f,
    so p = (−m_y, m_x) / f_z; its normalised distance is the larger of |p − c| / h over x and y (c the
    centre, h the half-length): the L∞ norm that reaches 1 exactly on the rectangle's boundary."""
    w = np.asarray(wrenches, dtype=float)
    w = w.reshape(*w.shape[:-1], -1, 6)
    fz, mx, my = w[..., 2], w[..., 3], w[..., 4]
    loaded = fz >= COP_MIN_FZ
    safe = np.where(loaded, fz, 1.0)
    (x0, x1), (y0, y1) = (np.asarray(a, dtype=float) for a in x), (np.asarray(a, dtype=float) for a in y)
    ex = np.abs(-my / safe - 0.5 * (x0 + x1)) / (0.5 * (x1 - x0))
    ey = np.abs(mx / safe - 0.5 * (y0 + y1)) / (0.5 * (y1 - y0))
    e = np.where(loaded, np.maximum(ex, ey), -np.inf)
    worst = e.max(axis=-1)
    return np.where(np.isfinite(worst), worst, np.nan)


def recovery_time(t: np.ndarray, err: np.ndarray, after: float, band: float = RECOVERY_BAND) -> float:
    """Seconds from `after` (a push's end) until err stays within `band` to the end of the series:
    0 if it never leaves the band after `after`, inf if it is outside at the last sample (it never
    settled, or the run ended, e.g. in a fall, before it did); NaN without samples after `after`.

    The answer is the time of the first sample after the last one outside the band (so it is a
    multiple of the sampling interval, 5 ms in the time series), less `after`."""
    t, err = np.asarray(t, dtype=float), np.asarray(err, dtype=float)
    keep = t >= after - 1e-9
    t, err = t[keep], err[keep]
    if t.size == 0:
        return math.nan
    outside = np.flatnonzero(~(err <= band))  # NaN counts as outside
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last == t.size - 1:
        return math.inf
    return float(t[last + 1] - after)
