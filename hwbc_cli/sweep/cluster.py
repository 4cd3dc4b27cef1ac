"""The dask.distributed cluster a sweep runs on, and the check that every worker runs the same code.

Default: a LocalCluster of N worker processes with one thread each (a run is single-threaded numba
and MuJoCo; one run per core). `--scheduler tcp://HOST:8786`: an existing cluster, started with
`dask scheduler` and `dask worker tcp://HOST:8786 --nthreads 1` on machines where hwbc is installed
at the same revision.

Results of two code revisions or package sets would mix in one table without anyone noticing, so
before anything is submitted every worker reports `worker.identity()` (the git revision and package
versions its runs would record, hwbc_cli.results.provenance.of_this_process) and the sweep refuses
to start if any differs from the client's: one line naming the worker and what differs. A worker
that joins later is caught by the same comparison on each run.json it returns (runner.py).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import Any

from hwbc_cli.errors import HwbcError
from hwbc_cli.sweep.worker import identity

log = logging.getLogger(__name__)
CONNECT_TIMEOUT = 30  # s: to reach a scheduler, and for its first worker
THREAD_VARIABLES = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class WorkerMismatch(HwbcError):
    """A worker runs other code than the client (another git revision, other package versions)."""


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


@contextlib.contextmanager
def connect(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A dask Client: on `scheduler`'s cluster, or on a LocalCluster of `workers` processes (default:
    the cores), closed (the local one shut down) when the block ends, however it ends."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise HwbcError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            try:
                client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
            except TimeoutError:
                raise HwbcError(f"--scheduler {scheduler}: no worker joined within {CONNECT_TIMEOUT} s "
                                f"(start some: dask worker {scheduler} --nthreads 1)") from None  # fmt: skip
            yield client
        finally:
            client.close()
        return
    for k, v in THREAD_VARIABLES.items():  # the worker processes inherit them: one thread per run
        os.environ.setdefault(k, v)
    n = workers or default_workers()
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)  # fmt: skip
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def differences(mine: dict[str, Any], theirs: dict[str, Any]) -> list[str]:
    """What differs between two identities, as `what there vs here`."""
    out = []
    if theirs.get("git_revision") != mine["git_revision"]:
        out.append(f"git revision {theirs.get('git_revision')} (here {mine['git_revision']})")
    if theirs.get("hwbc_version") != mine["hwbc_version"]:
        out.append(f"hwbc {theirs.get('hwbc_version')} (here {mine['hwbc_version']})")
    pk, mk = theirs.get("packages", {}), mine["packages"]
    for name in sorted(set(pk) | set(mk)):
        if pk.get(name) != mk.get(name):
            out.append(f"{name} {pk.get(name, 'missing')} (here {mk.get(name, 'missing')})")
    return out


def check_workers(client: Any) -> dict[str, dict[str, Any]]:
    """Every worker's identity; WorkerMismatch (one line per differing worker) if one runs other code."""
    mine = identity()
    found = client.run(identity)
    if not found:
        raise HwbcError("the cluster has no workers")
    bad = []
    for addr, theirs in sorted(found.items()):
        diff = differences(mine, theirs)
        if diff:
            bad.append(f"worker {addr} (host {theirs.get('host')}, pid {theirs.get('pid')}) runs other code: "
                       f"{'; '.join(diff)}; results would mix: start it from the same checkout")  # fmt: skip
    if bad:
        raise WorkerMismatch(*bad)
    return found
