"""A sweep folder: the per-point records, and DIR/sweep.parquet rebuilt from them.

    DIR/sweep.json                              the sweep (its file's text, axes, mode), the base
                                                scenarios' claims, the code revision of the last run
    DIR/points/<point_id>/<variant>/run.json    the run's run.json (results/store.py) plus `sweep`:
                                                point id, axis values, overrides, worker, elapsed time
    DIR/points/<point_id>/<variant>/summary.csv the run's summary rows (the summary.csv format)
    DIR/points/<point_id>/<variant>/timeseries.csv   only with `timeseries: true`
    DIR/sweep.parquet                           one row per point × variant × quantity × statistic

Only the client writes here, each file atomically, run.json last: a point × variant is finished
when its run.json holds a final status (ok, fell, error) and its summary.csv is there, so a sweep
stopped at any moment (Ctrl-C, SIGKILL, a worker lost) resumes by running the others. The parquet is
a view: rebuilt from the records of the sweep's current points (records of other code revisions or
of points the sweep file no longer has stay on disk, left out).

Axis columns of the parquet: a numeric axis is one float64 column named as the axis; an axis whose
values are all vectors of one length k is k float64 columns `<name>[0]` .. `<name>[k-1]`; any other
axis (strings, mixed shapes) one string column holding the value as JSON. `overrides` holds every
override of the point as JSON, so the exact values are always there. `status` is the run's (ok,
fell, error), or `lost` for a task the cluster lost (the scheduler or a worker went away: run.json
says `error` with `sweep.retry` and the reason; no values); a rerun of the sweep runs those again.
"""

from __future__ import annotations

import io
import json
import logging
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from hwbc_cli.results import confine
from hwbc_cli.results.store import write_atomic

log = logging.getLogger(__name__)
FINAL = ("ok", "fell", "error")  # a run that ended `interrupted` (or never ended) is run again
STATISTICS = ("peak", "rms", "steady_state")
PARQUET = "sweep.parquet"
COLUMNS = ("sweep", "point_id", "scenario", "robot", "variant", "bisect_group")  # then the axes, then:
VALUE_COLUMNS = ("quantity", "unit", "statistic", "value", "status", "reason", "joint_limits", "at_joint_limit",
                 "wall_time_s", "t_end", "worker", "git_revision", "overrides")  # fmt: skip


def task_dir(out: Path, point_id: str, variant: str) -> Path:
    return out / "points" / point_id / variant


def check_links(out: Path) -> None:
    """LinkRefused if DIR/points, a point's folder or a variant's folder in it is a symbolic link or a
    file: checked before a sweep writes anything there (results/confine.py)."""
    points = out / "points"
    confine.check(out, points)
    if not points.is_dir():
        return
    for point in sorted(points.iterdir()):
        confine.check(out, point)
        for variant in sorted(point.iterdir()):
            if variant.is_symlink():
                confine.check(out, variant)


def write_record(
    out: Path, point_id: str, variant: str, result: dict[str, Any], sweep: dict[str, Any]
) -> dict:
    """A worker's result as the point's files; run.json (with the `sweep` block) last. Returns run.json."""
    folder = task_dir(out, point_id, variant)
    if result.get("timeseries") is not None:
        write_atomic(folder / "timeseries.csv", result["timeseries"], out)
    write_atomic(folder / "summary.csv", result["summary_csv"], out)
    info = json.loads(result["run_json"])
    info["sweep"] = {
        **sweep,
        "worker": result.get("worker", ""),
        "elapsed_s": round(result.get("elapsed_s", 0), 3),
    }
    write_atomic(folder / "run.json", json.dumps(info, indent=2) + "\n", out)
    return info


def read_record(out: Path, point_id: str, variant: str) -> dict[str, Any] | None:
    """run.json of a finished point × variant, or None (missing, unreadable, not final, no summary)."""
    folder = task_dir(out, point_id, variant)
    try:
        confine.check(out, folder)  # a record behind a link is never read (nor reused)
        info = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError, confine.LinkRefused):
        return None
    if (
        not isinstance(info, dict)
        or info.get("status") not in FINAL
        or not (folder / "summary.csv").is_file()
    ):
        return None
    return info


