"""`hwbc compare DIR`: the scenario × variant table and the paper's claims checked on it; for
scripts the same as one tidy table (`tidy`, TIDY_COLUMNS) or JSON (`to_json`); and `hwbc compare
OLD NEW`, two folders side by side (`before_after`, DIFF_COLUMNS). docs/compare.md documents the
columns and keys and the defaults of the tolerance.

The results folder is checked whole before any verdict is computed (`load_results`): a damaged
folder is an HwbcError with one line per problem, `PATH[:LINE]: what is wrong` (LINE counts the
header of a summary.csv as line 1), never a verdict on damaged data. Checked: each summary.csv
(bytes, header, every row's names, units, status and statistics, duplicates, completeness against
the scenario's `evaluate`), the run.json of every run it includes (an object; its status, variant,
scenario, claims and joint limits agree with the folder and the summary; one configuration per
summary), and no symbolic link stands in for a scenario folder, summary, run folder or run.json.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import HwbcError
from hwbc_cli.experiment.quantities import PER_RUN, QUANTITIES
from hwbc_cli.experiment.scenario import Claim
from hwbc_cli.results.claims import Verdict, evaluate_all
from hwbc_cli.results.metrics import RUN_COLUMNS, SUMMARY_COLUMNS

STATS = ("peak", "rms", "steady_state")
COLUMNS = SUMMARY_COLUMNS + RUN_COLUMNS  # a summary.csv has exactly these, in any order
# A run's status (store.RunRecord), in summary.csv and run.json; `running`: begun, no outcome yet.
STATUSES = ("ok", "fell", "interrupted", "error", "running")
CLAIM_KEYS = ("text", "quantity", "statistic", "subject", "others", "bounds")  # Claim.to_dict
MAX_BYTES = 10_000_000  # a summary.csv or run.json hwbc writes is a few kB
MAX_PER_FILE = 10  # problems listed per file; the rest are counted
_ORDER_RTOL = 1e-6  # rms <= peak and steady_state <= peak, up to the 9 digits summary.csv keeps
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_NAN = ("nan", "+nan", "-nan")
_INF = ("inf", "+inf", "-inf", "infinity", "+infinity", "-infinity")
_STALE = "the summary is stale (rerun `hwbc run` for this scenario)"


class _Problems:
    """The problems found so far, `PATH[:LINE]: what is wrong`, grouped by file."""

    def __init__(self) -> None:
        self._by_file: dict[str, list[str]] = {}

    def add(self, path: Path, what: str, line: int | None = None) -> None:
        where = f"{path}:{line}" if line is not None else str(path)
        self._by_file.setdefault(str(path), []).append(f"{where}: {what}")

    def count(self, path: Path) -> int:
        return len(self._by_file.get(str(path), ()))

    def lines(self) -> list[str]:
        out: list[str] = []
        for path, items in self._by_file.items():
            out += items[:MAX_PER_FILE]
            if len(items) > MAX_PER_FILE:
                more = len(items) - MAX_PER_FILE
                out.append(
                    f"{path}: {more} more problem{'s' if more > 1 else ''} (the first {MAX_PER_FILE} shown)"
                )
        return out


@dataclass
class _Row:
    line: int
    cells: dict[str, str]
    stats: dict[str, float]


@dataclass
class _Run:
    path: Path
    status: str | None = None  # None: missing or invalid (reported)
    touched: str | None = None  # joint limits as summary.csv writes them ("+"-joined)
    scenario_hash: str | None = None
    evaluate: tuple[str, ...] | None = None
    claims: tuple[Claim, ...] | None = None
    info: dict[str, Any] | None = None  # the whole run.json, once it is an object


@dataclass(frozen=True)
class Provenance:
    """Where a run came from, as its run.json says: what the before/after comparison names when two
    folders' results of a scenario differ in configuration, robot files, code or packages."""

    robot: str
    robot_digest: str
    scenario_hash: str
    git_revision: str
    packages: dict[str, str]
    scenario: dict[str, Any]  # the resolved scenario (Scenario.to_dict)

    @classmethod
    def of(cls, info: dict[str, Any]) -> Provenance:
        scenario = info.get("scenario")
        scenario = scenario if isinstance(scenario, dict) else {}
        packages = info.get("packages")
        packages = packages if isinstance(packages, dict) else {}
        return cls(
            robot=str(info.get("robot", scenario.get("robot", "?"))),
            robot_digest=str(info.get("robot_digest", "")),
            scenario_hash=str(info.get("scenario_hash", "")),
            git_revision=str(info.get("git_revision", "unknown")),
            packages={str(k): str(v) for k, v in packages.items()},
            scenario=scenario,
        )


@dataclass(frozen=True)
class Results:
    """A results folder checked whole (`read_results`): the stacked summaries, each scenario's
    claims and their verdicts, and the provenance of every run the summaries include."""

    folder: Path
    summary: pd.DataFrame  # summary.csv's columns; joint_limits "" when none touched
    claims: dict[str, tuple[Claim, ...]]  # scenario -> its claims
    runs: dict[str, dict[str, Provenance]]  # scenario -> variant -> provenance
    verdicts: list[Verdict]

    def robot(self, scenario: str) -> str:
        return next(iter(self.runs[scenario].values())).robot


def read_results(folder: Path) -> Results:
    """The results folder, checked whole before any verdict is computed; HwbcError with one line per
    problem if it is damaged (load_results)."""
    summary, claims, runs = _read_folder(folder)
    return Results(folder, summary, claims, runs, evaluate_all(summary, claims))


def load_results(folder: Path) -> tuple[pd.DataFrame, dict[str, tuple[Claim, ...]]]:
    """All DIR/<scenario>/summary.csv stacked, and each scenario's claims, read from the resolved
    scenario in the run.json of the runs its summary includes. Raises HwbcError with one argument
    (one line) per problem if anything in the folder is damaged or inconsistent."""
    summary, claims, _ = _read_folder(folder)
    return summary, claims


