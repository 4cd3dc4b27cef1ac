"""Run a sweep: plan its points, skip those already finished, run the rest on the cluster, write each
record as it comes back, rebuild DIR/sweep.parquet (at the end, and after an interruption).

A task is one point × variant. The client resolves every point before anything runs (spec.points:
a bad axis value is bad input, nothing written), then holds DIR's lock (results/lock.py) while it
writes. Resuming is by the records alone: a point × variant whose run.json is final and of this code
revision is not run again, so Ctrl-C, a SIGKILL of the client or a lost worker costs at most the
runs in flight. A run that falls or fails is a record like any other. A task the cluster lost (it
raised in the machinery, not in the run: the scheduler went away, its futures cancelled, a comm
closed, a full temporary disk) is recorded `error` with `retry` for the reason, counts as lost (the
parquet says `lost`, the sweep exits 1: rerun to complete) and runs again next time; a task whose
worker died (dask retries it on another first) is not recorded, is lost too, and runs next time.

A refused start (no scheduler there, no worker, a worker on other code) removes what it made of a
folder it created (the lock file, sweep.json), so it leaves nothing behind.

Bisect (one axis with `bisect: [low, high]`): per variant and per grid point of the other axes
(a bracket), both ends run first; if the low end is not `ok` or the high end is, that is the answer;
otherwise the midpoint of the bracket runs, and so on until the bracket is narrower than the
tolerance. All brackets advance together, one batch of tasks per step, so the cluster stays busy.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import time
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import pandas as pd

from hwbc_cli.errors import HwbcError
from hwbc_cli.results.lock import LOCK_FILE, folder_lock
from hwbc_cli.results.provenance import revision_identity
from hwbc_cli.results.store import write_atomic
from hwbc_cli.sweep import cluster, records
from hwbc_cli.sweep.spec import Base, Point, SweepSpec, bases, grid_values, group_key, points, resolve
from hwbc_cli.sweep.worker import identity, run_task

log = logging.getLogger(__name__)


@dataclass
class Counts:
    """What the progress bar shows."""

    total: int = 0  # tasks planned (bisect: grows step by step)
    done: int = 0  # finished: ran now or found finished on disk
    skipped: int = 0  # of done: found on disk
    failed: int = 0  # runs that ended error
    fell: int = 0
    lost: int = 0  # lost to the cluster (worker died, scheduler gone): no result, rerun
    other_code: int = 0  # returned by a worker of other code (joined after the check): not recorded, rerun
    workers: int = 0
    dashboard: str = ""  # the local cluster's dashboard address, if asked for
    started: float = field(default_factory=time.monotonic)


Notify = Callable[[Counts], None]


@dataclass
class SweepResult:
    out: Path
    table: pd.DataFrame
    counts: Counts
    lost: int = 0  # tasks without a result (lost to the cluster, interrupted): the next run does them
    brackets: list[dict[str, Any]] = field(default_factory=list)  # bisect only


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C / SIGTERM during a sweep: the records so far are written, the parquet rebuilt."""

    def __init__(self, result: SweepResult, why: str) -> None:
        super().__init__(why)
        self.result = result


