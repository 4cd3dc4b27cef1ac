"""One job: a (scenario, variant) pair run and written. Every executor runs exactly this."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hwbc_cli.experiment.loop import Progress, simulate
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.results.store import ResultsStore, RunRecord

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
    """Clear the job's folder, simulate, write the outcome."""
    store = ResultsStore(out)
    store.begin(job.scenario, job.variant)
    return store.write(simulate(job.scenario, job.variant, progress, stop))