def _read_folder(
    folder: Path,
) -> tuple[pd.DataFrame, dict[str, tuple[Claim, ...]], dict[str, dict[str, Provenance]]]:
    """load_results, and the provenance of each run the summaries include."""
    problems = _Problems()
    frames: list[pd.DataFrame] = []
    claims: dict[str, tuple[Claim, ...]] = {}
    runs: dict[str, dict[str, Provenance]] = {}
    try:
        entries = sorted(folder.iterdir())
    except OSError as exc:
        raise HwbcError(f"{folder}: cannot list the folder ({exc.strerror or exc})") from None
    found = False
    for sdir in entries:
        summary = sdir / "summary.csv"
        try:
            if not sdir.is_dir() or not (summary.exists() or summary.is_symlink()):
                continue
            found = True
            if sdir.is_symlink():
                why = (
                    "compare refuses an alias of a scenario folder (it would read it twice or from elsewhere)"
                )
                problems.add(sdir, f"a symbolic link to {_target(sdir)}; {why} (remove the link)")
                continue
            loaded = _load_scenario(sdir, problems)
        except OSError as exc:  # a folder or file that cannot be inspected (permissions, removed meanwhile)
            problems.add(sdir, f"cannot read ({exc.strerror or exc})")
            continue
        if loaded is not None:
            frames.append(loaded[0])
            claims[sdir.name] = loaded[1]
            runs[sdir.name] = loaded[2]
    if not found:
        raise HwbcError(f"{folder}: no <scenario>/summary.csv found (run `hwbc run` first)")
    if problems.lines():
        raise HwbcError(*problems.lines())
    return pd.concat(frames, ignore_index=True), claims, runs


def _load_scenario(
    sdir: Path, problems: _Problems
) -> tuple[pd.DataFrame, tuple[Claim, ...], dict[str, Provenance]] | None:
    """One scenario folder's summary (as a frame), claims and runs, or None (its problems recorded)."""
    path = sdir / "summary.csv"
    header, rows = _summary_rows(path, sdir.name, problems)
    clean = problems.count(path) == 0
    variants = list(dict.fromkeys(r.cells["variant"] for r in rows))
    runs = {v: _read_run(sdir, v, problems) for v in variants}
    for v, run in runs.items():
        _agree(run, [r for r in rows if r.cells["variant"] == v], problems)
    _one_configuration(list(runs.values()), problems)
    first = runs[variants[0]] if variants else None
    if clean and first is not None and first.evaluate is not None:
        _complete(path, rows, variants, first.evaluate, problems)
    if header is None or not clean or first is None or first.claims is None:
        return None
    records = [{**r.cells, **r.stats} for r in rows]
    provenance = {v: Provenance.of(run.info) for v, run in runs.items() if run.info is not None}
    return pd.DataFrame(records, columns=header), first.claims, provenance


def check_summary(
    path: Path, scenario: str, evaluate: tuple[str, ...] | None
) -> tuple[pd.DataFrame | None, list[str]]:
    """A summary.csv outside a scenario folder (a sweep record's) checked as compare checks one (bytes,
    header, every row, duplicates, and with `evaluate` completeness): (its rows, statistics as floats;
    None if damaged) and the problems, `PATH[:LINE]: what is wrong`."""
    problems = _Problems()
    header, rows = _summary_rows(path, scenario, problems)
    if header is not None and not problems.count(path) and evaluate is not None:
        _complete(path, rows, list(dict.fromkeys(r.cells["variant"] for r in rows)), evaluate, problems)
    if header is None or problems.count(path):
        return None, problems.lines()
    return pd.DataFrame([{**r.cells, **r.stats} for r in rows], columns=header), []


def check_statistics(rec: dict[str, str], scenario: str) -> list[str]:
    """What is wrong with one summary row given as text (scenario, variant, quantity, unit, status,
    peak, rms, steady_state), by the rules of a summary.csv row; [] if nothing."""
    return _check_row(rec, scenario)[1]


def claim_problem(item: Any) -> tuple[str, str] | None:
    """(field path below the claim, what is wrong) for a claim as run.json holds it, else None."""
    return _claim_problem(item)


def _target(link: Path) -> str:
    target = Path(os.path.realpath(link))
    return f"{target}" + ("" if target.exists() else " (which does not exist)")


def _read_text(path: Path, problems: _Problems, what: str) -> str | None:
    """The text of a regular file, or None (the problem recorded). what: why a link is refused."""
    if path.is_symlink():
        problems.add(path, f"a symbolic link to {_target(path)}; {what} (remove the link)")
        return None
    if path.is_dir():
        problems.add(path, "a folder, not a file")
        return None
    if not path.is_file():
        problems.add(path, "not a regular file")
        return None
    size = path.stat().st_size
    if size > MAX_BYTES:
        problems.add(path, f"{size} bytes: far too large for this file (hwbc writes a few kB)")
        return None
    try:
        data = path.read_bytes()
    except OSError as exc:
        problems.add(path, f"cannot read ({exc.strerror or exc})")
        return None
    if not data:
        problems.add(path, "empty file (0 bytes)")
        return None
    if b"\0" in data:
        problems.add(path, "binary data, not text")
        return None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        problems.add(path, f"not UTF-8 text (byte {exc.start}: {data[exc.start : exc.start + 1]!r})")
        return None


def _show(value: Any) -> str:
    """A value as a message quotes it: repr of a string, JSON otherwise; at most 40 characters."""
    text = repr(value) if isinstance(value, str) else json.dumps(value, default=str)
    return text if len(text) <= 40 else text[:36] + ("...'" if isinstance(value, str) else "...")


def _names(names: list[str]) -> str:
    return ", ".join(c if re.fullmatch(r"[\w.-]+", c) else _show(c) for c in names)


