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
import math
import shutil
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
    confine.check(out, folder)  # nothing below is removed through a link
    for name in ("timeseries.csv", "summary.csv", "run.json"):  # a damaged record's folder where a file goes
        if (folder / name).is_dir() and not (folder / name).is_symlink():
            shutil.rmtree(folder / name)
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


def read_record(out: Path, point_id: str, variant: str, warn: bool = True) -> dict[str, Any] | None:
    """run.json of a finished point × variant, or None: none yet (missing, not final), or damaged (then,
    with warn, one warning line naming it): either way the sweep runs it again."""
    got = _load(out, point_id, variant)
    if isinstance(got, str):
        if warn:
            log.warning("%s; run again", got)
        return None
    return None if got is None else got[0]


def _load(out: Path, point_id: str, variant: str) -> tuple[dict[str, Any], pd.DataFrame] | str | None:
    """(run.json, summary rows) of a finished record; None if it has not finished (no run.json: never
    recorded; a status not final: interrupted, run again); `PATH: what is wrong` if it is damaged: a
    record is written whole (summary.csv, then run.json, each atomically), so anything else is a
    damaged file, never a half-written one. The summary is checked as compare checks one
    (results/compare.py check_summary), run.json for what the table reads."""
    from hwbc_cli.results.compare import check_summary

    folder = task_dir(out, point_id, variant)
    path = folder / "run.json"
    try:
        confine.check(out, folder)  # a record behind a link is never read (nor reused)
        if not (path.exists() or path.is_symlink()):
            return None
        if path.is_symlink() or not path.is_file():
            return f"{path}: not a regular file"
        info = json.loads(path.read_bytes())
    except confine.LinkRefused:
        return None
    except (OSError, ValueError, RecursionError) as exc:
        return f"{path}: unreadable ({type(exc).__name__})"
    if not isinstance(info, dict):
        return f"{path}: not a JSON object"
    if info.get("status") not in FINAL:
        return None
    wrong = _record_problem(info, point_id, variant)
    if wrong:
        return f"{path}: {wrong}"
    scenario = info.get("scenario")
    evaluate = scenario.get("evaluate") if isinstance(scenario, dict) else None
    evaluate = (
        tuple(evaluate) if isinstance(evaluate, list) and all(isinstance(q, str) for q in evaluate) else None
    )
    summary, problems = check_summary(folder / "summary.csv", info["sweep"]["base"], evaluate)
    if summary is None:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        return (problems[0] if problems else f"{folder / 'summary.csv'}: unusable") + more
    said = set(summary["status"])
    if said != {info["status"]}:
        return f"{path}: status {info['status']}, but summary.csv says {'/'.join(sorted(said))}"
    return info, summary


def _record_problem(info: dict[str, Any], point_id: str, variant: str) -> str:
    """What is wrong with a final run.json of points/<point_id>/<variant>, for the table; '' if nothing."""
    sw = info.get("sweep")
    if not isinstance(sw, dict):
        return "no `sweep` block (the point id, axis values and overrides of the record)"
    if sw.get("point_id") != point_id:
        return (
            f"sweep.point_id {str(sw.get('point_id'))[:40]!r}, but the record is in the folder of {point_id}"
        )
    if info.get("variant") != variant:
        return f"variant {str(info.get('variant'))[:40]!r}, but the record is in the folder {variant}"
    for key in ("values", "overrides"):
        if not isinstance(sw.get(key, {}), dict):
            return f"sweep.{key}: expected an object"
    if not isinstance(sw.get("base"), str) or not isinstance(info.get("robot", ""), str):
        return "sweep.base and robot: expected strings"
    limits = info.get("joint_limits", {})
    if not isinstance(limits, dict) or not isinstance(limits.get("touched", {}), dict):
        return "joint_limits.touched: expected an object (joint: when and how long)"
    for key in ("t_end", "wall_time_s"):
        x = info.get(key)
        if x is not None and not (_num(x) and (math.isfinite(x) or math.isnan(x))):
            return f"{key}: expected a number, got {str(x)[:40]!r}"
    return ""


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
        got = _load(out, pid, variant)  # a damaged record was named when the sweep found it
        if not isinstance(got, tuple):
            continue
        infos.append(got[0])
        frames.append(got[1])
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


MAX_PROBLEMS = 10  # problems listed per file, as compare lists them


