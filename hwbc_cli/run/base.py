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


def run_batch(
    jobs: Sequence[Job] | Sequence[tuple],
    out: Path,
    executor: Executor | int = 1,
    on_progress: Notify | None = None,
) -> list[RunRecord]:
    """Run the jobs ((scenario, variant) pairs or Jobs) with the executor (or a job count: serial for
    1, the local process pool otherwise), then rebuild each scenario's summary and figure."""
    todo = [j if isinstance(j, Job) else Job(*j) for j in jobs]
    ex = executor_for(executor) if isinstance(executor, int) else executor
    records = ex.run(todo, out, on_progress or (lambda key, f: None))
    store = ResultsStore(out)
    scenarios = {j.scenario.name: j.scenario for j in reversed(todo)}  # the first of each name
    try:
        for name in dict.fromkeys(j.scenario.name for j in todo):
            store.finish(scenarios[name])
    except KeyboardInterrupt:  # summaries are rebuilt from the variant folders by the next run
        log.warning("interrupted while writing summaries and figures; the run folders are complete")
    return records
