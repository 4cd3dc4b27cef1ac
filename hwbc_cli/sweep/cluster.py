"""The dask.distributed cluster a sweep runs on, and the check that every worker runs the same code.

Default: a LocalCluster of N worker processes with one thread each (a run is single-threaded numba
and MuJoCo; one run per core). `--scheduler tcp://HOST:8786`: an existing cluster, started with
`dask scheduler` and `dask worker tcp://HOST:8786 --nthreads 1` on machines where hwbc is installed
at the same revision.

Results of two code revisions or package sets would mix in one table without anyone noticing, so
before anything is submitted every worker reports `worker.identity()` (the git revision, the digest
of uncommitted sources and the package versions its runs would record, hwbc_cli.results.provenance)
and the sweep refuses to start if any differs from the client's: one line naming the worker and what
differs. A worker that joins later is caught by the same comparison on every record it returns (its
run.json's provenance and identity, runner.py): not recorded, and the sweep exits 1.

What listens: the local cluster binds 127.0.0.1 only (scheduler, workers, nannies and the HTTP
servers dask always starts), with no dashboard unless asked for (`--dashboard`: on 127.0.0.1 too) and
the scheduler's HTTP pages (logs, call stacks) cut down to /health. A dask scheduler runs whatever a
client submits and this client unpickles what workers return, so an external cluster is trusted
code: `tls://` with certificates (`security`, require_encryption) or an SSH tunnel (README). Its
workers ignore SIGINT: the client stops them, and a Ctrl-C at the terminal (which signals the whole
process group) would otherwise print a traceback from each.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hwbc_cli.errors import HwbcError
from hwbc_cli.sweep.worker import identity

log = logging.getLogger(__name__)
CONNECT_TIMEOUT = 5  # s: to reach a scheduler (also how long a lost one is waited for: its futures are gone)
WORKER_TIMEOUT = 30  # s: for the first worker of an external cluster
LOOPBACK = "127.0.0.1"
_ADDRESS_RE = re.compile(
    r"(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.-]{0,252}):([0-9]{1,5})\Z"
)
THREAD_VARIABLES = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class WorkerMismatch(HwbcError):
    """A worker runs other code than the client (another git revision, other package versions)."""


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def scheduler_address(text: str) -> str:
    """`--scheduler`: tcp://HOST:PORT or tls://HOST:PORT (HOST:PORT alone is tcp), as dask reads it;
    HwbcError (one line) for anything else."""
    m = _ADDRESS_RE.match(text)
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise HwbcError(f"--scheduler {text[:80]!r}: expected tcp://HOST:PORT or tls://HOST:PORT with a port in "
                        "1 .. 65535 (e.g. tls://10.0.0.5:8786)")  # fmt: skip
    return f"{m.group(1) or 'tcp'}://{m.group(2)}:{int(m.group(3))}"


def security(address: str | None, ca_file: Path | None, cert: Path | None, key: Path | None) -> Any:
    """The dask Security of `--scheduler tls://...` with `--tls-ca-file`, `--tls-cert` and `--tls-key`
    (encryption required), None for tcp:// or the local cluster; HwbcError (one line) if the options
    do not fit the address or a file is missing or not a certificate or key."""
    given = {"--tls-ca-file": ca_file, "--tls-cert": cert, "--tls-key": key}
    tls = address is not None and address.startswith("tls://")
    if not tls:
        if any(v is not None for v in given.values()):
            used = ", ".join(k for k, v in given.items() if v is not None)
            raise HwbcError(f"{used}: only with --scheduler tls://HOST:PORT (a TLS cluster)")
        return None
    missing = [k for k, v in given.items() if v is None and k != "--tls-key"]
    if missing:
        raise HwbcError(f"--scheduler {address}: a TLS cluster needs {' and '.join(missing)} (and --tls-key unless "
                        "the certificate file holds the key); see the README's multi-machine sweeps")  # fmt: skip
    for k, v in given.items():
        if v is not None and not Path(v).is_file():
            raise HwbcError(f"{k} {v}: {'no such file' if not Path(v).exists() else 'not a file'}")
    import ssl

    from distributed.security import Security

    sec = Security(tls_ca_file=str(ca_file), tls_client_cert=str(cert), tls_client_key=str(key) if key else None,
                   require_encryption=True)  # fmt: skip
    try:
        sec.get_connection_args("client")  # reads the files: a bad one is named now, not as a timeout later
    except (ssl.SSLError, OSError, ValueError) as exc:
        raise HwbcError(
            f"--tls-ca-file/--tls-cert/--tls-key: unusable ({type(exc).__name__}: {exc})"
        ) from None
    return sec


@contextlib.contextmanager
def connect(
    workers: int | None = None, scheduler: str | None = None, *, sec: Any = None, dashboard: bool = False
) -> Iterator[Any]:
    """A dask Client: on `scheduler`'s cluster (with `sec`, the Security of a tls:// one), or on a
    LocalCluster of `workers` processes (default: the cores) bound to 127.0.0.1, with a dashboard
    (on 127.0.0.1) only if asked for; closed (the local one shut down) when the block ends, however
    it ends."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        address = scheduler_address(scheduler)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT, security=sec)
        except (OSError, TimeoutError) as exc:
            raise HwbcError(f"--scheduler {address}: cannot connect within {CONNECT_TIMEOUT} s ({_short(exc)}): is "
                            "a dask scheduler running there (and the TLS options right for it)?") from None  # fmt: skip
        try:
            try:
                client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
            except TimeoutError:
                raise HwbcError(f"--scheduler {address}: no worker joined within {WORKER_TIMEOUT} s "
                                f"(start some: dask worker {address} --nthreads 1)") from None  # fmt: skip
            yield client
        finally:
            client.close()
        return
    for k, v in THREAD_VARIABLES.items():  # the worker processes inherit them: one thread per run
        os.environ.setdefault(k, v)
    n = workers or default_workers()
    # without the dashboard, the scheduler's HTTP server (dask always starts one) serves /health alone
    routes = {} if dashboard else {"distributed.scheduler.http.routes": ["distributed.http.health"]}
    with dask.config.set(routes), _workers_ignore_sigint():
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host=LOOPBACK,
                               dashboard_address=f"{LOOPBACK}:0" if dashboard else None,
                               scheduler_kwargs={"dashboard_address": f"{LOOPBACK}:0"},  # not 8787: any free port
                               silence_logs=logging.ERROR)  # fmt: skip
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


@contextlib.contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """SIGINT ignored while the local worker processes are started: they inherit that (Python keeps
    an ignored SIGINT ignored), so a Ctrl-C at the terminal, which reaches the whole process group,
    stops the client alone and the client shuts them down. (A Ctrl-C in those seconds is lost.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 160 else text[:157] + "..."


def differences(mine: dict[str, Any], theirs: dict[str, Any]) -> list[str]:
    """What differs between two identities, as `what there vs here`."""
    out = []
    if theirs.get("git_revision") != mine["git_revision"]:
        out.append(f"git revision {theirs.get('git_revision')} (here {mine['git_revision']})")
    if theirs.get("source", "") != mine.get("source", ""):
        out.append(
            f"uncommitted changes {theirs.get('source') or 'none'} (here {mine.get('source') or 'none'})"
        )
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
