"""What a dask worker runs for one point × variant.

The client resolves the Scenario (a frozen, picklable dataclass) and submits it; here it runs with
the library's own `run_job` (the code `hwbc run` runs) into a temporary folder, the summary rows are
computed from the time series exactly as `ResultsStore.finish` computes summary.csv (same function,
same 9-digit format), and a small record goes back: run.json's text, the summary rows as CSV text
and, on request, the time series' bytes. The temporary folder is deleted, so a worker needs no
shared filesystem with the client, and a worker killed mid-run leaves nothing the sweep reads.

Runs inside a worker process (threads_per_worker=1: one run at a time per process); imports of the
heavy modules happen on the first task and stay.
"""

from __future__ import annotations

import io
import json
import logging
import os
import shutil
import socket
import tempfile
import time
from pathlib import Path
from typing import Any

from hwbc_cli.experiment.scenario import Scenario


def identity() -> dict[str, Any]:
    """What the client compares across workers before it submits anything, and on every record a
    worker returns: the code (git revision, the digest of uncommitted sources) and packages."""
    from hwbc_cli import __version__
    from hwbc_cli.results import provenance

    revision, packages = provenance.of_this_process()
    return {"git_revision": revision, "source": provenance.source_of_this_process(), "packages": dict(packages),
            "hwbc_version": __version__, "host": socket.gethostname(), "pid": os.getpid()}  # fmt: skip


def summary_csv(timeseries: Path | None, scenario: Scenario, variant: str, info: dict[str, Any]) -> str:
    """The run's summary.csv rows, made by the maker of summary.csv (results/store.py summary_rows),
    in its format: a sweep point's rows are those `hwbc run` writes for the same scenario."""
    from hwbc_cli.results.store import summary_columns, summary_rows
    from hwbc_cli.results.timeseries import FLOAT_FORMAT, read_timeseries

    df = None
    if timeseries is not None and timeseries.is_file():
        df = read_timeseries(timeseries, summary_columns(scenario))
    buf = io.StringIO()
    summary_rows(scenario, variant, df, info).to_csv(buf, index=False, float_format=FLOAT_FORMAT)
    return buf.getvalue()


def run_task(scenario: Scenario, variant: str, keep_timeseries: bool = False) -> dict[str, Any]:
    """Run one point × variant here; return {run_json, summary_csv, timeseries (bytes or None),
    worker, elapsed_s}. Never raises for a run that falls or fails (its status says so)."""
    from hwbc_cli.run.job import Job, run_job

    # the run's warnings (a joint near its limit) are in its record; on a worker's stderr, for
    # hundreds of points, they only drown the errors
    logging.getLogger("hwbc_cli").setLevel(logging.ERROR)
    t0 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="hwbc-sweep-"))
    try:
        rec = run_job(Job(scenario, variant), tmp)
        info_path = rec.folder / "run.json"
        text = info_path.read_text() if info_path.is_file() else json.dumps(
            {"status": rec.status, "reason": rec.reason})  # fmt: skip
        info = json.loads(text)
        ts = rec.folder / "timeseries.csv"
        summary = summary_csv(ts if ts.is_file() else None, scenario, variant, info)
        data = ts.read_bytes() if keep_timeseries and ts.is_file() else None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"run_json": text, "summary_csv": summary, "timeseries": data, "identity": identity(),
            "worker": f"{socket.gethostname()}-{os.getpid()}", "elapsed_s": time.perf_counter() - t0}  # fmt: skip
