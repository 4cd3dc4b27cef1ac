"""The local process-pool executor: jobs in spawned processes, progress reports through a queue,
Ctrl-C / SIGTERM handling (running runs end `interrupted` with their data, queued ones never start)."""

from __future__ import annotations

import logging
import multiprocessing as mp
import queue as queue_mod
import signal
import threading
import time
from collections.abc import Sequence
from concurrent.futures import Future
from concurrent.futures import ProcessPoolExecutor as _Pool
from pathlib import Path
from typing import Any

from hwbc_cli.errors import stop_signals
from hwbc_cli.results.store import ResultsStore, RunRecord
from hwbc_cli.run.job import Job, Notify, run_job

log = logging.getLogger(__name__)
_WORKER: dict[str, Any] = {}  # in a pool process: the parent's progress queue and stop event


def _worker_init(log_level: int, progress_queue: Any, stop_event: Any) -> None:
    """Workers leave SIGINT/SIGTERM to the parent, which asks them to stop through the event; they
    log `level: message` lines to the shared stderr at the parent's level."""
    for sig in stop_signals():
        signal.signal(sig, signal.SIG_IGN)
    _WORKER.update(queue=progress_queue, stop=stop_event)
    handler = logging.StreamHandler()
    handler.setFormatter(_LowerLevelFormatter("%(levelname)s: %(message)s"))
    pkg = logging.getLogger("hwbc_cli")
    pkg.handlers, pkg.propagate = [handler], False
    pkg.setLevel(log_level)


class _LowerLevelFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return super().format(record).replace(record.levelname, record.levelname.lower(), 1)


def _worker(job: Job, out: Path) -> RunRecord | None:
    """One run in a pool process; None (nothing touched) if the batch was stopped before it started."""
    q, stop_event = _WORKER["queue"], _WORKER["stop"]
    if stop_event.is_set():
        return None
    return run_job(job, out, lambda f: q.put((job.key, f)), stop_event.is_set)


class ProcessPoolExecutor:
    """`jobs` spawned processes on this machine. SIGINT / SIGTERM / SIGHUP to this process set the stop
    event: the running runs end `interrupted` with their data, the queued ones never start."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs

    def run(self, jobs: Sequence[Job], out: Path, notify: Notify) -> list[RunRecord]:
        ctx = mp.get_context("spawn")
        q, stop_event = ctx.Queue(), ctx.Event()
        signals: list[int] = []
        main_thread = threading.current_thread() is threading.main_thread()
        old = {sig: signal.getsignal(sig) for sig in stop_signals()} if main_thread else {}
        # While the workers start, SIGINT is ignored: they inherit that, so a Ctrl-C to the process
        # group cannot kill one before _worker_init. Afterwards a signal only sets a flag (no exception
        # in the middle of a queue operation); _wait turns it into the stop event.
        if main_thread:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            level = logging.getLogger("hwbc_cli").getEffectiveLevel()
            pool = _Pool(max_workers=self.jobs, mp_context=ctx, initializer=_worker_init,
                         initargs=(level, q, stop_event))  # fmt: skip
            futures = [pool.submit(_worker, job, out) for job in jobs]
        finally:
            if main_thread:
                for sig in old:
                    signal.signal(sig, lambda signum, frame: signals.append(signum))
        since = time.time()
        try:
            with pool:  # leaving it waits for every worker process, also those of a broken pool
                _wait(futures, q, stop_event, signals, notify)
            return _collect(jobs, futures, out, since)
        finally:
            for sig, handler in old.items():
                signal.signal(sig, handler)


def _wait(futures: list[Future], q: Any, stop_event: Any, signals: list[int], notify: Notify) -> None:
    """Relay progress until every future is done; on a signal, stop the batch."""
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


def _collect(jobs: Sequence[Job], futures: list[Future], out: Path, since: float) -> list[RunRecord]:
    """One record per job that ran. When a worker process died (the OOM killer, a SIGKILL), the pool
    breaks and every future fails alike: each run is then reported from what it wrote (a run that
    finished is `ok` or `fell` as on disk, the killed one `interrupted`), and a run that never started
    in this batch is `error`, 'not started', so a rerun completes it."""
    records: list[RunRecord] = []
    store = ResultsStore(out)
    for job, f in zip(jobs, futures, strict=True):
        if f.cancelled():
            continue
        try:
            rec = f.result()
        except Exception as exc:  # the pool broke: a worker process died
            rec = store.recorded(job.scenario.name, job.variant, since)
            if rec is None:
                why = f"not started: the process pool broke ({type(exc).__name__}: a worker process died, "
                rec = RunRecord(job.scenario.name, job.variant, "error", why + "e.g. out of memory); rerun it",
                                store.run_dir(job.scenario.name, job.variant))  # fmt: skip
            if rec.status != "ok":
                log.error("run %s: %s: %s", job.key, rec.status, rec.reason)
        if rec is not None:
            records.append(rec)
    return records
