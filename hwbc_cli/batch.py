"""Batches: many (scenario, variant) runs, one after the other or in spawned processes, with
progress reports, Ctrl-C / SIGTERM handling (running runs end `interrupted` with their data, queued
ones never start), and the summaries and figures rebuilt at the end."""

from __future__ import annotations

import functools
import logging
import signal
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .runner import RunRecord, finish_scenario, run
from .scenario import Scenario

log = logging.getLogger(__name__)


_WORKER: dict[str, Any] = {}  # in a pool process: the parent's progress queue and stop event


def _worker_init(log_level: int, progress_queue: Any, stop_event: Any) -> None:
    """Workers leave SIGINT/SIGTERM to the parent, which asks them to stop through the event; they
    log `level: message` lines to the shared stderr at the parent's level."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _WORKER.update(queue=progress_queue, stop=stop_event)
    handler = logging.StreamHandler()
    handler.setFormatter(_LowerLevelFormatter("%(levelname)s: %(message)s"))
    pkg = logging.getLogger("hwbc_cli")
    pkg.handlers, pkg.propagate = [handler], False
    pkg.setLevel(log_level)


class _LowerLevelFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return super().format(record).replace(record.levelname, record.levelname.lower(), 1)


def _worker(args: tuple[Scenario, str, Path, str | None]) -> RunRecord | None:
    """One run in a pool process; None (nothing touched) if the batch was stopped before it started."""
    scenario, variant, out, robot_name = args
    q, stop_event = _WORKER["queue"], _WORKER["stop"]
    if stop_event.is_set():
        return None
    key = f"{scenario.name}/{variant}"
    return run(scenario, variant, out, robot_name, lambda f: q.put((key, f)), stop_event.is_set)


def run_batch(
    jobs_list: list[tuple[Scenario, str]],
    out: Path,
    robot_name: str | None = None,
    jobs: int = 1,
    on_progress: Callable[[str, float], None] | None = None,
) -> list[RunRecord]:
    """Run (scenario, variant) pairs, `jobs` at a time in separate processes; then rebuild each
    scenario's summary and figure. on_progress(run key, fraction) is called in this process."""

    notify: Callable[[str, float], None] = on_progress or (lambda key, f: None)
    records: list[RunRecord] = []
    if jobs <= 1:
        try:
            for scenario, variant in jobs_list:
                key = f"{scenario.name}/{variant}"
                rec = run(scenario, variant, out, robot_name, progress=functools.partial(notify, key))
                records.append(rec)
                if rec.status == "interrupted":  # Ctrl-C / SIGTERM: keep what ran, start nothing new
                    break
        except KeyboardInterrupt:  # between two runs: nothing is half-done, start nothing new
            log.warning("interrupted between runs; the remaining runs are not started")
    else:
        records = _run_parallel(jobs_list, out, robot_name, jobs, notify)
    seen: dict[str, Scenario] = {}
    for scenario, _ in jobs_list:
        seen.setdefault(scenario.name, scenario)
    try:
        for scenario in seen.values():
            finish_scenario(scenario, out)
    except KeyboardInterrupt:  # summaries are rebuilt from the variant folders by the next run
        log.warning("interrupted while writing summaries and figures; the run folders are complete")
    return records


def _run_parallel(
    jobs_list: list[tuple[Scenario, str]],
    out: Path,
    robot_name: str | None,
    jobs: int,
    notify: Callable[[str, float], None],
) -> list[RunRecord]:
    """Runs in `jobs` spawned processes. SIGINT / SIGTERM to this process set the stop event: the
    running runs end `interrupted` with their data, the queued ones never start."""
    import multiprocessing as mp
    import queue as queue_mod
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context("spawn")
    q, stop_event = ctx.Queue(), ctx.Event()
    signals: list[int] = []
    main_thread = threading.current_thread() is threading.main_thread()
    old = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)} if main_thread else {}
    # While the workers start, SIGINT is ignored: they inherit that, so a Ctrl-C to the process
    # group cannot kill one before _worker_init. Afterwards a signal only sets a flag (no exception
    # in the middle of a queue operation); the loop below turns it into the stop event.
    if main_thread:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        level = logging.getLogger("hwbc_cli").getEffectiveLevel()
        pool = ProcessPoolExecutor(
            max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(level, q, stop_event)
        )
        futures = [pool.submit(_worker, (s, v, out, robot_name)) for s, v in jobs_list]
    finally:
        if main_thread:
            for sig in old:
                signal.signal(sig, lambda signum, frame: signals.append(signum))
    records: list[RunRecord] = []
    try:
        with pool:
            while not all(f.done() for f in futures):
                if signals and not stop_event.is_set():
                    log.warning("interrupted: stopping the running runs, starting no new one")
                    stop_event.set()
                    for f in futures:
                        f.cancel()
                try:
                    notify(*q.get(timeout=0.2))
                except queue_mod.Empty:
                    pass
            while True:
                try:
                    notify(*q.get_nowait())
                except queue_mod.Empty:
                    break
            for (scenario, variant), f in zip(jobs_list, futures, strict=True):
                if f.cancelled():
                    continue
                try:
                    rec = f.result()
                except Exception as exc:  # the worker process itself died: still one record per run
                    log.error("run %s/%s: worker failed: %s", scenario.name, variant, exc)
                    rec = RunRecord(scenario.name, variant, "error",
                                    f"worker failed: {type(exc).__name__}: {exc}", out / scenario.name / variant)  # fmt: skip
                if rec is not None:
                    records.append(rec)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return records