def _summary_rows(path: Path, scenario: str, problems: _Problems) -> tuple[list[str] | None, list[_Row]]:
    """summary.csv's header (None if unusable) and its valid rows; the problems recorded."""
    text = _read_text(path, problems, "a summary.csv is the file `hwbc run` wrote in its scenario folder")
    if text is None:
        return None, []
    records: list[tuple[int, list[str]]] = []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        records = [(reader.line_num, cells) for cells in reader if cells]  # blank lines skipped
    except csv.Error as exc:
        problems.add(path, f"not CSV ({exc})", reader.line_num)
        return None, []
    if records and not text.endswith(("\n", "\r")):  # hwbc writes whole lines
        line, _ = records.pop()
        problems.add(
            path,
            "the last line is cut short (no line end): a truncated copy? (hwbc writes whole lines)",
            line,
        )
    if not records:
        if not problems.count(path):
            problems.add(path, "no header (only blank lines)")
        return None, []
    (hline, header), body = records[0], records[1:]
    for c in dict.fromkeys(c for c in header if header.count(c) > 1):
        problems.add(path, f"column {_names([c])} appears twice", hline)
    missing = [c for c in COLUMNS if c not in header]
    unknown = [c for c in dict.fromkeys(header) if c not in COLUMNS]
    s = "s" if len(missing) > 1 else ""
    if missing:
        problems.add(
            path, f"missing column{s} {_names(missing)} (a summary.csv has {', '.join(COLUMNS)})", hline
        )
    if unknown:
        shown = _names(unknown[:5]) + (f" and {len(unknown) - 5} more" if len(unknown) > 5 else "")
        s = "s" if len(unknown) > 1 else ""
        problems.add(path, f"unknown column{s} {shown} (a summary.csv has {', '.join(COLUMNS)})", hline)
    if problems.count(path):
        return None, []
    if not body:
        problems.add(path, "no rows (only the header)")
        return header, []
    rows: list[_Row] = []
    seen: dict[tuple[str, str], int] = {}
    for line, cells in body:
        if len(cells) != len(header):
            problems.add(path, f"{len(cells)} fields, the header has {len(header)}", line)
            continue
        rec = dict(zip(header, cells, strict=True))
        stats, wrong = _check_row(rec, scenario)
        for what in wrong:
            problems.add(path, what, line)
        if wrong:
            continue
        key = (rec["variant"], rec["quantity"])
        if key in seen:
            problems.add(path, f"duplicate of line {seen[key]} ({key[0]} {key[1]})", line)
            continue
        seen[key] = line
        rows.append(_Row(line, rec, stats))
    return header, rows


def _number(raw: str) -> float | None:
    """A statistic's cell as pandas reads summary.csv (empty: NaN), or None if it is no number."""
    text = raw.strip()
    if text == "" or text.lower() in _NAN:
        return math.nan
    if text.lower() in _INF:
        return -math.inf if text.startswith("-") else math.inf
    return float(text) if _NUMBER.fullmatch(text) else None


def _check_row(rec: dict[str, str], scenario: str) -> tuple[dict[str, float], list[str]]:
    """A row's statistics and what is wrong with it."""
    wrong = []
    if rec["scenario"] != scenario:
        wrong.append(f"scenario {_show(rec['scenario'])}, but the row is in the folder {scenario}")
    if rec["variant"] not in VARIANTS:
        wrong.append(f"variant {_show(rec['variant'])} is not one of {', '.join(VARIANTS)}")
    q, unit = rec["quantity"], rec["unit"]
    if q not in QUANTITIES:
        wrong.append(f"quantity {_show(q)} is not one of {', '.join(QUANTITIES)}")
    elif unit != QUANTITIES[q]:
        wrong.append(f"unit {_show(unit)} of {q} is not {QUANTITIES[q]}")
    status = rec["status"]
    if status not in STATUSES:
        wrong.append(f"status {_show(status)} is not one of {', '.join(STATUSES)}")
    stats: dict[str, float] = {}
    for col in STATS:
        raw, x = rec[col], _number(rec[col])
        if x is None:
            wrong.append(f"{col} {_show(raw)} is not a number")
        elif q in PER_RUN and (col != "peak" or x == math.inf):  # one number (peak), inf if never reached
            if col != "peak" and not math.isnan(x):
                wrong.append(f"{col} of {q} is {x:g}, but {q} is one number per run (peak; {col} empty)")
        elif math.isnan(x):
            if status == "ok":  # a run that ended ok has samples after t = 0, so every statistic
                wrong.append(f"{col} is {'empty' if not raw.strip() else 'NaN'}, but the run ended ok")
        elif math.isinf(x):
            wrong.append(f"{col} {_show(raw)} is not finite")
        elif x < 0:
            wrong.append(f"{col} {x:g} is negative (errors are magnitudes, >= 0)")
        stats[col] = math.nan if x is None else x
    if not wrong and all(math.isfinite(x) for x in stats.values()):
        for col, why in (("rms", "an rms"), ("steady_state", "a mean of |e|")):
            if stats[col] > stats["peak"] * (1 + _ORDER_RTOL):
                wrong.append(
                    f"{col} {stats[col]:g} exceeds peak {stats['peak']:g} ({why} is at most the peak)"
                )
    return stats, wrong


def _complete(
    path: Path, rows: list[_Row], variants: list[str], evaluate: tuple[str, ...], problems: _Problems
) -> None:
    """Every variant of the summary has one row per quantity the scenario evaluates, and no other."""
    for v in variants:
        have = {r.cells["quantity"]: r.line for r in rows if r.cells["variant"] == v}
        for q in evaluate:
            if q not in have:
                what = f"no row for {v} {q} (the scenario evaluates {', '.join(evaluate)})"
                problems.add(path, f"{what}: a truncated or edited summary?")
        for q, line in have.items():
            if q not in evaluate:
                problems.add(
                    path, f"{q}: the scenario does not evaluate it (run.json: {', '.join(evaluate)})", line
                )


def _kind(x: Any) -> str:
    """What a JSON value is, for a message."""
    if isinstance(x, bool) or x is None:
        return json.dumps(x)
    if isinstance(x, dict):
        return "an object"
    if isinstance(x, list):
        return "a list"
    return "a string" if isinstance(x, str) else "a number"


