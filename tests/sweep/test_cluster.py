"""Sweeps on real dask clusters with real runs: a 2 × 2 grid of 1 s runs on a LocalCluster equals the
same points run with api.run(set=...); the same sweep on a scheduler and two workers started as
separate processes on loopback gives the same parquet; a rerun skips finished points; a worker
that reports another git revision is refused before anything runs; a SIGKILLed client resumes
with exactly the missing points."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import ROOT, stop_processes

from hwbc_cli import api
from hwbc_cli.sweep.cluster import WorkerMismatch
from hwbc_cli.sweep.runner import run_sweep
from hwbc_cli.sweep.spec import load_sweep, points

pytestmark = pytest.mark.slow
TINY = """name: tiny
scenarios: [scenarios/com_step.yaml]
variants: [int_over_com]
set: {duration: 1.0, settle_time: 0.5, steady_state_window: 0.5, references.com.position.time: 0.2}
axes:
  - {path: controller.gains.K_c, name: K_c_scale, scale: true, values: [0.5, 1.0]}
  - {path: references.com.position.offset, name: step, values: [[0, 0, 0.02], [0, 0, 0.05]]}
"""
NUMERIC = ["K_c_scale", "step[0]", "step[1]", "step[2]", "value", "t_end"]  # wall_time_s is the machine's


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "tiny.yaml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def local(tiny, tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "out"
    return run_sweep(load_sweep(tiny), out, workers=2, report=False)


@pytest.fixture(scope="module")
def remote(tmp_path_factory):
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1; stopped afterwards."""
    d = tmp_path_factory.mktemp("dask")
    bindir = Path(sys.executable).parent
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    common = dict(cwd=d, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sched = subprocess.Popen([bindir / "dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                              "--dashboard-address", "127.0.0.1:0", "--scheduler-file", d / "s.json"], **common)  # fmt: skip
    procs = [sched]
    try:
        for _ in range(300):
            if (d / "s.json").is_file() and json.loads((d / "s.json").read_text() or "{}").get("address"):
                break
            time.sleep(0.1)
        address = json.loads((d / "s.json").read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([bindir / "dask", "worker", address, "--nthreads", "1", "--nworkers", "1",
                                           "--no-dashboard", "--dashboard-address", "127.0.0.1:0", "--host",
                                           "127.0.0.1"], **common))  # fmt: skip
        yield address
    finally:
        stop_processes(procs)


def test_the_grid_runs_the_right_points_and_equals_api_run_with_set(tiny, local):
    spec = load_sweep(tiny)
    pts = points(spec, "x")
    df = local.table
    assert local.counts.done == local.counts.total == 4 and local.lost == 0
    assert len(df) == 4 * 2 * 3  # points × quantities (hand_r_pos_err, hand_r_rot_err) × statistics
    assert sorted(map(tuple, df[["K_c_scale", "step[2]"]].drop_duplicates().to_numpy())) == [
        (0.5, 0.02), (0.5, 0.05), (1.0, 0.02), (1.0, 0.05)]  # fmt: skip
    assert set(df["status"]) == {"ok"} and (local.out / "sweep.parquet").is_file()
    on_disk = pd.read_parquet(local.out / "sweep.parquet")
    pd.testing.assert_frame_equal(on_disk, df)
    for p in pts:  # the same point through the library's front door: the same numbers, to the digit
        ref = api.run(p.scenario.path, variants=["int_over_com"], set=p.overrides,
                      out=local.out.parent / f"ref-{p.point_id}").summary  # fmt: skip
        mine = df[df["overrides"] == json.dumps(p.overrides, sort_keys=True)]
        for _, r in ref.iterrows():
            for stat in ("peak", "rms", "steady_state"):
                got = mine[(mine["quantity"] == r["quantity"]) & (mine["statistic"] == stat)]["value"]
                assert got.tolist() == [r[stat]], (p.values, r["quantity"], stat)


def test_a_rerun_skips_every_finished_point(tiny, local):
    again = run_sweep(load_sweep(tiny), local.out, workers=1, report=False)
    assert again.counts.skipped == again.counts.done == 4
    pd.testing.assert_frame_equal(again.table, local.table)


def test_a_scheduler_and_two_workers_on_loopback_give_the_same_parquet(tiny, local, remote, tmp_path):
    res = run_sweep(load_sweep(tiny), tmp_path / "out", scheduler=remote, report=False)
    assert res.counts.done == 4 and res.counts.skipped == 0 and res.counts.workers == 2
    a, b = local.table, res.table
    assert a[NUMERIC].to_numpy().tobytes() == b[NUMERIC].to_numpy().tobytes()
    assert a["point_id"].tolist() == b["point_id"].tolist()


def test_a_worker_of_another_revision_is_refused_before_anything_runs(tiny, remote, tmp_path):
    """The worker is made to report another revision the way its runs would record it: its process's
    provenance.of_this_process (what worker.identity and run.json read), patched through client.run."""
    from distributed import Client

    def pretend() -> None:
        from hwbc_cli.results import provenance

        _, packages = provenance.of_this_process()
        provenance.of_this_process = lambda: ("0" * 40, packages)  # type: ignore[assignment]

    with Client(remote) as client:
        one = sorted(client.scheduler_info()["workers"])[0]
        client.run(pretend, workers=[one])
    out = tmp_path / "out"
    try:
        with pytest.raises(WorkerMismatch) as e:
            run_sweep(load_sweep(tiny), out, scheduler=remote, report=False)
        assert len(e.value.problems) == 1
        assert e.value.problems[0].startswith(f"worker {one} ") and "git revision 0000000000" in str(e.value)
        assert not out.exists()  # refused before anything ran: no lock file, no sweep.json, no folder
    finally:
        with Client(remote) as client:
            client.restart()  # fresh worker processes: the patch goes with the old ones


def test_a_sigkilled_client_resumes_with_exactly_the_missing_points(tiny, tmp_path):
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "hwbc_cli",
        "sweep",
        str(tiny),
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
    ]
    client = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while len(list(out.glob("points/*/*/run.json"))) < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        client.send_signal(signal.SIGKILL)
        client.wait()
    finally:
        time.sleep(1)
        try:  # its LocalCluster's processes, if any outlived it
            os.killpg(client.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    before = {
        f.parent.parent.name: json.loads(f.read_text())["run_id"] for f in out.glob("points/*/*/run.json")
    }
    assert 1 <= len(before) < 4
    res = run_sweep(load_sweep(tiny), out, workers=1, report=False)
    assert res.counts.skipped == len(before) and res.counts.done == 4 and res.lost == 0
    after = {
        f.parent.parent.name: json.loads(f.read_text())["run_id"] for f in out.glob("points/*/*/run.json")
    }
    assert {k: after[k] for k in before} == before  # the finished points were not run again
    assert len(after) == 4
