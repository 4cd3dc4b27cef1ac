"""How robust are the claims: each claim of a base scenario judged per point, on that point's summary
rows (results/claims.py evaluate_all, the judgement `hwbc compare` makes), then summed up.

    DIR/claims.csv     one row per point × claim: the axis values, ratio, bounds, verdict, margin
    DIR/report.md      per claim: the fraction of points where it holds, the worst point, the boundary
    DIR/figures/*.png  per claim: one swept axis: the statistic per variant and the ratio against it
                       (bounds shaded); two: a heatmap of the ratio, the cells where it holds hatched;
                       more, or random sampling: the ratio against each axis. Bisect: the largest
                       value that stays ok, per variant and bracket.

The margin of a verdict is how far the ratio is inside its bounds, in decades: min(log10(ratio /
low), log10(high / ratio)); negative when it does not hold. The worst point is the one of least
margin among those judged (a point whose run fell or touched a joint limit is `invalid`, counted
apart: a fallen run says nothing about accuracy). The boundary of a grid: the pairs of neighbouring
points (one step apart along one axis) where the verdict flips.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hwbc_cli.errors import HwbcError
from hwbc_cli.experiment.scenario import Claim
from hwbc_cli.results.claims import evaluate_all
from hwbc_cli.results.store import write_atomic
from hwbc_cli.sweep import records

MAX_BOUNDARY = 6  # boundary pairs named per claim in report.md
LOST = "lost"  # the parquet status of a task the cluster lost (records.status): no result


def axis_columns(df: pd.DataFrame) -> list[str]:
    """The parquet's axis columns (everything that is not a fixed column)."""
    return [c for c in df.columns if c not in (*records.COLUMNS, *records.VALUE_COLUMNS)]


def varying(df: pd.DataFrame) -> list[str]:
    """Numeric axis columns that take more than one value (a vector's constant components are not axes)."""
    return [c for c in axis_columns(df) if pd.api.types.is_numeric_dtype(df[c]) and df[c].nunique() > 1]


def margin(ratio: float, low: float, high: float) -> float:
    if not math.isfinite(ratio) or ratio <= 0:
        return -math.inf if ratio != 0 or low > 0 else math.inf
    lo = math.log10(ratio / low) if low > 0 else math.inf
    return min(lo, math.log10(high / ratio) if high > 0 else -math.inf)


def claim_table(df: pd.DataFrame, claims: dict[str, list[dict[str, Any]]]) -> pd.DataFrame:
    """One row per point × claim of its base scenario; a run the cluster lost (status `lost`) is not
    there to judge (`not run`), unlike a run that failed (`invalid`)."""
    axes = axis_columns(df)
    df = df[df["status"] != LOST]
    rows = []
    for (scenario, robot, pid), g in df.groupby(["scenario", "robot", "point_id"], sort=False):
        cs = tuple(Claim.from_dict(c) for c in claims.get(str(scenario), []))
        if not cs:
            continue
        stats = g.pivot(index=["variant", "quantity"], columns="statistic", values="value").reset_index()
        per_run = g.drop_duplicates("variant").set_index("variant")
        stats["scenario"] = scenario
        stats["status"] = stats["variant"].map(per_run["status"])
        stats["joint_limits"] = stats["variant"].map(per_run["joint_limits"]).fillna("")
        first = g.iloc[0]
        for i, vd in enumerate(evaluate_all(stats, {str(scenario): cs})):
            rows.append({"scenario": scenario, "robot": robot, "point_id": pid, "bisect_group": first["bisect_group"],
                         **{a: first[a] for a in axes}, "claim": i, "text": vd.claim.text,
                         "quantity": vd.claim.quantity, "statistic": vd.claim.statistic, "ratio": vd.ratio,
                         "low": vd.claim.low, "high": vd.claim.high, "verdict": vd.label, "held": vd.held,
                         "margin": margin(vd.ratio, vd.claim.low, vd.claim.high) if vd.held is not None
                         else math.nan})  # fmt: skip
    return pd.DataFrame(rows)