def _read_run(sdir: Path, variant: str, problems: _Problems) -> _Run:
    """The run.json of a run the summary includes, checked on its own."""
    vdir = sdir / variant
    run = _Run(vdir / "run.json")
    if vdir.is_symlink():
        problems.add(
            vdir, f"a symbolic link to {_target(vdir)}; a run's files are in its own folder (remove the link)"
        )
        return run
    if not (run.path.exists() or run.path.is_symlink()):
        problems.add(run.path, f"missing (summary.csv has rows of {variant})")
        return run
    text = _read_text(run.path, problems, "a run's files are in its own folder")
    if text is None:
        return run
    try:
        info = json.loads(text)
    except json.JSONDecodeError as exc:
        problems.add(run.path, f"not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})")
        return run
    except (ValueError, RecursionError) as exc:  # an integer of 5000 digits, lists nested 10^5 deep
        problems.add(run.path, f"not valid JSON ({type(exc).__name__}: {str(exc)[:80]})")
        return run
    if not isinstance(info, dict):
        problems.add(run.path, f"not a JSON object but {_kind(info)}")
        return run
    run.info = info

    def bad(what: str) -> None:
        problems.add(run.path, what)

    missing = [k for k in ("status", "variant", "scenario_hash", "scenario") if k not in info]
    if missing:
        bad(f"missing key{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
    status = info.get("status")
    if "status" in info and status not in STATUSES:
        bad(f"status {_show(status)} is not one of {', '.join(STATUSES)}")
    elif isinstance(status, str):
        run.status = status
    if "variant" in info and info["variant"] != variant:
        bad(f"variant {_show(info['variant'])}, but the file is in the folder {variant}")
    h = info.get("scenario_hash")
    if "scenario_hash" in info and not isinstance(h, str):
        bad(f"scenario_hash: expected a string, got {_kind(h)}")
    elif isinstance(h, str):
        run.scenario_hash = h
    limits = info.get("joint_limits", {})
    touched = limits.get("touched", {}) if isinstance(limits, dict) else None
    if not isinstance(touched, dict):
        bad("joint_limits.touched: expected an object (joint: when and how long)")
    else:
        run.touched = "+".join(touched)
    scenario = info.get("scenario")
    if "scenario" in info and not isinstance(scenario, dict):
        bad(f"scenario: expected an object (the resolved scenario), got {_kind(scenario)}")
    elif isinstance(scenario, dict):
        _read_scenario(scenario, sdir.name, run, bad)
    return run


def _read_scenario(scenario: dict[str, Any], name: str, run: _Run, bad: Any) -> None:
    """run.json's resolved scenario: its name, `evaluate` and claims."""
    missing = [k for k in ("name", "evaluate", "claims") if k not in scenario]
    if missing:
        bad(f"missing key{'s' if len(missing) > 1 else ''} {', '.join('scenario.' + k for k in missing)}")
    if "name" in scenario and scenario["name"] != name:
        bad(f"scenario.name {_show(scenario['name'])}, but the file is in the folder {name}")
    evaluate = scenario.get("evaluate")
    if "evaluate" in scenario:
        if (
            isinstance(evaluate, list)
            and evaluate
            and all(isinstance(q, str) and q in QUANTITIES for q in evaluate)
            and len(set(evaluate)) == len(evaluate)
        ):
            run.evaluate = tuple(evaluate)
        else:
            bad(f"scenario.evaluate: expected a list of distinct quantities, got {_show(evaluate)}")
    items = scenario.get("claims")
    if "claims" not in scenario:
        return
    if not isinstance(items, list):
        bad(f"scenario.claims: expected a list of claims, got {_kind(items)}")
        return
    claims = []
    for i, item in enumerate(items):
        what = _claim_problem(item)
        if what is not None:
            where, why = what
            bad(f"scenario.claims[{i}]{where}: {why}")
        else:
            claims.append(Claim.from_dict(item))
    if len(claims) == len(items):
        run.claims = tuple(claims)


def _claim_problem(item: Any) -> tuple[str, str] | None:
    """(field path below the claim, what is wrong) for a claim run.json cannot hold, else None: the
    rules of a scenario file's `claims` (experiment/scenario.py), except that a claim may name any
    known quantity (one the scenario does not evaluate is `not run`)."""
    if not isinstance(item, dict):
        return "", f"expected an object with keys {', '.join(CLAIM_KEYS)}, got {_kind(item)}"
    missing = [k for k in CLAIM_KEYS if k not in item]
    if missing:
        return "", f"missing key{'s' if len(missing) > 1 else ''} {', '.join(missing)}"
    unknown = [k for k in item if k not in CLAIM_KEYS]
    if unknown:
        return "", f"unknown key{'s' if len(unknown) > 1 else ''} {_names([str(k) for k in unknown])}"
    if not isinstance(item["text"], str):
        return ".text", f"expected a string, got {_kind(item['text'])}"
    for key, choices in (("quantity", tuple(QUANTITIES)), ("statistic", STATS)):
        if item[key] not in choices:
            return f".{key}", f"{_show(item[key])} is not one of {', '.join(choices)}"
    for key in ("subject", "others"):
        names = item[key]
        if not isinstance(names, list) or not names:
            return (
                f".{key}",
                f"expected a non-empty list of variants ({', '.join(VARIANTS)}), got {_show(names)}",
            )
        for k, v in enumerate(names):
            if v not in VARIANTS:
                return f".{key}[{k}]", f"{_show(v)} is not one of {', '.join(VARIANTS)}"
            if v in names[:k]:
                return f".{key}[{k}]", f"{v} is listed twice"
    bounds = item["bounds"]
    if not (
        isinstance(bounds, list)
        and len(bounds) == 2
        and all(isinstance(b, int | float) and not isinstance(b, bool) for b in bounds)
    ):
        return ".bounds", f"expected 2 numbers [low, high], got {_show(bounds)}"
    low, high = bounds
    if not all(abs(b) < 1e300 and math.isfinite(b) and b >= 0 for b in bounds):  # 10**400: no float
        return ".bounds", f"{_show(bounds)}: both must be finite and >= 0 (bounds of a ratio)"
    if low > high:
        return ".bounds", f"low {low:g} is above high {high:g}"
    return None


def _agree(run: _Run, rows: list[_Row], problems: _Problems) -> None:
    """summary.csv's status and joint limits of a run are its run.json's (else the summary is stale).
    A run.json still `running` whose process is gone is summarized as `interrupted` (store.run_status)."""
    if not rows:
        return
    said = sorted({r.cells["status"] for r in rows})
    ok = {run.status, "interrupted"} if run.status == "running" else {run.status}
    if run.status is not None and not set(said) <= ok:
        problems.add(run.path, f"status {run.status}, but summary.csv says {'/'.join(said)}: {_STALE}")
    limits = sorted({r.cells["joint_limits"] for r in rows})
    if run.touched is not None and limits != [run.touched]:
        shown = "/".join(x or "none" for x in limits)
        what = f"joint limits touched: {run.touched or 'none'}, but summary.csv says {shown}"
        problems.add(run.path, f"{what}: {_STALE}")


def _one_configuration(runs: list[_Run], problems: _Problems) -> None:
    """The runs of one summary are of one resolved scenario (scenario_hash), so of the same claims."""
    ref = next((r for r in runs if r.scenario_hash is not None), None)
    for run in runs:
        if ref is None or run is ref:
            continue
        if run.scenario_hash is not None and run.scenario_hash != ref.scenario_hash:
            what = f"scenario_hash {run.scenario_hash} differs from {ref.scenario_hash} of {ref.path}"
            problems.add(run.path, f"{what}: summary.csv mixes runs of two configurations (rerun `hwbc run`)")
        elif run.claims is not None and ref.claims is not None and run.claims != ref.claims:
            what = f"scenario.claims differ from those of {ref.path} (same scenario_hash)"
            problems.add(run.path, f"{what}: an edited run.json?")


def metrics_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Rows: scenario, quantity, statistic; columns: the variants (value, with the run status if not
    ok and the joints that touched a limit). From the rows as records, grouped once (pandas indexing
    per cell made 2000 scenarios take minutes)."""
    variants = [v for v in VARIANTS if v in set(summary["variant"])]
    groups: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for rec in summary.to_dict("records"):
        groups.setdefault((rec["scenario"], rec["quantity"]), {}).setdefault(rec["variant"], rec)
    rows = []
    for (scenario, quantity), by_variant in groups.items():
        unit = next(iter(by_variant.values()))["unit"]
        for stat in STATS:
            row = {"scenario": scenario, "quantity": f"{quantity} [{unit}]", "statistic": stat}
            for v in variants:
                if v in by_variant:
                    rec = by_variant[v]
                    val = f"{rec[stat]:.3g}"
                    limits = rec.get("joint_limits", "")
                    notes = [n for n in [str(rec.get("status", "ok"))] if n != "ok"]
                    notes += [f"joint limit: {limits}"] if limits else []
                    row[v] = f"{val} ({'; '.join(notes)})" if notes else val
                else:
                    row[v] = "–"
            rows.append(row)
    return pd.DataFrame(rows)


def claims_table(verdicts: list[Verdict]) -> pd.DataFrame:
    rows = []
    for vd in verdicts:
        c = vd.claim
        rows.append({
            "scenario": vd.scenario, "claim (paper)": c.text,
            "ratio": f"{c.quantity} {c.statistic}: {'/'.join(c.subject)} vs {'/'.join(c.others)} = {vd.ratio:.3g}",
            "holds if": f"{c.low:g} ≤ ratio ≤ {c.high:g}", "verdict": vd.label,
        })  # fmt: skip
    return pd.DataFrame(rows)


def compare(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame, list[Verdict]]:
    summary, claims = load_results(folder)
    verdicts = evaluate_all(summary, claims)
    return metrics_table(summary), claims_table(verdicts), verdicts


def to_markdown(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)


# --- Machine-readable output: one tidy table (docs/compare.md) -------------------------------------

# The columns of `hwbc compare --format csv` on one folder, in order, and what each holds: one row
# per scenario × variant × quantity × statistic (kind `metric`), then one per claim (kind `claim`),
# so that a script filters rows instead of parsing two tables or a formatted cell.
TIDY_COLUMNS: dict[str, str] = {
    "kind": "metric (one statistic of one run) or claim (a paper claim checked on the metrics)",
    "scenario": "the scenario's name (its folder)",
    "robot": "the robot the scenario ran on (run.json robot)",
    "variant": "metric: int_over_com, com_over_int or hro; claim: empty",
    "quantity": "the error evaluated, e.g. hand_r_pos_err (a claim: the quantity it compares)",
    "unit": "m or rad; claim: 1 (the value is a ratio)",
    "statistic": "peak, rms or steady_state (a claim: the statistic it compares)",
    "value": "metric: the statistic at full precision (empty: NaN, a run without samples after t = 0); "
    "claim: the ratio max(subject) / min(others) (empty: a variant not run; inf: a zero denominator, or a "
    "NaN statistic of an invalid claim's run)",
    "status": "metric: the run's status (ok, fell, interrupted, error, running); claim: empty",
    "joint_limits": "metric: the joints that touched a limit, +-joined (empty: none); claim: empty",
    "claim": "claim: the paper's words; metric: empty",
    "subject": "claim: the variants the ratio's numerator is the largest of, +-joined",
    "others": "claim: the variants the ratio's denominator is the smallest of, +-joined",
    "low": "claim: the claim holds if low <= ratio <= high",
    "high": "claim: see low",
    "verdict": "claim: held, NOT held, invalid (a run did not end ok or touched a joint limit) or not run",
    "why": "claim, invalid: which runs did not end ok or touched a joint limit",
}
# The columns of `hwbc compare OLD NEW --format csv`: one row per scenario (kind `scenario`: what
# differs between the two folders' runs), per scenario × variant × quantity × statistic (`metric`)
# and per claim (`claim`), present in either folder.
DIFF_COLUMNS: dict[str, str] = {
    "kind": "scenario (its configuration, code and packages in OLD vs NEW), metric or claim",
    "scenario": "the scenario's name",
    "variant": "metric: the variant; otherwise empty",
    "quantity": "metric, claim: the quantity",
    "unit": "metric: m or rad; claim: 1 (old and new are ratios)",
    "statistic": "metric, claim: peak, rms or steady_state",
    "old": "metric: the statistic in OLD; claim: the ratio in OLD (empty: absent or NaN)",
    "new": "the same in NEW",
    "change": "new - old",
    "rel_change": "(new - old) / |old| (inf: old is 0 and new is not)",
    "flagged": "True if the row counts as a change for --check: a metric beyond the tolerance, whose "
    "status or joint limits changed, or present in one folder only; a claim held in OLD (or absent) "
    "that is not held in NEW",
    "present": "both, old or new: the folders the row is in",
    "status_old": "metric: the run's status in OLD",
    "status_new": "metric: the run's status in NEW",
    "joint_limits_old": "metric: the joints that touched a limit in OLD, +-joined",
    "joint_limits_new": "metric: the same in NEW",
    "claim": "claim: the paper's words",
    "verdict_old": "claim: held, NOT held, invalid or not run in OLD (empty: absent)",
    "verdict_new": "claim: the same in NEW",
    "note": "why a row is flagged; for a scenario: what differs (configuration keys, robot files, "
    "code revision, package versions) or that nothing does",
}
# A change counts beyond max(RELATIVE_TOLERANCE * |old|, ABSOLUTE_FLOOR): the drift guard's bounds
# (tests/claim_runs.py: what another BLAS build or solver round-off may change), so a before/after
# flags what the test suite would call a different result; docs/compare.md has the magnitudes.
RELATIVE_TOLERANCE = 0.01
ABSOLUTE_FLOOR = 1e-6  # m or rad: below every peak and rms, above most residuals of a settled run
MAX_KEYS_SHOWN = 3  # configuration keys named per scenario in a note


def _verdict_word(vd: Verdict) -> str:
    """The verdict without its reason (tidy rows carry the reason in `why`)."""
    return "invalid" if vd.why else {True: "held", False: "NOT held", None: "not run"}[vd.held]


def _metric_rows(res: Results) -> list[dict[str, Any]]:
    rows = []
    for rec in res.summary.to_dict("records"):
        base = {
            "scenario": rec["scenario"], "robot": res.robot(rec["scenario"]), "variant": rec["variant"],
            "quantity": rec["quantity"], "unit": rec["unit"],
        }  # fmt: skip
        for stat in STATS:
            rows.append({
                **base, "statistic": stat, "value": float(rec[stat]), "status": rec["status"],
                "joint_limits": rec["joint_limits"],
            })  # fmt: skip
    return rows


def _claim_rows(res: Results) -> list[dict[str, Any]]:
    return [
        {
            "scenario": vd.scenario,
            "robot": res.robot(vd.scenario),
            "quantity": vd.claim.quantity,
            "unit": "1",
            "statistic": vd.claim.statistic,
            "ratio": vd.ratio,
            "claim": vd.claim.text,
            "subject": list(vd.claim.subject),
            "others": list(vd.claim.others),
            "low": vd.claim.low,
            "high": vd.claim.high,
            "verdict": _verdict_word(vd),
            "why": vd.why,
        }
        for vd in res.verdicts
    ]


def tidy(res: Results) -> pd.DataFrame:
    """The one tidy table of a folder (TIDY_COLUMNS): metric rows, then claim rows."""
    rows: list[dict[str, Any]] = [{"kind": "metric", **r} for r in _metric_rows(res)]
    for r in _claim_rows(res):
        rows.append({
            "kind": "claim", **r, "value": r.pop("ratio"), "subject": "+".join(r["subject"]),
            "others": "+".join(r["others"]),
        })  # fmt: skip
    return pd.DataFrame(rows, columns=list(TIDY_COLUMNS))


def _json_ready(x: Any) -> Any:
    """JSON has no NaN or infinity: null (the verdict or status says why), at any depth (a
    run.json's resolved scenario that a before/after quotes may hold a NaN too)."""
    if isinstance(x, dict):
        return {k: _json_ready(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json_ready(v) for v in x]
    return None if isinstance(x, float) and not math.isfinite(x) else x


def _joints(text: str) -> list[str]:
    return text.split("+") if text else []


def to_json(res: Results) -> dict[str, Any]:
    """`hwbc compare --json` on one folder: {folder, metrics, claims}, the tidy rows as objects
    (docs/compare.md); lists as JSON lists, NaN and infinity as null."""
    metrics = [{**r, "joint_limits": _joints(r["joint_limits"])} for r in _metric_rows(res)]
    return {
        "folder": str(res.folder),
        "metrics": _json_ready(metrics),
        "claims": _json_ready(_claim_rows(res)),
    }


def dumps(doc: dict[str, Any]) -> str:
    """JSON text as the CLI prints it; strict JSON (no NaN), so any parser reads it."""
    return json.dumps(_json_ready(doc), indent=2, allow_nan=False, ensure_ascii=False)


# --- Before/after: two folders side by side -------------------------------------------------------


@dataclass(frozen=True)
class Tolerance:
    """A change counts when it is beyond both the relative tolerance and the absolute floor: the
    floor keeps the residual errors of a settled run (1e-8 to 1e-5 m or rad) from being flagged for
    noise, the relative tolerance judges everything above (docs/compare.md: the defaults)."""

    relative: float = RELATIVE_TOLERANCE
    absolute: float = ABSOLUTE_FLOOR

    def beyond(self, old: float, new: float) -> bool:
        if math.isnan(old) or math.isnan(new):
            return math.isnan(old) != math.isnan(new)
        return abs(new - old) > max(self.relative * abs(old), self.absolute)

    def describe(self) -> str:
        return f"{self.relative * 100:g} % relative, absolute floor {self.absolute:g} (m or rad)"


@dataclass(frozen=True)
class BeforeAfter:
    """Two folders compared (`before_after`): per scenario what differs in how its runs came about,
    and the metric and claim rows (DIFF_COLUMNS) of either folder."""

    old: Results
    new: Results
    tolerance: Tolerance
    scenarios: list[dict[str, Any]]  # kind scenario, with the structured differences for JSON
    metrics: list[dict[str, Any]]
    claims: list[dict[str, Any]]

    @property
    def flagged(self) -> list[dict[str, Any]]:
        return [r for r in self.metrics + self.claims if r["flagged"]]


def _change(old: float, new: float) -> tuple[float, float]:
    """(new - old, (new - old) / |old|); NaN where a side is missing or NaN."""
    change = new - old
    if math.isnan(change):
        return math.nan, math.nan
    if old == 0:
        return change, 0.0 if change == 0 else math.copysign(math.inf, change)
    return change, change / abs(old)


def _flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """A resolved scenario as dotted keys (controller.gains.K_c); a list of objects by index
    (claims[0].bounds), a list of numbers as one value (a gain vector is one setting)."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out or {prefix: {}}
    if isinstance(value, list) and any(isinstance(v, dict | list) for v in value):
        out = {}
        for i, v in enumerate(value):
            out.update(_flatten(v, f"{prefix}[{i}]"))
        return out or {prefix: []}
    return {prefix: value}


_ABSENT = "(absent)"


def _config_changes(old: Provenance, new: Provenance) -> list[dict[str, Any]]:
    """The keys of the resolved scenario (and the robot files' digest) that differ: what a changed
    scenario_hash is made of (store.scenario_hash)."""
    a, b = _flatten(old.scenario), _flatten(new.scenario)
    out = [
        {"key": k, "old": a.get(k, _ABSENT), "new": b.get(k, _ABSENT)}
        for k in list(a) + [k for k in b if k not in a]
        if a.get(k, _ABSENT) != b.get(k, _ABSENT)
    ]
    if old.robot_digest != new.robot_digest:
        out.append({"key": "robot_digest", "old": old.robot_digest, "new": new.robot_digest})
    return out


def _versions(runs: dict[str, Provenance]) -> tuple[list[str], dict[str, list[str]]]:
    """The code revisions and each package's versions of a scenario's runs (the runs of one summary
    may come from different invocations)."""
    revisions = sorted({p.git_revision for p in runs.values()})
    packages: dict[str, set[str]] = {}
    for p in runs.values():
        for name, version in p.packages.items():
            packages.setdefault(name, set()).add(version)
    return revisions, {k: sorted(v) for k, v in packages.items()}


def _short(revisions: list[str]) -> str:
    return "+".join(r[:7] + ("-dirty" if r.endswith("-dirty") else "") for r in revisions)


def _scenario_row(name: str, old: Results, new: Results) -> dict[str, Any]:
    row: dict[str, Any] = {"kind": "scenario", "scenario": name, "flagged": False}
    if name not in new.runs or name not in old.runs:
        side = "old" if name in old.runs else "new"
        return {**row, "present": side, "note": f"only in {side.upper()}"}
    a, b = old.runs[name], new.runs[name]
    pa, pb = next(iter(a.values())), next(iter(b.values()))  # one configuration per summary
    config = _config_changes(pa, pb) if pa.scenario_hash != pb.scenario_hash else []
    rev_a, pkg_a = _versions(a)
    rev_b, pkg_b = _versions(b)
    packages = [
        {"package": k, "old": pkg_a.get(k, []), "new": pkg_b.get(k, [])}
        for k in list(pkg_a) + [k for k in pkg_b if k not in pkg_a]
        if pkg_a.get(k) != pkg_b.get(k)
    ]
    notes = []
    if pa.scenario_hash != pb.scenario_hash:
        shown = [f"{c['key']} {_show(c['old'])} → {_show(c['new'])}" for c in config[:MAX_KEYS_SHOWN]]
        more = len(config) - MAX_KEYS_SHOWN
        shown += [f"and {more} more key{'s' if more > 1 else ''}"] if more > 0 else []
        what = ", ".join(shown) or f"scenario_hash {pa.scenario_hash} → {pb.scenario_hash}"
        notes.append(f"configuration differs: {what}")
    if rev_a != rev_b:
        notes.append(f"code revision differs: {_short(rev_a)} → {_short(rev_b)}")
    if packages:
        pk = ", ".join(
            f"{p['package']} {'+'.join(p['old']) or '-'} → {'+'.join(p['new']) or '-'}" for p in packages
        )
        notes.append(f"package versions differ: {pk}")
    return {
        **row, "present": "both", "note": "; ".join(notes) or "same configuration, code and packages",
        "robot_old": pa.robot, "robot_new": pb.robot, "scenario_hash_old": pa.scenario_hash,
        "scenario_hash_new": pb.scenario_hash, "configuration": config, "git_revision_old": rev_a,
        "git_revision_new": rev_b, "packages": packages,
    }  # fmt: skip


def _present(in_old: bool, in_new: bool) -> str:
    return "both" if in_old and in_new else "old" if in_old else "new"


def _side_by_side(
    a: dict[Any, dict[str, Any]], b: dict[Any, dict[str, Any]], value: str
) -> Iterator[tuple[Any, dict[str, Any] | None, dict[str, Any] | None, float, float]]:
    """Every key of OLD (a), then those only in NEW (b): (key, old row, new row, old value, new value),
    a missing row None and its value NaN."""
    for key in list(a) + [k for k in b if k not in a]:
        ra, rb = a.get(key), b.get(key)
        yield key, ra, rb, ra[value] if ra else math.nan, rb[value] if rb else math.nan


def _metric_diffs(old: Results, new: Results, tol: Tolerance) -> list[dict[str, Any]]:
    def keyed(res: Results) -> dict[tuple[str, str, str, str], dict[str, Any]]:
        return {(r["scenario"], r["variant"], r["quantity"], r["statistic"]): r for r in _metric_rows(res)}

    rows = []
    for key, ra, rb, x, y in _side_by_side(keyed(old), keyed(new), "value"):
        change, rel = _change(x, y)
        notes = []
        if ra is None or rb is None:
            notes.append(f"only in {'OLD' if rb is None else 'NEW'}")
        else:
            if tol.beyond(x, y):
                notes.append("beyond the tolerance" if not math.isnan(change) else "NaN on one side")
            if ra["status"] != rb["status"]:
                notes.append(f"status {ra['status']} → {rb['status']}")
            if ra["joint_limits"] != rb["joint_limits"]:
                was, now = ra["joint_limits"] or "none", rb["joint_limits"] or "none"
                notes.append(f"joint limits {was} → {now}")
        unit = (ra or rb or {})["unit"]
        rows.append({
            "kind": "metric", "scenario": key[0], "variant": key[1], "quantity": key[2], "unit": unit,
            "statistic": key[3], "old": x, "new": y, "change": change, "rel_change": rel,
            "flagged": bool(notes), "present": _present(ra is not None, rb is not None),
            "status_old": ra["status"] if ra else "", "status_new": rb["status"] if rb else "",
            "joint_limits_old": ra["joint_limits"] if ra else "",
            "joint_limits_new": rb["joint_limits"] if rb else "", "note": "; ".join(notes),
        })  # fmt: skip
    return rows


def _claim_diffs(old: Results, new: Results) -> list[dict[str, Any]]:
    def keyed(res: Results) -> dict[tuple[str, str, int], dict[str, Any]]:
        out: dict[tuple[str, str, int], dict[str, Any]] = {}
        for r in _claim_rows(res):  # a claim is known by its scenario and words (k: the same words again)
            k = sum(1 for s, t, _ in out if (s, t) == (r["scenario"], r["claim"]))
            out[(r["scenario"], r["claim"], k)] = r
        return out

    rows = []
    for key, ra, rb, x, y in _side_by_side(keyed(old), keyed(new), "ratio"):
        va, vb = (ra["verdict"] if ra else ""), (rb["verdict"] if rb else "")
        flagged = vb != "held" and va in ("held", "")
        if ra is None or rb is None:
            side = "OLD" if rb is None else "NEW"
            note = f"only in {side}" + (f", where it is {va or vb}" if flagged else "")
        elif va != vb:
            why = rb["why"] if vb == "invalid" else ""
            note = f"{'FLIPPED' if flagged else 'changed'}: {va} → {vb}" + (f" ({why})" if why else "")
        else:
            note = ""
        ref = rb or ra or {}
        change, rel = _change(x, y)
        rows.append({
            "kind": "claim", "scenario": key[0], "quantity": ref["quantity"], "unit": "1",
            "statistic": ref["statistic"], "old": x, "new": y, "change": change, "rel_change": rel,
            "flagged": flagged, "present": _present(ra is not None, rb is not None), "claim": key[1],
            "verdict_old": va, "verdict_new": vb, "note": note,
        })  # fmt: skip
    return rows


def before_after(old: Results, new: Results, tolerance: Tolerance | None = None) -> BeforeAfter:
    """OLD and NEW side by side: a scenario whose configuration differs is compared all the same
    (that is what a before/after is for) and the difference is named in its scenario row."""
    tol = tolerance or Tolerance()
    names = list(old.runs) + [n for n in new.runs if n not in old.runs]
    return BeforeAfter(
        old, new, tol, [_scenario_row(n, old, new) for n in names], _metric_diffs(old, new, tol),
        _claim_diffs(old, new),
    )  # fmt: skip


def diff_tidy(ba: BeforeAfter) -> pd.DataFrame:
    """The one tidy table of a before/after (DIFF_COLUMNS): scenario, metric, then claim rows."""
    return pd.DataFrame(ba.scenarios + ba.metrics + ba.claims, columns=list(DIFF_COLUMNS))


def diff_json(ba: BeforeAfter) -> dict[str, Any]:
    """`hwbc compare OLD NEW --json` (docs/compare.md)."""

    def records(rows: list[dict[str, Any]], drop: tuple[str, ...]) -> list[dict[str, Any]]:
        return _json_ready([{k: v for k, v in r.items() if k not in drop} for r in rows])

    metrics = [
        {
            **r,
            "joint_limits_old": _joints(r["joint_limits_old"]),
            "joint_limits_new": _joints(r["joint_limits_new"]),
        }
        for r in ba.metrics
    ]
    return {
        "old": str(ba.old.folder), "new": str(ba.new.folder),
        "tolerance": {"relative": ba.tolerance.relative, "absolute": ba.tolerance.absolute},
        "flagged": len(ba.flagged), "scenarios": records(ba.scenarios, ("kind", "flagged")),
        "metrics": records(metrics, ("kind",)), "claims": records(ba.claims, ("kind", "variant")),
    }  # fmt: skip


def _g(x: float, digits: int = 3) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}g}"


def _pct(x: float) -> str:
    if math.isnan(x):
        return "–"
    return f"{x:+.0%}" if math.isinf(x) else f"{x * 100:+.1f} %"


def diff_summary(ba: BeforeAfter) -> str:
    """One line: how many values changed, claims flipped, rows in one folder only."""
    values = [r for r in ba.metrics if r["present"] == "both"]
    changed = sum(r["flagged"] for r in values)
    flipped = sum(r["flagged"] for r in ba.claims)
    alone = sum(r["present"] != "both" for r in ba.metrics + ba.claims)
    claims = f"{flipped} claim{'s' if flipped != 1 else ''} newly not held"
    rows = f"{alone} row{'s' if alone != 1 else ''} in one folder only"
    return f"{changed} of {len(values)} values changed beyond the tolerance, {claims}, {rows}"


def diff_tables(ba: BeforeAfter) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """The before/after for humans (table, md): scenarios, metrics, claims; 3 digits, a flag column."""

    def value(x: float, status: str) -> str:
        return _g(x) + (f" ({status})" if status not in ("ok", "") else "")

    scenarios = pd.DataFrame(
        [{"scenario": r["scenario"], "in": r["present"], "differences": r["note"]} for r in ba.scenarios]
    )
    metrics = pd.DataFrame([
        {
            "scenario": r["scenario"], "variant": r["variant"], "quantity": f"{r['quantity']} [{r['unit']}]",
            "statistic": r["statistic"], "old": value(r["old"], r["status_old"]),
            "new": value(r["new"], r["status_new"]), "change": _g(r["change"]),
            "rel. change": _pct(r["rel_change"]),
            "flag": f"CHANGED ({r['note']})" if r["flagged"] else "",
        }
        for r in ba.metrics
    ])  # fmt: skip
    claims = pd.DataFrame([
        {
            "scenario": r["scenario"], "claim (paper)": r["claim"],
            "old": f"{r['verdict_old']} ({_g(r['old'])})" if r["verdict_old"] else "–",
            "new": f"{r['verdict_new']} ({_g(r['new'])})" if r["verdict_new"] else "–",
            "flag": r["note"],
        }
        for r in ba.claims
    ])  # fmt: skip
    return scenarios, metrics, claims


def diff_problems(ba: BeforeAfter) -> list[str]:
    """What `--check` reports for a before/after, one line per flagged row."""
    out = []
    for r in ba.flagged:
        if r["kind"] == "claim":
            ratios = f"ratio {_g(r['old'])} → {_g(r['new'])}"
            out.append(f"{r['scenario']}: {r['claim']}: {r['note']} ({ratios})")
        else:
            what = f"{r['scenario']} {r['variant']} {r['quantity']} {r['statistic']}"
            out.append(
                f"{what}: {_g(r['old'], 4)} → {_g(r['new'], 4)} ({_pct(r['rel_change'])}): {r['note']}"
            )
    return out
