"""What `hwbc sweep` costs on top of the runs, and what a second worker buys (issue 18).

    overhead    a sweep of N points (one variant) on one local worker, per point, against the same
                points run one after the other by api.run(set=...) in this (warm) process: the
                scheduling, the temporary folder, the record's trip back and the client's writes
                (api.run pays its summary figure instead). Target <= 2 %.
    throughput  the same sweep on 2 workers against 1 (fresh folders; the cluster's start excluded).
                Target >= 1.8x on 2 free cores.
    remote      `dask scheduler` and two `dask worker` processes on 127.0.0.1, a 20-point sweep: the
                parquet's numeric columns (wall_time_s aside) byte for byte equal to the local cluster's.

    .venv/bin/python benchmarks/sweep_overhead.py [--points 8] [--duration 1.5] [--json FILE]

The machine's load moves every number; the ratios are what to read.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hwbc_cli import api
from hwbc_cli.sweep import cluster
from hwbc_cli.sweep.runner import SweepResult, run_sweep
from hwbc_cli.sweep.spec import load_sweep, points

SWEEP = """name: bench
scenarios: [scenarios/com_step.yaml]
variants: [int_over_com]
set: {{duration: {duration}, settle_time: 0.5, steady_state_window: 0.5, references.com.position.time: 0.2}}
axes:
  - {{path: controller.gains.K_c, name: K_c_scale, scale: true, linspace: [0.6, 1.4, {n}]}}
"""
NUMERIC = ["K_c_scale", "value", "t_end"]


def timed_sweep(spec_path: Path, out: Path, workers: int) -> tuple[float, SweepResult, int]:
    """Elapsed seconds of run_sweep (its cluster's start included), the result, the points."""
    spec = load_sweep(spec_path)
    n = len(points(spec, ""))
    t0 = time.perf_counter()
    res = run_sweep(spec, out, workers=workers, report=False)
    return time.perf_counter() - t0, res, n


def cluster_start(workers: int) -> float:
    t0 = time.perf_counter()
    with cluster.connect(workers) as client:
        cluster.check_workers(client)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--duration", type=float, default=1.5)
    ap.add_argument("--remote-points", type=int, default=20)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    tmp = Path(tempfile.mkdtemp(prefix="hwbc-sweep-bench-"))
    out: dict[str, object] = {
        "points": args.points,
        "duration": args.duration,
        "load_before": os.getloadavg(),
    }
    try:
        spec_path = tmp / "bench.yaml"
        spec_path.write_text(SWEEP.format(duration=args.duration, n=args.points))
        spec = load_sweep(spec_path)
        pts = points(spec, "")
        # direct: api.run of each point, warm process (one run first, untimed, for the imports)
        api.run(pts[0].scenario.path, variants=["int_over_com"], set=pts[0].overrides, out=tmp / "warm")
        t0 = time.perf_counter()
        for i, p in enumerate(pts):
            api.run(p.scenario.path, variants=["int_over_com"], set=p.overrides, out=tmp / f"direct-{i}")
        direct = (time.perf_counter() - t0) / len(pts)
        start1 = cluster_start(1)
        # one worker: includes the cluster start; subtract the measured start
        t1, _, n = timed_sweep(spec_path, tmp / "w1", workers=1)
        per_point_1 = (t1 - start1) / n
        start2 = cluster_start(2)
        t2, _, _ = timed_sweep(spec_path, tmp / "w2", workers=2)
        runs = [json.loads(f.read_text())["wall_time_s"] for f in (tmp / "w1").glob("points/*/*/run.json")]
        runs2 = [json.loads(f.read_text())["wall_time_s"] for f in (tmp / "w2").glob("points/*/*/run.json")]
        out.update({
            "direct_api_run_s_per_point": round(direct, 3),
            "sweep_1_worker_s_per_point": round(per_point_1, 3),
            "overhead_vs_direct": round(per_point_1 / direct - 1, 4),
            "simulate_s_per_point_in_worker": round(sum(runs) / len(runs), 3),
            "cluster_start_s": {"1": round(start1, 2), "2": round(start2, 2)},
            "sweep_1_worker_s": round(t1 - start1, 2),
            "sweep_2_workers_s": round(t2 - start2, 2),
            "speedup_2_vs_1": round((t1 - start1) / (t2 - start2), 3),
            # each run's own time on 2 workers vs 1: above 1, the two runs slowed each other (the cores
            # were not free, or memory bandwidth); the speedup's ceiling is 2 / this
            "simulate_slowdown_2_vs_1": round((sum(runs2) / len(runs2)) / (sum(runs) / len(runs)), 3),
        })  # fmt: skip
        # remote: scheduler + 2 workers as processes on loopback, vs the local cluster
        rpath = tmp / "remote.yaml"
        rpath.write_text(SWEEP.format(duration=1.0, n=args.remote_points))
        local = run_sweep(load_sweep(rpath), tmp / "r-local", workers=2, report=False)
        bindir = Path(sys.executable).parent
        common = dict(cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        procs = [subprocess.Popen([bindir / "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                                   "--no-dashboard", "--scheduler-file", tmp / "s.json"], **common)]  # fmt: skip
        try:
            while not (tmp / "s.json").is_file() or not (tmp / "s.json").read_text():
                time.sleep(0.1)
            addr = json.loads((tmp / "s.json").read_text())["address"]
            for _ in range(2):
                procs.append(subprocess.Popen([bindir / "dask", "worker", addr, "--nthreads", "1", "--no-dashboard",
                                               "--host", "127.0.0.1"], **common))  # fmt: skip
            t0 = time.perf_counter()
            remote = run_sweep(load_sweep(rpath), tmp / "r-remote", scheduler=addr, report=False)
            tr = time.perf_counter() - t0
        finally:
            for p in reversed(procs):
                p.send_signal(signal.SIGTERM)
                p.wait(timeout=30)
        a, b = local.table, remote.table
        out["remote"] = {"points": args.remote_points, "rows": len(b), "seconds": round(tr, 2),
                         "numeric_columns_equal_bytes": a[NUMERIC].to_numpy().tobytes() == b[NUMERIC].to_numpy().tobytes(),
                         "point_ids_equal": a["point_id"].tolist() == b["point_id"].tolist()}  # fmt: skip
        out["load_after"] = os.getloadavg()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
