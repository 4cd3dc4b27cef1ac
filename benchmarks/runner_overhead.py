"""What the runner costs on top of the closed loop (issue 13, "Cost little").

In one process, interleaved `--rounds` times, so the host's slow and fast phases hit both alike:

    bench   the closed loop of `hwbc bench` (controller tick + plant step + state conversion + fall
            check), standing then after the CoM step: real-time factor = simulated / wall time
    run     what `hwbc run scenarios/com_step.yaml --variant V` does for one run: load the robot,
            settle, simulate, log the full state, write timeseries.csv and run.json (run_job)

and, in fresh processes, the start-up: the imports of `hwbc run` and the robot load.

    .venv/bin/python benchmarks/runner_overhead.py [--rounds 3] [--duration S] [--json FILE]

By default the run is scenarios/com_step.yaml as a user runs it (2 s settling, 8 s of scenario);
--duration S shortens it to S simulated seconds in all (1 s settling), which weighs the run's fixed
costs (robot load, run.json, fsync) more. The bench loop runs as many simulated seconds.

The ratio run / bench is the figure of merit (issue 13 asks for >= 0.8); absolute numbers drift with
the machine's load.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hwbc_cli.control.controller import Controller
from hwbc_cli.control.params import for_robot
from hwbc_cli.experiment.bench import BenchRun, run_lockstep
from hwbc_cli.experiment.scenario import Scenario, load_scenario
from hwbc_cli.model.constants import CONTROL_DT
from hwbc_cli.model.robot import load_robot
from hwbc_cli.run.job import Job, run_job

ROOT = Path(__file__).resolve().parents[1]
STARTUP = (
    "import time; t = time.perf_counter()\n"
    "import hwbc_cli.cli, hwbc_cli.run.base, hwbc_cli.run.job\n"
    "from hwbc_cli.model.robot import load_robot; load_robot('toro')\n"
    "print(time.perf_counter() - t)"
)


def bench_rtf(variant: str, seconds: float) -> float:
    rob = load_robot("toro")
    run = BenchRun(rob, variant, for_robot(rob.spec), Controller)
    ticks = round(seconds / CONTROL_DT / 2)
    run_lockstep([run], ticks)
    return run.result(("stand", "com_step"))["real_time_factor"]


def scenario(seconds: float | None) -> Scenario:
    """scenarios/com_step.yaml, or shortened to `seconds` simulated seconds (1 s of them settling)."""
    s = load_scenario(ROOT / "scenarios" / "com_step.yaml")
    return s if seconds is None else dataclasses.replace(s, duration=seconds - 1.0, settle_time=1.0)


def run_rtf(variant: str, s: Scenario, out: Path) -> tuple[float, float]:
    """Real-time factor of one run as `hwbc run` does it (robot load included), and the CSV's size [MB]."""
    seconds = s.settle_time + s.duration
    t0 = time.perf_counter()
    rec = run_job(Job(s, variant), out)
    wall = time.perf_counter() - t0
    assert rec.status == "ok", rec
    return seconds / wall, (rec.folder / "timeseries.csv").stat().st_size / 1e6


def startup_s() -> float:
    out = subprocess.run([sys.executable, "-c", STARTUP], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument(
        "--duration",
        type=float,
        default=None,
        help="simulated seconds per measurement (default: the scenario's)",
    )
    ap.add_argument("--variant", default="int_over_com")
    ap.add_argument("--json", type=Path, help="also write the numbers to this file")
    a = ap.parse_args()
    s = scenario(a.duration)
    seconds = s.settle_time + s.duration
    run_rtf(a.variant, scenario(1.5), Path(tempfile.mkdtemp()))  # warm-up: caches, first-call costs
    benches, runs, starts, size = [], [], [], 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.rounds):
            benches.append(bench_rtf(a.variant, seconds))
            rtf, size = run_rtf(a.variant, s, Path(tmp) / str(k))
            runs.append(rtf)
            starts.append(startup_s())
            print(
                f"round {k}: bench {benches[-1]:.2f}x  run {runs[-1]:.2f}x  start-up {starts[-1]:.2f} s",
                flush=True,
            )
    result = {
        "variant": a.variant,
        "simulated_s": seconds,
        "bench_rtf": statistics.median(benches),
        "run_rtf": statistics.median(runs),
        "ratio": statistics.median(r / b for r, b in zip(runs, benches, strict=True)),
        "startup_s": statistics.median(starts),
        "timeseries_mb_per_simulated_s": size / seconds,
        "rounds": {"bench": benches, "run": runs, "startup": starts},
        "host": platform.node(),
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    print(
        f"median: bench {result['bench_rtf']:.2f}x, run {result['run_rtf']:.2f}x, "
        f"run/bench {result['ratio']:.2f}, start-up {result['startup_s']:.2f} s, "
        f"{result['timeseries_mb_per_simulated_s']:.2f} MB per simulated s"
    )
    if a.json:
        a.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
