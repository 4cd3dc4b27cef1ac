"""The executor interface and the serial executor; `run_batch` runs any executor and then rebuilds
the summaries. A distributed executor (Dask, issue "Sweeps") implements `Executor.run` the same way:
run `run_job` for each job somewhere, report progress, honour a stop, return one record per job run.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

from hwbc_cli.errors import HwbcError
from hwbc_cli.experiment.loop import LOG_EVERY
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.results.lock import folder_lock
from hwbc_cli.results.store import ResultsStore, RunRecord
from hwbc_cli.run.job import Job, Notify, run_job
from hwbc_cli.run.pool import ProcessPoolExecutor

log = logging.getLogger(__name__)


class Executor(Protocol):
    def run(self, jobs: Sequence[Job], out: Path, notify: Notify) -> list[RunRecord]:
        """Run the jobs; the records of those that ran (Ctrl-C / SIGTERM: the running ones end
        `interrupted` with their data, the queued ones never start and have no record)."""
        ...


class SerialExecutor:
    """One job after the other in this process."""

    def run(self, jobs: Sequence[Job], out: Path, notify: Notify) -> list[RunRecord]:
        records: list[RunRecord] = []
        try:
            for job in jobs:
                rec = run_job(job, out, progress=functools.partial(notify, job.key))
                records.append(rec)
                if rec.status == "interrupted":  # Ctrl-C / SIGTERM: keep what ran, start nothing new
                    break
        except KeyboardInterrupt:  # between two runs: nothing is half-done, start nothing new
            log.warning("interrupted between runs; the remaining runs are not started")
        return records


def executor_for(jobs: int) -> Executor:
    """The serial executor for one job at a time, else the local process pool."""
    return SerialExecutor() if jobs <= 1 else ProcessPoolExecutor(jobs)


class BatchInterrupted(KeyboardInterrupt):
    """Ctrl-C / SIGTERM while the summaries and figures were rebuilt: the runs' records are in
    `records`; every summary.csv and figure is complete or absent (the next run rebuilds it)."""

    def __init__(self, records: list[RunRecord], why: str) -> None:
        super().__init__(why)
        self.records = records


def run_batch(
    jobs: Sequence[Job] | Sequence[tuple],
    out: Path,
    executor: Executor | int = 1,
    on_progress: Notify | None = None,
) -> list[RunRecord]:
    """Run the jobs ((scenario, variant) pairs or Jobs) with the executor (or a job count: serial for
    1, the local process pool otherwise), then rebuild each scenario's summary and figure.

    Holds the folder's lock throughout (results/lock.py: FolderBusy if another process writes it).
    An interruption while the summaries are rebuilt raises BatchInterrupted; a summary that could not
    be written (a full disk) raises SummariesFailed once every scenario was tried."""
    todo = [j if isinstance(j, Job) else Job(*j) for j in jobs]
    _warn_if_large(todo)
    ex = executor_for(executor) if isinstance(executor, int) else executor
    with folder_lock(out):
        store = ResultsStore(out)
        for j in todo:  # a link planted in the folder is refused before any run starts
            store.check_run_dir(j.scenario.name, j.variant)
        records = ex.run(todo, out, on_progress or (lambda key, f: None))
        scenarios = {j.scenario.name: j.scenario for j in reversed(todo)}  # the first of each name
        name, problems = "", []
        try:
            for name in dict.fromkeys(j.scenario.name for j in todo):
                if why := _finish(store, scenarios[name]):
                    problems.append(f"{name}: no summary and figures: {why}")
        except KeyboardInterrupt as exc:
            store.discard_summary(name)  # no summary without its figures, or figures without it
            log.warning("interrupted while writing the summaries and figures; the run folders are complete")
            raise BatchInterrupted(records, str(exc) or "SIGINT") from None
    if problems:
        raise SummariesFailed(records, problems)
    return records


# A logged row of TORO's time series is ~2.1 kB of text (160 columns; Talos' ~2.3 kB): ~0.42 MB per
# simulated second at 200 Hz. A run whose series would pass LARGE_SERIES bytes is announced.
ROW_BYTES = 2100
LARGE_SERIES = 1 << 30


def _warn_if_large(jobs: Sequence[Job]) -> None:
    for job in {j.scenario.name: j for j in jobs}.values():
        s = job.scenario
        size = (s.settle_time + s.duration) * (1000 / LOG_EVERY) * ROW_BYTES
        if size > LARGE_SERIES:
            runs = sum(j.scenario.name == s.name for j in jobs)
            log.warning("%s: %g simulated s (settle_time + duration) write about %.1f GB of time series per "
                        "run (%d of them here); make sure the disk holds it", s.name, s.settle_time + s.duration,
                        size / 1e9, runs)  # fmt: skip


class SummariesFailed(HwbcError):
    """A scenario's summary and figures could not be written (each problem one line, logged as it
    happened); the runs' records are in `records`, the run folders are complete."""

    def __init__(self, records: list[RunRecord], problems: list[str]) -> None:
        super().__init__(*problems)
        self.records = records


def _finish(store: ResultsStore, scenario: Scenario) -> str:
    """One scenario's summary and figure; a failure is one line (no summary then), the batch goes on.
    Returns why it failed ("" if it did not)."""
    try:
        store.finish(scenario)
    except Exception as exc:  # a full disk, or a run folder that cannot be read back (damaged by hand)
        store.discard_summary(scenario.name)
        why = (
            f"{exc.filename}: {exc.strerror}" if isinstance(exc, OSError) else f"{type(exc).__name__}: {exc}"
        )
        log.error("%s: no summary and figures: %s", scenario.name, why)
        return why
    return ""