def boundary(ct: pd.DataFrame, axes: list[str]) -> list[str]:
    """Neighbouring grid points (one step along one axis, the others equal) whose verdicts differ."""
    judged = ct[ct["held"].notna()]
    if judged.empty or not axes:
        return []
    levels = {a: sorted(judged[a].unique()) for a in axes}
    held = {tuple(r[a] for a in axes): bool(r["held"]) for _, r in judged.iterrows()}
    out = []
    for key, h in held.items():
        for i, a in enumerate(axes):
            j = levels[a].index(key[i])
            if j + 1 >= len(levels[a]):
                continue
            nxt = (*key[:i], levels[a][j + 1], *key[i + 1 :])
            if nxt in held and held[nxt] != h:
                others = ", ".join(f"{b}={_g(key[k])}" for k, b in enumerate(axes) if b != a)
                side = "held below, not above" if h else "not held below, held above"
                out.append(
                    f"{a} between {_g(key[i])} and {_g(levels[a][j + 1])} ({side}{'; ' + others if others else ''})"
                )
    return out


def _g(x: Any) -> str:
    return f"{x:g}" if isinstance(x, int | float | np.floating) else str(x)


def summarize_claims(ct: pd.DataFrame, axes: list[str], random: bool) -> list[dict[str, Any]]:
    out = []
    for (scenario, robot, i), g in ct.groupby(["scenario", "robot", "claim"], sort=False):
        judged = g[g["held"].notna()]
        held = judged[judged["held"].astype(bool)]
        worst = judged.loc[judged["margin"].idxmin()] if not judged.empty else None
        if random:
            b = (
                [f"held for {a} in {_g(held[a].min())} .. {_g(held[a].max())}" for a in axes]
                if not held.empty
                else []
            )
        else:
            b = boundary(g, axes)
        out.append({"scenario": scenario, "robot": robot, "claim": int(i), "text": g["text"].iloc[0],
                    "quantity": g["quantity"].iloc[0], "statistic": g["statistic"].iloc[0],
                    "low": float(g["low"].iloc[0]), "high": float(g["high"].iloc[0]), "points": len(g),
                    "judged": len(judged), "held": len(held), "invalid": int(g["verdict"].str.startswith("invalid").sum()),
                    "fraction": len(held) / len(judged) if len(judged) else math.nan,
                    "worst": {a: worst[a] for a in axes} if worst is not None else {},
                    "worst_ratio": float(worst["ratio"]) if worst is not None else math.nan,
                    "ratio_range": (float(judged["ratio"].min()), float(judged["ratio"].max())) if len(judged) else None,
                    "boundary": b})  # fmt: skip
    return out