class _Session:
    """The cluster (started on first need), the records of this sweep, the counts."""

    def __init__(self, spec: SweepSpec, out: Path, revision: str, notify: Notify, stack: contextlib.ExitStack,
                 workers: int | None, scheduler: str | None, security: Any = None, dashboard: bool = False) -> None:  # fmt: skip
        self.spec, self.out, self.revision, self.notify = spec, out, revision, notify
        self.stack, self.workers, self.scheduler = stack, workers, scheduler
        self.security, self.dashboard = security, dashboard
        self.client: Any = None
        self.counts = Counts()
        self.keys: list[tuple[str, str]] = []  # every task of this sweep, for the parquet
        self.lost = 0
        self._warned: set[str] = set()
        self.identity = identity()  # what every record a worker returns must have been made with

    def ensure_client(self) -> Any:
        if self.client is None:
            self.client = self.stack.enter_context(
                cluster.connect(self.workers, self.scheduler, sec=self.security, dashboard=self.dashboard)
            )
            self.counts.workers = len(cluster.check_workers(self.client))
            self.counts.dashboard = self.client.dashboard_link if self.dashboard else ""
            self.notify(self.counts)
        return self.client

    def run(self, tasks: Sequence[tuple[Point, str]]) -> dict[tuple[str, str], dict[str, Any] | None]:
        """run.json of each task (None: no record, the worker was lost); finished ones from disk."""
        from distributed import as_completed

        out: dict[tuple[str, str], dict[str, Any] | None] = {}
        todo = []
        self.counts.total += len(tasks)
        for p, v in tasks:
            key = (p.point_id, v)
            self.keys.append(key)
            info = records.read_record(self.out, *key)
            if info is not None and not info["sweep"].get("retry"):
                out[key] = info
                self._count(info, skipped=True)
            else:
                todo.append((p, v))
        self.notify(self.counts)
        if not todo:
            return out
        client = self.ensure_client()
        futures = {client.submit(run_task, p.scenario, v, self.spec.timeseries, key=f"hwbc-{p.point_id}-{v}",
                                 pure=False): (p, v) for p, v in todo}  # fmt: skip
        try:
            for fut in as_completed(list(futures)):
                p, v = futures[fut]
                out[(p.point_id, v)] = self._record(fut, p, v)
                self.counts.workers = len(client.scheduler_info().get("workers", {})) or self.counts.workers
                self.notify(self.counts)
        except BaseException:
            client.cancel(list(futures))
            self.lost += sum(1 for f in futures if (futures[f][0].point_id, futures[f][1]) not in out)
            raise
        return out

    def _record(self, fut: Any, p: Point, v: str) -> dict[str, Any] | None:
        from distributed import KilledWorker

        sweep: dict[str, Any] = {"name": self.spec.name, "point_id": p.point_id, "base": p.base, "values": p.values,
                 "overrides": p.overrides, "group": p.group}  # fmt: skip
        try:
            res = fut.result()
        except KilledWorker as exc:
            self._lose()
            log.error("%s/%s: its workers died (%s); not recorded, the next run does it", p.point_id, v, exc)
            return None
        except Exception as exc:  # the machinery, not the run: recorded for the reason, lost, rerun next time
            res = _failed(p, v, f"lost to the cluster: {type(exc).__name__}: {exc}")
            sweep["retry"] = True
            if type(exc).__name__ not in self._warned:
                self._warned.add(type(exc).__name__)
                log.error("lost to the cluster: %s: %s (not a result: the next run does it)",
                          type(exc).__name__, " ".join(str(exc).split())[:200])  # fmt: skip
        else:
            diff = self._other_code(res)
            if diff:
                self.lost += 1
                self.counts.other_code += 1
                w = str(res.get("worker", "?"))
                if w not in self._warned:
                    self._warned.add(w)
                    log.error("worker %s runs other code (it joined after the check?): %s; its runs are not "
                              "recorded: rerun with workers of the same code", w, "; ".join(diff))  # fmt: skip
                return None
        info = records.write_record(self.out, p.point_id, v, res, sweep)
        if sweep.get("retry"):
            self._lose()
            return None  # no result (a bisect bracket stops short; the rerun completes it)
        self._count(info)
        return info

    def _other_code(self, res: dict[str, Any]) -> list[str]:
        """How the code a worker's record was made with differs from the client's (cluster.differences):
        its run.json's provenance (git revision, hwbc version, packages) over the identity the worker
        sent along (also the digest of uncommitted sources); [] if the same."""
        try:
            info = json.loads(res["run_json"])
        except (KeyError, TypeError, ValueError):
            return ["no readable run.json"]
        theirs = dict(res.get("identity") or {}) if isinstance(res.get("identity"), dict) else {}
        if isinstance(info, dict):
            theirs.update({k: info[k] for k in ("git_revision", "hwbc_version", "packages") if k in info})
        if not isinstance(theirs.get("packages"), dict):
            theirs["packages"] = {}
        return cluster.differences(self.identity, theirs)

    def _lose(self) -> None:
        self.lost += 1
        self.counts.lost += 1

    def _count(self, info: dict[str, Any], skipped: bool = False) -> None:
        self.counts.done += 1
        self.counts.skipped += skipped
        status = info.get("status")
        self.counts.fell += status == "fell"
        self.counts.failed += status == "error"


