"""A sweep that cannot be turned against its user and says the truth when the cluster fails (issue 29):
what listens while it runs (the local cluster on 127.0.0.1 only; an external TLS cluster started as the
README says, on loopback too), a lost scheduler (exit 1, `lost`, never `error`), a sweep too large
for the cap (refused at once), Ctrl-C (no worker tracebacks), bad `--scheduler` and TLS options and
YAML tags (one line, exit 2) and a refused start (nothing left behind). Real dask, real runs."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
from helpers import HWBC, ROOT, SMALL_SWEEP, hwbc, stop_processes

from hwbc_cli.sweep.cluster import connect
from hwbc_cli.sweep.spec import SweepError, load_sweep, points

BIN = Path(sys.executable).parent
SMALL = SMALL_SWEEP
LOOPBACK = ("127.0.0.1", "::1")


def sweep_file(tmp_path: Path, values: str = "[0.5, 1.0, 1.5, 2.0]", text: str = SMALL) -> Path:
    path = tmp_path / "sw.yaml"
    path.write_text(text.replace("VALUES", values))
    return path


# -- what listens: /proc/net/tcp{,6} sockets in LISTEN held by a process tree --------------------------


def _tree(root: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = set(), [root]
    while todo:
        pid = todo.pop()
        if pid not in out:
            out.add(pid)
            todo += children.get(pid, [])
    return out


def _socket_inodes(pids: set[int]) -> set[str]:
    out = set()
    for pid in pids:
        try:
            fds = list(Path(f"/proc/{pid}/fd").iterdir())
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                out.add(target[len("socket:[") : -1])
    return out


def _address(hexaddr: str) -> tuple[str, int]:
    host, port = hexaddr.split(":")
    raw = bytes.fromhex(host)
    if len(raw) == 4:
        ip = socket.inet_ntop(socket.AF_INET, raw[::-1])
    else:  # four 32-bit words, each in host (little-endian) order
        ip = socket.inet_ntop(socket.AF_INET6, b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4)))
    return ip, int(port, 16)


def listening(*roots: int) -> list[tuple[str, int]]:
    """(address, port) of every TCP socket in LISTEN state held by the processes under roots."""
    inodes = _socket_inodes(set().union(*(_tree(r) for r in roots)))
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A" and f[9] in inodes:
                found.append(_address(f[1]))
    return found


def _http_addresses(dask_scheduler) -> list[tuple[str, int]]:
    return [s.getsockname()[:2] for s in dask_scheduler.http_server._sockets.values()]


def _get(host: str, port: int, path: str) -> int:
    try:
        return urllib.request.urlopen(f"http://{host}:{port}{path}", timeout=10).status
    except urllib.error.HTTPError as e:
        return e.code


@pytest.mark.parametrize("dashboard", [False, True])
def test_the_local_cluster_listens_on_loopback_only(dashboard):
    """What `hwbc sweep` starts (cluster.connect: scheduler, nannies, workers, their HTTP servers):
    every listening socket of this process and its children is on 127.0.0.1; without the dashboard
    the scheduler's HTTP server (dask always starts one) serves /health and not its logs."""
    with connect(workers=2, dashboard=dashboard) as client:
        found = listening(os.getpid())
        link = client.dashboard_link
        (host, port), *_ = client.run_on_scheduler(_http_addresses)
        pages = {p: _get(host, port, p) for p in ("/health", "/info/main/logs.html", "/json/identity.json")}
    assert len(found) >= 5, found  # scheduler + its HTTP server + 2 nannies + 2 workers (+ their HTTP)
    assert [a for a in found if a[0] not in LOOPBACK] == [], found
    if dashboard:
        assert link.startswith("http://127.0.0.1:"), link
    else:
        assert pages == {"/health": 200, "/info/main/logs.html": 404, "/json/identity.json": 404}, pages


# -- an external cluster: TLS, a lost scheduler ----------------------------------------------------------


def _wait_address(scheduler_file: Path, proc: subprocess.Popen) -> str:
    for _ in range(300):
        if scheduler_file.is_file():
            try:
                return json.loads(scheduler_file.read_text())["address"]
            except (ValueError, KeyError):
                pass
        assert proc.poll() is None, "the scheduler exited"
        time.sleep(0.1)
    raise AssertionError("no scheduler address")