def read_parquet(out: Path) -> pd.DataFrame:
    """DIR/sweep.parquet checked as compare checks a scenario folder's summary.csv: readable, the
    known columns, one row per point × variant × quantity × statistic, every value a statistic by the
    rules of a summary row (results/compare.py check_statistics: a number, finite, >= 0, NaN only where
    the run did not end ok); HwbcError with one line per problem (the first MAX_PROBLEMS) if not."""
    from hwbc_cli.errors import HwbcError
    from hwbc_cli.results.compare import STATS, check_statistics

    path = out / PARQUET
    try:
        df = pd.read_parquet(path, engine="pyarrow")
    except Exception as exc:  # pyarrow's ArrowInvalid, OSError, ...: whatever the bytes made it raise
        raise HwbcError(f"{path}: not a readable parquet file ({type(exc).__name__}); rerun the sweep to "
                        "rebuild it from its records") from None  # fmt: skip
    missing = [c for c in (*COLUMNS, *VALUE_COLUMNS) if c not in df.columns]
    if missing:
        raise HwbcError(f"{path}: missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                        "(rerun the sweep to rebuild it from its records)")  # fmt: skip
    problems: list[str] = []
    runs: dict[tuple[str, str, str], dict[str, str]] = {}
    seen: dict[tuple[str, ...], int] = {}
    for i, r in enumerate(df[["point_id", "scenario", "variant", "quantity", "unit", "statistic", "value",
                              "status"]].itertuples(index=False, name=None), start=1):  # fmt: skip
        pid, scenario, variant, quantity, unit, stat = (str(x) for x in r[:6])
        value, st = r[6], str(r[7])
        key = (pid, variant, quantity, stat)
        if key in seen:
            problems.append(f"{path}: row {i}: duplicate of row {seen[key]} ({' '.join(key)})")
            continue
        seen[key] = i
        if stat not in STATS:
            problems.append(f"{path}: row {i}: statistic {stat[:40]!r} is not one of {', '.join(STATS)}")
            continue
        rec = runs.setdefault((pid, variant, quantity), {"scenario": scenario, "variant": variant,
                              "quantity": quantity, "unit": unit, "status": "error" if st == "lost" else st,
                              "first": str(i)})  # fmt: skip
        rec[stat] = repr(float(value)) if _num(value) else "" if value is None else str(value)
    for rec in runs.values():
        row = {**{s: "" for s in STATS}, **rec}
        problems += [f"{path}: row {rec['first']} ({rec['variant']} {rec['quantity']}): {w}"
                     for w in check_statistics(row, rec["scenario"])]  # fmt: skip
    if problems:
        more = len(problems) - MAX_PROBLEMS
        raise HwbcError(*problems[:MAX_PROBLEMS], *([f"{path}: {more} more problems"] if more > 0 else []))
    return df


def read_meta(out: Path) -> dict[str, Any]:
    from hwbc_cli.errors import HwbcError

    try:
        meta = json.loads((out / "sweep.json").read_text())
    except FileNotFoundError:
        raise HwbcError(
            f"{out}: not a sweep folder (no sweep.json; `hwbc sweep FILE --out {out}` makes one)"
        ) from None
    except (OSError, ValueError, RecursionError) as exc:
        raise HwbcError(f"{out / 'sweep.json'}: unreadable ({type(exc).__name__})") from None
    wrong = _meta_problem(meta)
    if wrong:
        raise HwbcError(f"{out / 'sweep.json'}: {wrong} (rerun the sweep to write it again)")
    return meta


def _meta_problem(meta: Any) -> str:
    """What is wrong with sweep.json for the report (runner.meta wrote it); '' if nothing."""
    from hwbc_cli.results.compare import claim_problem

    if not isinstance(meta, dict) or not isinstance(meta.get("sweep"), dict):
        return "expected an object with a `sweep` object"
    sw = meta["sweep"]
    if not all(isinstance(sw.get(k), str) for k in ("name", "mode")) or not isinstance(sw.get("axes"), list):
        return "sweep: expected name, mode (strings) and axes (a list)"
    if not all(
        isinstance(a, dict) and isinstance(a.get("name"), str) and {"path", "scale"} <= set(a)
        for a in sw["axes"]
    ):
        return "sweep.axes: expected objects with name, path and scale"
    claims = meta.get("claims", {})
    if not isinstance(claims, dict) or not all(isinstance(c, list) for c in claims.values()):
        return "claims: expected an object (scenario: its claims)"
    for name, cs in claims.items():
        for i, c in enumerate(cs):
            what = claim_problem(c)
            if what is not None:
                return f"claims.{name}[{i}]{what[0]}: {what[1]}"
    return ""