def _failed(p: Point, v: str, reason: str) -> dict[str, Any]:
    """A record for a task that raised in the worker: status error, empty statistics."""
    from hwbc_cli.results.provenance import of_this_process
    from hwbc_cli.results.store import scenario_hash
    from hwbc_cli.sweep.worker import summary_csv

    rev, packages = of_this_process()
    info = {"status": "error", "reason": reason, "t_end": None, "scenario": p.scenario.to_dict(),
            "overrides": list(p.scenario.overrides), "scenario_hash": scenario_hash(p.scenario), "variant": v,
            "robot": p.robot, "git_revision": rev, "packages": packages, "wall_time_s": float("nan")}  # fmt: skip
    return {
        "run_json": json.dumps(info),
        "summary_csv": summary_csv(None, p.scenario, v, info),
        "timeseries": None,
    }


def meta(spec: SweepSpec, revision: str, bs: Sequence[Base]) -> dict[str, Any]:
    """sweep.json: what the report needs without the sweep file (which may change or move)."""
    claims = {b.scenario.name: [c.to_dict() for c in b.scenario.claims] for b in bs}
    return {"sweep": spec.to_dict(), "text": spec.text, "git_revision": revision, "claims": claims,
            "bases": [{"scenario": b.scenario.name, "robot": b.scenario.robot, "file": str(b.file)} for b in bs]}  # fmt: skip


def plan(spec: SweepSpec) -> list[Point]:
    """Every point, resolved (SweepError before anything is written); bisect: the brackets' ends."""
    return points(spec, revision_identity())


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    security: Any = None,
    dashboard: bool = False,
    notify: Notify | None = None,
    planned: list[Point] | None = None,
    report: bool = True,
) -> SweepResult:
    """Run the sweep into `out` (see the module docstring) on a local cluster of `workers` processes
    (`dashboard`: with dask's dashboard, on 127.0.0.1) or on `scheduler`'s (`security`: a tls:// one's,
    cluster.security). Raises SweepInterrupted on Ctrl-C (the records so far written, the parquet
    rebuilt) and, before anything runs, WorkerMismatch if a worker runs other code, HwbcError if the
    cluster cannot be reached: then a folder this call created is removed again."""
    made = _missing(out)
    try:
        return _run_sweep(spec, out, workers=workers, scheduler=scheduler, security=security, dashboard=dashboard,
                          notify=notify, planned=planned, report=report)  # fmt: skip
    except HwbcError:
        if made and not (out / "points").exists():  # refused before anything ran: what it made goes
            _remove_made(out, made)
        raise


def _missing(folder: Path) -> list[Path]:
    """The folders of `folder`'s path that do not exist yet, deepest first."""
    out, p = [], Path(folder)
    while not p.exists() and not p.is_symlink() and p != p.parent:
        out.append(p)
        p = p.parent
    return out


def _remove_made(out: Path, made: list[Path]) -> None:
    """The lock file and sweep.json of a refused start, then the folders it created, if empty."""
    for name in (LOCK_FILE, "sweep.json"):
        with contextlib.suppress(OSError):
            (out / name).unlink()
    for d in made:
        try:
            d.rmdir()
        except OSError:
            return


def _run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    workers: int | None,
    scheduler: str | None,
    security: Any,
    dashboard: bool,
    notify: Notify | None,
    planned: list[Point] | None,
    report: bool,
) -> SweepResult:
    revision = revision_identity()
    pts = planned if planned is not None else points(spec, revision)
    bs = bases(spec)
    notify = notify or (lambda c: None)
    brackets: list[dict[str, Any]] = []
    with folder_lock(out), contextlib.ExitStack() as stack:
        records.check_links(out)  # a planted link is refused before anything is written
        text = json.dumps(meta(spec, revision, bs), indent=2, default=str) + "\n"
        write_atomic(out / "sweep.json", text, out)
        session = _Session(spec, out, revision, notify, stack, workers, scheduler, security, dashboard)
        try:
            if spec.bisect_axis is None:
                session.run([(p, v) for p in pts for v in p.variants(spec.variants)])
            else:
                brackets = _bisect(spec, bs, session, revision)
        except KeyboardInterrupt as exc:
            stack.close()  # the cluster first: nothing more comes back
            result = _finish(spec, out, session, brackets, report=False)
            raise SweepInterrupted(result, str(exc) or "SIGINT") from None
    return _finish(spec, out, session, brackets, report)


