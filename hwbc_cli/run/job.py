"""One job: a (scenario, variant) pair run and written. Every executor runs exactly this."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hwbc_cli.experiment.loop import Progress, simulate
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.results.store import ResultsStore, RunRecord

log = logging.getLogger(__name__)
Notify = Callable[[str, float], None]  # (job key, fraction done), called in the calling process


@dataclass(frozen=True)
class Job:
    scenario: Scenario
    variant: str

    @property
    def key(self) -> str:
        return f"{self.scenario.name}/{self.variant}"


def run_job(
    job: Job, out: Path, progress: Progress | None = None, stop: Callable[[], bool] | None = None
) -> RunRecord:
    """Clear the job's folder, simulate with the time series streamed to it, write the outcome.

    A filesystem error (a full disk, the folder gone) ends this job `error` with a one-line reason;
    what was written before stays."""
    store = ResultsStore(out)
    try:
        sink = store.begin(job.scenario, job.variant)
    except OSError as exc:
        return _unwritable(store, job, "cannot start the run", exc)
    outcome = simulate(job.scenario, job.variant, progress, stop, sink)
    try:
        return store.write(outcome)
    except OSError as exc:
        return _unwritable(store, job, f"{outcome.status} ({outcome.reason}), but cannot record it", exc)


def _unwritable(store: ResultsStore, job: Job, what: str, exc: OSError) -> RunRecord:
    reason = f"{what}: {exc.filename or store.root}: {exc.strerror}"
    log.error("%s: %s", job.key, reason)
    return RunRecord(
        job.scenario.name, job.variant, "error", reason, store.run_dir(job.scenario.name, job.variant)
    )