def status(info: dict[str, Any]) -> str:
    """A record's status in the parquet: `lost` for a task the cluster lost (recorded `error` with
    `retry`: no result, the next run does it), else run.json's (ok, fell, error)."""
    return "lost" if info.get("sweep", {}).get("retry") else str(info.get("status", ""))


def axis_columns(axes: list[dict[str, Any]], values: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The axis columns of each row (see the module docstring for the rule)."""
    out: list[dict[str, Any]] = [{} for _ in values]
    for a in axes:
        name = a["name"]
        col = [v.get(name) for v in values]
        present = [x for x in col if x is not None]
        if all(_num(x) for x in present):
            for row, x in zip(out, col, strict=True):
                row[name] = float(x) if x is not None else float("nan")
            continue
        lengths = {len(x) if isinstance(x, list) and all(_num(y) for y in x) else -1 for x in present}
        if len(lengths) == 1 and (k := lengths.pop()) > 0:
            for row, x in zip(out, col, strict=True):
                for i in range(k):
                    row[f"{name}[{i}]"] = float(x[i]) if x is not None else float("nan")
            continue
        for row, x in zip(out, col, strict=True):
            row[name] = json.dumps(x) if x is not None else None
    return out


def _num(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def table(
    out: Path, sweep_name: str, axes: list[dict[str, Any]], keys: Iterable[tuple[str, str]]
) -> pd.DataFrame:
    """The long table of the finished records among keys ((point_id, variant)), sorted so that the
    same results give the same table whatever order they finished in."""
    infos, frames = [], []
    for pid, variant in dict.fromkeys(keys):
        info = read_record(out, pid, variant)
        if info is None:
            continue
        summary = pd.read_csv(task_dir(out, pid, variant) / "summary.csv", dtype={"joint_limits": str})
        infos.append(info)
        frames.append(summary)
    if not infos:
        return pd.DataFrame(columns=[*COLUMNS, *VALUE_COLUMNS])
    axcols = axis_columns(axes, [i["sweep"].get("values", {}) for i in infos])
    rows = []
    for info, summary, ax in zip(infos, frames, axcols, strict=True):
        sw = info["sweep"]
        key = {"sweep": sweep_name, "point_id": sw["point_id"], "scenario": sw["base"], "robot": info.get("robot", ""),
                "variant": info.get("variant", ""), "bisect_group": sw.get("group", ""), **ax}  # fmt: skip
        limits = "+".join(info.get("joint_limits", {}).get("touched", {}))
        tail = {"status": status(info), "reason": info.get("reason", ""), "joint_limits": limits,
                "at_joint_limit": bool(limits), "wall_time_s": float(info.get("wall_time_s", float("nan"))),
                "t_end": float(info["t_end"]) if info.get("t_end") is not None else float("nan"),
                "worker": sw.get("worker", ""), "git_revision": info.get("git_revision", ""),
                "overrides": json.dumps(sw.get("overrides", {}), sort_keys=True)}  # fmt: skip
        for _, r in summary.iterrows():
            for stat in STATISTICS:
                rows.append({**key, "quantity": r["quantity"], "unit": r["unit"], "statistic": stat,
                             "value": float(r[stat]), **tail})  # fmt: skip
    df = pd.DataFrame(rows)
    order = ["scenario", "robot", *[c for c in df.columns if c not in (*COLUMNS, *VALUE_COLUMNS)], "variant",
             "quantity", "statistic"]  # fmt: skip
    df = df.sort_values(order, kind="stable").reset_index(drop=True)
    cols = [*COLUMNS, *[c for c in df.columns if c not in (*COLUMNS, *VALUE_COLUMNS)], *VALUE_COLUMNS]
    return df[cols]


def write_parquet(out: Path, df: pd.DataFrame) -> Path:
    buf = io.BytesIO()
    df.to_parquet(buf, index=False, engine="pyarrow")
    write_atomic(out / PARQUET, buf.getvalue(), out)
    return out / PARQUET


def read_meta(out: Path) -> dict[str, Any]:
    from hwbc_cli.errors import HwbcError

    try:
        meta = json.loads((out / "sweep.json").read_text())
    except FileNotFoundError:
        raise HwbcError(
            f"{out}: not a sweep folder (no sweep.json; `hwbc sweep FILE --out {out}` makes one)"
        ) from None
    except (OSError, ValueError) as exc:
        raise HwbcError(f"{out / 'sweep.json'}: unreadable ({exc})") from None
    return meta