def _markdown(meta: dict[str, Any], df: pd.DataFrame, summary: list[dict[str, Any]], brackets: pd.DataFrame | None,
              figures: list[str]) -> str:  # fmt: skip
    sw = meta["sweep"]
    tasks = df.drop_duplicates(["point_id", "variant"])
    status = ", ".join(f"{n} {s}" for s, n in tasks["status"].value_counts().items() if s != LOST)
    if (lost := int((tasks["status"] == LOST).sum())) > 0:
        status += f"{', ' if status else ''}{lost} lost to the cluster (rerun to complete)"
    lines = [f"# Sweep `{sw['name']}`", "", sw.get("description", "").strip(), "",
             f"{tasks['point_id'].nunique()} points, {len(tasks)} runs ({status}); mode {sw['mode']}; axes: "
             + ", ".join(f"`{a['name']}` ({a['path']}{', scale' if a['scale'] else ''})" for a in sw["axes"])
             + f"; git {meta.get('git_revision', '?')}.", ""]  # fmt: skip
    if summary:
        lines += ["| scenario | robot | claim | bounds | held | worst point (ratio) | ratio range | boundary |",
                  "|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for s in summary:
            frac = f"{s['held']}/{s['judged']} ({s['fraction']:.0%})" if s["judged"] else "not judged"
            if s["invalid"]:
                frac += f", {s['invalid']} invalid"
            worst = (
                ", ".join(f"{k}={_g(v)}" for k, v in s["worst"].items()) + f" ({s['worst_ratio']:.3g})"
                if s["worst"]
                else ""
            )
            rr = f"{s['ratio_range'][0]:.3g} – {s['ratio_range'][1]:.3g}" if s["ratio_range"] else ""
            bd = "; ".join(s["boundary"][:MAX_BOUNDARY]) + (" …" if len(s["boundary"]) > MAX_BOUNDARY else "")
            lines.append(f"| {s['scenario']} | {s['robot']} | {s['text']} ({s['quantity']} {s['statistic']}) | "
                         f"{s['low']:g} – {s['high']:g} | {frac} | {worst} | {rr} | {bd or 'none: one verdict'} |")  # fmt: skip
    if brackets is not None and not brackets.empty:
        lines += ["", "Bisect: the largest value at which the run stays `ok`, per variant and bracket:", "",
                  "| scenario | robot | bracket | variant | largest ok | smallest failed | runs |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        for _, r in brackets.iterrows():
            lines.append(f"| {r['scenario']} | {r['robot']} | {r['group']} | {r['variant']} | {_g(r['largest_ok'])} | "
                         f"{_g(r['smallest_failed'])} | {r['runs']}{'' if r['complete'] else ' (incomplete)'} |")  # fmt: skip
    lines += ["", *[f"![{f}](figures/{f})" for f in figures], ""]
    return "\n".join(lines)


def write_report(out: Path) -> dict[str, Any]:
    """claims.csv, report.md and the figures of a sweep folder, from sweep.parquet and sweep.json."""
    meta = records.read_meta(out)
    path = out / records.PARQUET
    if not path.is_file():
        raise HwbcError(f"{out}: no {records.PARQUET} yet (run the sweep; an interrupted one writes it too)")
    df = records.read_parquet(out)
    axes = varying(df)
    ct = claim_table(df, meta.get("claims", {})) if not df.empty else pd.DataFrame()
    random = meta["sweep"].get("mode") == "random"
    summary = summarize_claims(ct, axes, random) if not ct.empty else []
    brackets = pd.read_csv(out / "bisect.csv") if (out / "bisect.csv").is_file() else None
    if not ct.empty:
        write_atomic(out / "claims.csv", ct.to_csv(index=False, float_format="%.9g"), out)
    figures = _figures(out, df, ct, summary, axes, random, brackets, meta)
    write_atomic(out / "report.md", _markdown(meta, df, summary, brackets, figures), out)
    return {"folder": str(out), "claims": summary, "figures": figures}


# -- figures ---------------------------------------------------------------------------------------------


def _figures(out: Path, df: pd.DataFrame, ct: pd.DataFrame, summary: list[dict[str, Any]], axes: list[str],
             random: bool, brackets: pd.DataFrame | None, meta: dict[str, Any]) -> list[str]:  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for s in summary:
        g = ct[(ct["scenario"] == s["scenario"]) & (ct["robot"] == s["robot"]) & (ct["claim"] == s["claim"])]
        if meta["sweep"]["mode"] == "bisect" or not axes:
            continue
        if len(axes) == 1 and not random:
            fig = _line(df, g, s, axes[0], plt)
        elif len(axes) == 2 and not random:
            fig = _heatmap(g, s, axes, plt)
        else:
            fig = _scatter(g, s, axes, plt)
        name = f"{s['scenario']}-{s['robot']}-claim{s['claim']}.png"
        _save(fig, out / "figures" / name, plt)
        names.append(name)
    if brackets is not None and not brackets.empty:
        _save(_bisect_bars(brackets, plt), out / "figures" / "bisect.png", plt)
        names.append("bisect.png")
    return names


def _save(fig: Any, path: Path, plt: Any) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, metadata={"Software": None})
    plt.close(fig)
    write_atomic(path, buf.getvalue(), path.parent.parent)  # DIR/figures/NAME: nothing below DIR followed


def _title(s: dict[str, Any]) -> str:
    return f"{s['scenario']} ({s['robot']}): {s['text']}\n{s['quantity']} {s['statistic']}, holds if {s['low']:g} ≤ ratio ≤ {s['high']:g}"


def _verdict_style(g: pd.DataFrame) -> list[str]:
    return ["#009E73" if h is True else "#D55E00" if h is False else "0.6" for h in g["held"]]


def _shade(ax: Any, s: dict[str, Any], horizontal: bool = True) -> None:
    lo, hi = max(s["low"], 1e-12), s["high"]
    ax.axhspan(lo, hi, color="#009E73", alpha=0.12, lw=0, label="claim holds")


def _line(df: pd.DataFrame, g: pd.DataFrame, s: dict[str, Any], axis: str, plt: Any) -> Any:
    from hwbc_cli.control.variants import legend_order

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.2))
    rows = df[(df["scenario"] == s["scenario"]) & (df["robot"] == s["robot"]) & (df["quantity"] == s["quantity"])
              & (df["statistic"] == s["statistic"])]  # fmt: skip
    for v in legend_order(list(rows["variant"].unique())):
        r = rows[rows["variant"] == v.name].sort_values(axis)
        top.plot(r[axis], r["value"], color=v.color, linestyle=v.linestyle, marker=v.marker, label=v.label,
                 markerfacecolor="white")  # fmt: skip
        bad = r[r["status"] != "ok"]
        top.scatter(bad[axis], bad["value"], marker="x", color="red", zorder=3)
    top.set_ylabel(f"{s['quantity']} {s['statistic']}")
    top.legend(fontsize=8, frameon=False)
    top.grid(alpha=0.3)
    g = g.sort_values(axis)
    bottom.plot(g[axis], g["ratio"], color="k", lw=1)
    bottom.scatter(g[axis], g["ratio"], c=_verdict_style(g), zorder=3)
    _shade(bottom, s)
    bottom.set_ylabel("claim ratio")
    bottom.set_xlabel(axis)
    bottom.grid(alpha=0.3)
    bottom.legend(fontsize=8, frameon=False)
    fig.suptitle(_title(s), fontsize=8)
    fig.tight_layout()
    return fig


