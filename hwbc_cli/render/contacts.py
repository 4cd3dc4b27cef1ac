"""The contact view of a run (contacts.png): per contact (sole), the measured and the commanded centre
of pressure inside the sole's rectangle, the CoP over time, and the normal force.

Both wrenches are in the time series, in the contact frame at its origin (experiment/loop.columns):
F_cmd_<contact>_* is F_bal from the QP (what the controller asked the ground for), F_meas_<contact>_*
the plant's contact force (plant.Plant.contact_wrenches). The CoP of a wrench (f; m) in that frame is
p_x = −m_y / f_z, p_y = m_x / f_z (DESIGN.md §8: the QP's CoP constraint); where f_z is below
`MIN_FZ` (a lifted foot) it is undefined and not drawn. The sole rectangles are the robot's
contacts (robot.yaml `contacts`), the same numbers the QP constrains the commanded CoP to.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from hwbc_cli.errors import HwbcError  # noqa: E402
from hwbc_cli.model.contacts import Contact, ContactSet  # noqa: E402
from hwbc_cli.render.replay import Run  # noqa: E402

MIN_FZ = 1.0  # N: below this a contact carries nothing and its CoP is undefined
KINDS = {"meas": "measured", "cmd": "commanded"}
# Okabe-Ito blue and orange, solid and dashed: distinct in colour, for colour-blind readers and in grey
STYLE: dict[str, dict[str, Any]] = {
    "meas": {"color": "#0072B2", "linestyle": "-"},
    "cmd": {"color": "#E69F00", "linestyle": "--"},
}


def cop(series: pd.DataFrame, contact: str, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p_x, p_y, f_z) of the commanded (kind 'cmd') or measured ('meas') wrench on a contact, in
    its frame [m, N]; p is NaN where f_z < MIN_FZ."""
    cols = [f"F_{kind}_{contact}_{w}" for w in ("fz", "mx", "my")]
    if missing := [c for c in cols if c not in series]:
        raise HwbcError(f"the time series has no {', '.join(missing)} (no contact '{contact}' logged)")
    fz, mx, my = (series[c].to_numpy(dtype=float) for c in cols)
    with np.errstate(divide="ignore", invalid="ignore"):
        loaded = fz >= MIN_FZ
        px = np.where(loaded, -my / fz, np.nan)
        py = np.where(loaded, mx / fz, np.nan)
    return px, py, fz


def contact_figure(run: Run, contacts: ContactSet) -> bytes:
    """contacts.png of a run: a column per contact; the sole seen from above (x forward up, the
    robot's left on the left) with both CoP paths, then the CoP coordinates and f_z over time."""
    s = run.series
    if run.t_end >= 0.0:
        s = s[s["t"] >= 0.0]  # the scenario's clock, as the paper-style figures show it
    t = s["t"].to_numpy(dtype=float)
    n = len(contacts)
    fig, axes = plt.subplots(3, n, figsize=(3.4 * n, 8.4), squeeze=False,
                             gridspec_kw={"height_ratios": [1.5, 1, 1]})  # fmt: skip
    for j, c in enumerate(contacts):
        _sole(axes[0, j], s, c)
        for kind, name in KINDS.items():
            px, py, fz = cop(s, c.name, kind)
            axes[1, j].plot(t, px, **STYLE[kind], lw=1.2, label=f"$p_x$ {name}")
            axes[1, j].plot(t, py, **STYLE[kind], lw=1.2, alpha=0.55, marker="o", markevery=_every(t),
                            markersize=3, label=f"$p_y$ {name}")  # fmt: skip
            axes[2, j].plot(t, fz, **STYLE[kind], lw=1.2, label=name)
        for y in (*c.x, *c.y):
            axes[1, j].axhline(y, color="0.5", lw=0.6, linestyle=":")
        axes[2, j].axhline(c.f_min, color="0.5", lw=0.8, linestyle=":", label="$f_{min}$")
        axes[1, j].set_ylabel("CoP in the sole frame [m]")
        axes[2, j].set_ylabel("normal force $f_z$ [N]")
        axes[2, j].set_xlabel("Time [s]")
        axes[2, j].set_ylim(bottom=0)
        for ax in axes[1:, j]:
            ax.grid(alpha=0.3)
            ax.set_xlim(t[0], t[-1] if len(t) > 1 else t[0] + 1.0)
    axes[1, 0].legend(fontsize=7, ncol=2, loc="lower left", bbox_to_anchor=(0, 1.0), frameon=False)
    axes[2, 0].legend(fontsize=7, ncol=3, loc="lower left", bbox_to_anchor=(0, 1.0), frameon=False)
    status = "" if run.status == "ok" else f" ({run.status})"
    fig.suptitle(f"{run.scenario} / {run.label}{status}: centre of pressure and normal force", fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _sole(ax: plt.Axes, s: pd.DataFrame, c: Contact) -> None:
    """The sole rectangle seen from above: the frame's y horizontal (reversed: +y, the robot's left,
    on the left), x forward up; both CoP paths, the position at the start (circle) and the end (cross)."""
    (x0, x1), (y0, y1) = c.x, c.y
    ax.add_patch(Rectangle((y0, x0), y1 - y0, x1 - x0, fill=False, edgecolor="k", lw=1.2))
    ax.plot([0], [0], marker="+", color="k", markersize=10, linestyle="none", label="sole origin")
    for kind, name in KINDS.items():
        px, py, _ = cop(s, c.name, kind)
        ax.plot(py, px, **STYLE[kind], lw=1.0, label=f"CoP {name}")
        ok = np.flatnonzero(np.isfinite(px))
        if len(ok):
            colour = STYLE[kind]["color"]
            ax.plot(py[ok[0]], px[ok[0]], "o", color=colour, mfc="none", markersize=7)
            ax.plot(py[ok[-1]], px[ok[-1]], "x", color=colour, markersize=7)
    margin = 0.2 * max(x1 - x0, y1 - y0)
    ax.set_xlim(y1 + margin, y0 - margin)
    ax.set_ylim(x0 - margin, x1 + margin)
    ax.set_aspect("equal")
    ax.set_title(c.name, fontsize=9)
    ax.set_xlabel("y [m] (left ←)")
    ax.set_ylabel("x [m] (forward)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0, 1.06), frameon=False, ncol=1)


def _every(t: np.ndarray) -> int:
    """Markers on about 12 points of a line: enough to tell lines apart, not so many they hide it."""
    return max(1, len(t) // 12)


def write_contacts(run: Run, contacts: ContactSet, out: Path | None = None) -> Path:
    """contacts.png of the run (default: in its folder), written atomically."""
    from hwbc_cli.results.store import write_atomic

    path = out or run.folder / "contacts.png"
    write_atomic(path, contact_figure(run, contacts))
    return path