@pytest.fixture
def external(tmp_path) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """`dask scheduler` and one `dask worker` on 127.0.0.1 (tcp), as separate processes; stopped after."""
    d = tmp_path / "dask"
    d.mkdir()
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    io = {"cwd": d, "env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    sched = subprocess.Popen([BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                              "--dashboard-address", "127.0.0.1:0", "--scheduler-file", d / "s.json"], **io)  # fmt: skip
    procs = [sched]
    try:
        address = _wait_address(d / "s.json", sched)
        procs.append(subprocess.Popen([BIN / "dask", "worker", address, "--nthreads", "1", "--no-dashboard",
                                       "--dashboard-address", "127.0.0.1:0", "--host", "127.0.0.1"], **io))  # fmt: skip
        yield address, procs
    finally:
        stop_processes(procs)


@pytest.mark.slow
def test_losing_the_scheduler_mid_sweep_exits_1_and_the_runs_count_as_lost(tmp_path, external):
    """The scheduler is SIGKILLed after the first record: the runs in flight are lost to the cluster,
    not failed runs: exit 1 with "rerun", parquet status `lost`, report.md says so; a rerun (on a
    local cluster) completes the sweep with exit 0."""
    address, procs = external
    deadline, found = time.monotonic() + 60, []
    while len(found) < 5 and time.monotonic() < deadline:  # scheduler, its HTTP, nanny, worker, its HTTP
        time.sleep(0.2)
        found = listening(*(p.pid for p in procs))  # the README's tunnel recipe: nothing beyond loopback
    assert len(found) >= 5 and [a for a in found if a[0] not in LOOPBACK] == [], found
    out = tmp_path / "out"
    f = sweep_file(tmp_path)
    client = subprocess.Popen([*HWBC, "sweep", str(f), "--scheduler", address, "--out", str(out), "--quiet"],
                              cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not list(out.glob("points/*/*/run.json")) and time.monotonic() < deadline:
            time.sleep(0.05)
        procs[0].send_signal(signal.SIGKILL)
        _, err = client.communicate(timeout=120)
    finally:
        if client.poll() is None:
            client.kill()
    assert client.returncode == 1, err
    assert "lost to the cluster" in err and "rerun the same command" in err and "Traceback" not in err, err
    df = pd.read_parquet(out / "sweep.parquet").drop_duplicates("point_id")
    assert "error" not in set(df["status"]) and "lost" in set(df["status"]), df[["point_id", "status"]]
    line = next(x for x in (out / "report.md").read_text().splitlines() if " runs (" in x)
    assert "lost to the cluster (rerun to complete)" in line and "error" not in line, line
    lost = [json.loads(p.read_text()) for p in out.glob("points/*/*/run.json")]
    assert all(r["sweep"].get("retry") for r in lost if r["status"] == "error")
    again = hwbc("sweep", str(f), "--out", str(out), "--workers", "1", "--quiet")
    assert again.returncode == 0, again.stderr
    done = pd.read_parquet(out / "sweep.parquet").drop_duplicates("point_id")
    assert len(done) == 4 and set(done["status"]) == {"ok"}


def _certificates(d: Path) -> dict[str, Path]:
    """A CA and a certificate it signs, made with the README's openssl commands."""
    for cmd in (
        "req -x509 -newkey rsa:3072 -nodes -keyout ca.key -out ca.pem -days 365 -subj /CN=hwbc-sweep-CA",
        "req -newkey rsa:3072 -nodes -keyout node.key -out node.csr -subj /CN=hwbc-sweep-node",
        "x509 -req -in node.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out node.pem -days 365 -extfile ext.cnf",
    ):
        (d / "ext.cnf").write_text("extendedKeyUsage=serverAuth,clientAuth\n")
        subprocess.run(["openssl", *cmd.split()], cwd=d, check=True, capture_output=True)
    return {"ca": d / "ca.pem", "cert": d / "node.pem", "key": d / "node.key"}


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command for the certificates")
def test_a_sweep_runs_on_a_tls_cluster_started_as_the_readme_says(tmp_path):
    """The README's TLS recipe on loopback: scheduler and worker with certificates, every socket they
    listen on bound to 127.0.0.1; `hwbc sweep --scheduler tls://... --tls-*` runs a point there; the
    same scheduler refuses a client without certificates (exit 2, one line, nothing left)."""
    d = tmp_path / "dask"
    d.mkdir()
    c = _certificates(d)
    tls = ["--tls-ca-file", str(c["ca"]), "--tls-cert", str(c["cert"]), "--tls-key", str(c["key"])]
    io = {"cwd": d, "env": {**os.environ, "OPENBLAS_NUM_THREADS": "1"}, "stdout": subprocess.DEVNULL,
          "stderr": subprocess.DEVNULL}  # fmt: skip
    sched = subprocess.Popen([BIN / "dask", "scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--dashboard-address", "127.0.0.1:0", *tls, "--scheduler-file",
                              d / "s.json"], **io)  # fmt: skip
    procs = [sched]
    try:
        address = _wait_address(d / "s.json", sched)
        assert address.startswith("tls://127.0.0.1:")
        procs.append(subprocess.Popen([BIN / "dask", "worker", address, "--nthreads", "1", "--host", "127.0.0.1",
                                       "--no-dashboard", "--dashboard-address", "127.0.0.1:0", *tls], **io))  # fmt: skip
        f = sweep_file(tmp_path, "[1.0]")
        res = hwbc("sweep", str(f), "--scheduler", address, *tls, "--out", str(tmp_path / "out"), "--quiet")
        assert res.returncode == 0, res.stderr
        assert set(pd.read_parquet(tmp_path / "out" / "sweep.parquet")["status"]) == {"ok"}
        found = listening(*(p.pid for p in procs))
        assert len(found) >= 4 and [a for a in found if a[0] not in LOOPBACK] == [], found
        bare = hwbc("sweep", str(f), "--scheduler", address.replace("tls://", "tcp://"), "--out",
                    str(tmp_path / "bare"), "--quiet")  # fmt: skip
        assert bare.returncode == 2 and "Traceback" not in bare.stderr, bare.stderr
        assert not (tmp_path / "bare").exists()
    finally:
        stop_processes(procs)


# -- bad input: one line, exit 2, nothing left behind ------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    "scheduler", ["foo", "http://127.0.0.1:1", "inproc://x", "", "tcp://127.0.0.1:99999"]
)
def test_a_malformed_scheduler_is_one_line(tmp_path, scheduler):
    res = hwbc("sweep", str(sweep_file(tmp_path)), "--scheduler", scheduler, "--out", str(tmp_path / "out"))
    assert res.returncode == 2 and res.stderr.startswith("error: --scheduler "), res.stderr
    assert len(res.stderr.splitlines()) == 1 and not (tmp_path / "out").exists()


def test_a_scheduler_nobody_listens_on_fails_fast_and_leaves_nothing(tmp_path):
    out = tmp_path / "new" / "out"
    t0 = time.monotonic()
    res = hwbc("sweep", str(sweep_file(tmp_path)), "--scheduler", f"tcp://127.0.0.1:{_free_port()}", "--out",
               str(out), "--quiet")  # fmt: skip
    assert res.returncode == 2 and "cannot connect within" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr
    assert time.monotonic() - t0 < 20  # the connect timeout is 5 s (it was 30)
    assert not (tmp_path / "new").exists()  # no .hwbc-lock, no sweep.json, no folder


def test_a_scheduler_without_workers_is_refused_and_leaves_nothing(tmp_path, monkeypatch):
    """A `dask scheduler` with no worker: HwbcError naming the wait (shortened here from 30 s), and
    the folder the sweep would have made (its lock file, sweep.json) is not there."""
    from hwbc_cli.errors import HwbcError
    from hwbc_cli.sweep import cluster
    from hwbc_cli.sweep.runner import run_sweep

    monkeypatch.setattr(cluster, "WORKER_TIMEOUT", 2)
    d = tmp_path / "dask"
    d.mkdir()
    sched = subprocess.Popen([BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                              "--dashboard-address", "127.0.0.1:0", "--scheduler-file", d / "s.json"], cwd=d,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        address = _wait_address(d / "s.json", sched)
        out = tmp_path / "new" / "out"
        with pytest.raises(HwbcError, match="no worker joined within 2 s"):
            run_sweep(load_sweep(sweep_file(tmp_path)), out, scheduler=address, report=False)
        assert not (tmp_path / "new").exists()
    finally:
        stop_processes([sched])


@pytest.mark.parametrize(
    "args, says",
    [
        (["--tls-cert", "c.pem"], "--tls-cert: only with --scheduler tls://"),
        (
            ["--scheduler", "tcp://127.0.0.1:1", "--tls-ca-file", "c.pem"],
            "--tls-ca-file: only with --scheduler tls",
        ),
        (["--scheduler", "tls://127.0.0.1:1"], "a TLS cluster needs --tls-ca-file and --tls-cert"),
        (
            ["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", "nope.pem", "--tls-cert", "c.pem"],
            "--tls-ca-file nope.pem: no such file",
        ),  # fmt: skip
        (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", "c.pem", "--tls-cert", "c.pem"], "unusable"),
        (["--scheduler", "tcp://127.0.0.1:1", "--dashboard"], "--dashboard: only for the local cluster"),
    ],
)
def test_tls_and_dashboard_options_are_checked_first(tmp_path, args, says):
    (tmp_path / "c.pem").write_text("not a certificate\n")
    res = hwbc("sweep", str(sweep_file(tmp_path)), *args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert res.returncode == 2 and says in res.stderr and len(res.stderr.splitlines()) == 1, res.stderr
    assert not (tmp_path / "out").exists()


TAGS = """name: tags
scenarios: [scenarios/com_step.yaml]
variants: [hro]
set: {duration: !!python/name:os.system }
axes:
  - {path: controller.gains.K_c, scale: true, values: [0.5, [!!python/object/apply:os.system ["touch MARK"]]]}
"""


def test_yaml_tags_in_a_sweep_file_are_refused_at_their_lines(tmp_path):
    path = sweep_file(tmp_path, text=TAGS)
    with pytest.raises(SweepError) as e:
        load_sweep(path)
    assert list(e.value.problems) == [
        f"{path}:4: set.duration: the YAML tag !!python/name:os.system is not allowed here (plain values only: "
        "numbers, strings, true/false, null, lists and mappings)",
        f"{path}:6: axes[0].values[1][0]: the YAML tag !!python/object/apply:os.system is not allowed here (plain "
        "values only: numbers, strings, true/false, null, lists and mappings)",
    ]
    res = hwbc("sweep", str(path), "--dry-run", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 2 and "Traceback" not in res.stderr, (
        res.stderr
    )
    assert not (tmp_path / "MARK").exists() and not (tmp_path / "out").exists()


HUGE = """name: huge
scenarios: [scenarios/com_step.yaml]
variants: [hro]
axes:
  - {path: controller.gains.K_c, name: a, scale: true, linspace: [0.5, 2, 1000]}
  - {path: references.com.position.offset, name: b, scale: true, linspace: [0.5, 2, 1000]}
  - {path: duration, name: c, linspace: [1, 2, 1000]}
"""


def test_a_billion_point_sweep_is_refused_before_any_point_is_made(tmp_path):
    path = sweep_file(tmp_path, text=HUGE)
    spec = load_sweep(path)
    t0 = time.monotonic()
    with pytest.raises(
        SweepError, match=r"sw.yaml:5: axes: 1000000000 runs \(points × variants\) is more than"
    ):
        points(spec, "x")
    assert time.monotonic() - t0 < 2
    t0 = time.monotonic()
    res = hwbc("sweep", str(path), "--dry-run", "--out", str(tmp_path / "out"))
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1, res.stderr
    assert time.monotonic() - t0 < 15  # the interpreter and hwbc's imports included


@pytest.mark.slow
def test_ctrl_c_at_the_terminal_stops_a_sweep_without_worker_tracebacks(tmp_path):
    """SIGINT to the whole process group, as the terminal sends it, after the first record: exit 1,
    the interruption in one line, no traceback from the local cluster's worker processes."""
    out = tmp_path / "out"
    p = subprocess.Popen([*HWBC, "sweep", str(sweep_file(tmp_path)), "--out", str(out), "--workers", "2", "--quiet"],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not list(out.glob("points/*/*/run.json")) and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        time.sleep(0.5)
        try:  # anything of its group still there
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert p.returncode == 1, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "interrupted (SIGINT)" in err