def _heatmap(g: pd.DataFrame, s: dict[str, Any], axes: list[str], plt: Any) -> Any:
    from matplotlib.patches import Rectangle

    xa, ya = axes
    xs, ys = sorted(g[xa].unique()), sorted(g[ya].unique())
    grid = np.full((len(ys), len(xs)), np.nan)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for _, r in g.iterrows():
        grid[ys.index(r[ya]), xs.index(r[xa])] = r["ratio"] if math.isfinite(r["ratio"]) else np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        img = ax.imshow(np.log10(grid), origin="lower", cmap="viridis", aspect="auto")
    fig.colorbar(img, ax=ax, label="log10 claim ratio")
    for _, r in g.iterrows():
        i, j = ys.index(r[ya]), xs.index(r[xa])
        word = {True: "holds", False: "not held"}.get(r["held"], "invalid")
        ax.text(j, i, f"{r['ratio']:.3g}\n{word}", ha="center", va="center", fontsize=7,
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0, "pad": 1.5})  # fmt: skip
        if r["held"] is True:
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", edgecolor="white", lw=0))
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="black", lw=1.5))
    ax.set_xticks(range(len(xs)), [_g(x) for x in xs])
    ax.set_yticks(range(len(ys)), [_g(y) for y in ys])
    ax.set_xlabel(xa)
    ax.set_ylabel(ya)
    ax.set_title(_title(s) + "\nhatched and outlined: the claim holds", fontsize=8)
    fig.tight_layout()
    return fig


def _scatter(g: pd.DataFrame, s: dict[str, Any], axes: list[str], plt: Any) -> Any:
    fig, panels = plt.subplots(1, len(axes), sharey=True, figsize=(3.2 * len(axes) + 0.6, 3.6), squeeze=False)
    for ax, a in zip(panels[0], axes, strict=True):
        ax.scatter(g[a], g["ratio"], c=_verdict_style(g), zorder=3, s=18)
        _shade(ax, s)
        ax.set_xlabel(a)
        ax.grid(alpha=0.3)
    panels[0][0].set_ylabel("claim ratio (green: holds, red: not, grey: invalid)")
    fig.suptitle(_title(s), fontsize=8)
    fig.tight_layout()
    return fig


def _bisect_bars(b: pd.DataFrame, plt: Any) -> Any:
    from hwbc_cli.control.variants import get_variant

    groups = list(dict.fromkeys(b["group"]))
    variants = list(dict.fromkeys(b["variant"]))
    fig, ax = plt.subplots(figsize=(max(6.4, 1.2 * len(groups) * len(variants) / 2), 4))
    w = 0.8 / len(variants)
    for k, v in enumerate(variants):
        r = b[b["variant"] == v].set_index("group").reindex(groups)
        x = np.arange(len(groups)) + k * w
        lo = r["largest_ok"].to_numpy(dtype=float)
        hi = r["smallest_failed"].to_numpy(dtype=float)
        ax.bar(x, np.nan_to_num(lo), w, color=get_variant(v).color, label=get_variant(v).label)
        ax.errorbar(x, np.nan_to_num(lo), yerr=[np.zeros_like(lo), np.nan_to_num(hi - lo)], fmt="none", ecolor="k",
                    capsize=3)  # fmt: skip
    ax.set_xticks(np.arange(len(groups)) + 0.4 - w / 2, groups, fontsize=7, rotation=15)
    ax.set_ylabel(f"largest {b['axis'].iloc[0]} that stays ok")
    ax.legend(fontsize=8, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def load_report(out: Path) -> dict[str, Any]:
    """The report of a sweep folder, rebuilt (claims.csv, report.md, figures) from its parquet."""
    return json.loads(json.dumps(write_report(out), default=_plain))


def _plain(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    return str(x)