def _finish(
    spec: SweepSpec, out: Path, session: _Session, brackets: list[dict[str, Any]], report: bool
) -> SweepResult:
    table = records.table(out, spec.name, spec.to_dict()["axes"], session.keys)
    records.write_parquet(out, table)
    if brackets:
        write_atomic(out / "bisect.csv", pd.DataFrame(brackets).to_csv(index=False), out)
    if report:
        from hwbc_cli.sweep.report import write_report

        write_report(out)
    return SweepResult(out, table, session.counts, session.lost, brackets)


# -- bisect ---------------------------------------------------------------------------------------------


@dataclass
class Bracket:
    largest_ok: float | None  # the largest value seen ok (None: not even the low end)
    smallest_bad: float | None  # the smallest value seen not ok (None: not even the high end)
    runs: int = 0
    complete: bool = False  # False: a run was lost (no record), the search stopped short


Judge = Callable[[list[tuple[Hashable, float]]], dict[tuple[Hashable, float], bool | None]]


def bisect_search(
    keys: Sequence[Hashable], low: float, high: float, tol: float, judge: Judge
) -> dict[Hashable, Bracket]:
    """Per key, the largest x in [low, high] with judge ok, to within tol, assuming ok below a threshold
    and not ok above it. judge takes a batch of (key, x) and says ok (True), not (False) or unknown
    (None: that bracket stops, incomplete). One batch per step, every open bracket in it."""
    out = {k: Bracket(None, None) for k in keys}
    ends = judge([(k, x) for k in keys for x in (low, high)])
    open_: list[Hashable] = []
    for k in keys:
        b = out[k]
        b.runs = 2
        lo, hi = ends.get((k, low)), ends.get((k, high))
        if lo is None or hi is None:
            continue
        if not lo:
            b.smallest_bad, b.complete = low, True
        elif hi:
            b.largest_ok, b.complete = high, True
        else:
            b.largest_ok, b.smallest_bad = low, high
            open_.append(k)
    while open_:
        mids = {k: float(f"{(out[k].largest_ok + out[k].smallest_bad) / 2:.12g}") for k in open_}  # type: ignore[operator]
        res = judge([(k, x) for k, x in mids.items()])
        still = []
        for k in open_:
            b, x, ok = out[k], mids[k], res.get((k, mids[k]))
            b.runs += 1
            if ok is None:
                continue
            if ok:
                b.largest_ok = x
            else:
                b.smallest_bad = x
            if b.smallest_bad - b.largest_ok > tol:  # type: ignore[operator]
                still.append(k)
            else:
                b.complete = True
        open_ = still
    return out


def _bisect(spec: SweepSpec, bs: Sequence[Base], session: _Session, revision: str) -> list[dict[str, Any]]:
    axis = spec.bisect_axis
    assert axis is not None
    rows = [{k: v for k, (v, _) in r.items()} for r in grid_values(spec)]
    keys: list[tuple[int, int, str]] = []  # (base index, grid row, variant)
    for bi, b in enumerate(bs):
        for ri in range(len(rows)):
            keys += [(bi, ri, v) for v in (spec.variants or b.scenario.variants)]

    def judge(batch: list[tuple[Hashable, float]]) -> dict[tuple[Hashable, float], bool | None]:
        tasks, where = [], {}
        for key, x in batch:
            b_i, r_i, var = cast(tuple[int, int, str], key)
            p = resolve(
                spec, bs[b_i], {**rows[r_i], axis.name: x}, revision, group=group_key(bs[b_i], rows[r_i])
            )
            tasks.append((p, var))
            where[(key, x)] = (p.point_id, var)
        infos = session.run(tasks)
        return {kx: (None if infos.get(t) is None else infos[t].get("status") == "ok")  # type: ignore[union-attr]
                for kx, t in where.items()}  # fmt: skip

    found = bisect_search(keys, axis.low, axis.high, axis.tolerance, judge)
    out = []
    for key, br in found.items():
        bi, ri, v = cast(tuple[int, int, str], key)
        b = bs[bi]
        out.append({"scenario": b.scenario.name, "robot": b.scenario.robot, "group": group_key(b, rows[ri]),
                    **{k: json.dumps(x) for k, x in rows[ri].items()}, "variant": v, "axis": axis.name,
                    "largest_ok": _num(br.largest_ok), "smallest_failed": _num(br.smallest_bad),
                    "tolerance": axis.tolerance, "runs": br.runs, "complete": br.complete})  # fmt: skip
    return out


def _num(x: float | None) -> float:
    return math.nan if x is None else x
