"""Paper-style figures (Fig. 3–7): the reference on top, the evaluated errors below, the variants
overlaid with the paper's legend names."""

from __future__ import annotations

import io
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from hwbc_cli.control.variants import legend_order  # noqa: E402
from hwbc_cli.experiment.quantities import PER_RUN  # noqa: E402
from hwbc_cli.experiment.references import primary_signal  # noqa: E402
from hwbc_cli.experiment.scenario import Scenario  # noqa: E402

MARKERS = 12  # markers per line: enough to tell the lines apart in grey, few enough not to hide them
YLABELS = {
    "hand_r_pos_err": "Euclidean error of the\nright hand position [m]",
    "hand_r_rot_err": "Orientation error of\nthe right hand [rad]",
    "hand_l_pos_err": "Euclidean error of the\nleft hand position [m]",
    "hand_l_rot_err": "Orientation error of\nthe left hand [rad]",
    "com_pos_err": "Euclidean error of the\nCoM position [m]",
    "com_rot_err": "Orientation error of\nthe CoM frame [rad]",
    "cop_excursion": "CoP excursion\n(1 = sole edge) [1]",
}


def scenario_figure(
    scenario: Scenario, series: dict[str, tuple[pd.DataFrame, dict[str, Any]]]
) -> dict[str, bytes]:
    """The figure as {"png": bytes, "pdf": bytes}. series: variant → (timeseries, run.json).
    Variants are drawn in the paper's legend order, each in its registry style (control/variants.py)."""
    label, _ = primary_signal(scenario)
    panels = [q for q in scenario.evaluate if q not in PER_RUN]  # per-run numbers are no curves
    forces = [c.role for c in scenario.contacts]  # support contacts: normal force, commanded and measured
    n = 1 + len(panels) + len(forces)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(6.4, 1.9 * n + 0.6))
    first = next(iter(series.values()))[0]
    first = first[first["t"] >= 0]
    axes[0].plot(first["t"], first["reference"], color="k")
    axes[0].set_ylabel(label.replace(" [", "\n["))
    for variant in legend_order(list(series)):
        df, info = series[variant.name]
        df = df[df["t"] >= 0]
        name = variant.label + ("" if info["status"] == "ok" else f" ({info['status']})")
        # markers evenly in time, MARKERS per line, shifted per variant so that they never sit on each other
        n = max(1, len(df) // MARKERS)
        every = (variant.legend_rank * n // 3, n)
        for ax, q in zip(axes[1 : 1 + len(panels)], panels, strict=True):
            ax.plot(df["t"], df[q], color=variant.color, linestyle=variant.linestyle, marker=variant.marker,
                    markevery=every, markersize=4.5, markerfacecolor="white", lw=1.3, label=name)  # fmt: skip
    for ax, q in zip(axes[1 : 1 + len(panels)], panels, strict=True):
        ax.set_ylabel(YLABELS[q])
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    for ax, role in zip(axes[1 + len(panels) :], forces, strict=True):  # measured: thin dotted, same colour
        for variant in legend_order(list(series)):
            df = series[variant.name][0]
            df = df[df["t"] >= 0]
            ax.plot(df["t"], df[f"F_cmd_{role}_fz"], color=variant.color, linestyle=variant.linestyle, lw=1.3)
            ax.plot(df["t"], df[f"F_meas_{role}_fz"], color=variant.color, linestyle=":", lw=0.9)
        ax.set_ylabel(f"Normal force at {role}\n[N] (dotted: measured)")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axes[0].grid(alpha=0.3)
    for push in scenario.pushes:  # the push interval, shaded behind every panel
        for ax in axes:
            ax.axvspan(push.start, push.end, color="0.85", zorder=0, lw=0)
    # above the top panel, outside every axes: a legend inside covered data in 3 of the 5 figures
    handles, labels = axes[1].get_legend_handles_labels()
    axes[0].legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.02), ncol=len(labels),
                   fontsize=8, frameon=False, handlelength=3.2, columnspacing=1.2)  # fmt: skip
    axes[-1].set_xlabel("Time [s]")
    axes[-1].set_xlim(0, scenario.duration)
    fig.suptitle(f"{scenario.name}: {scenario.paper}", fontsize=10)
    fig.tight_layout()
    out = {}
    for ext in ("png", "pdf"):
        buf = io.BytesIO()
        fig.savefig(
            buf, format=ext, dpi=130, metadata={"CreationDate": None} if ext == "pdf" else {"Software": None}
        )
        out[ext] = buf.getvalue()
    plt.close(fig)
    return out
