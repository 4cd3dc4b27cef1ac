"""Before/after benchmark of the controller tick, interleaved in one process.

    .venv/bin/python benchmarks/interleaved.py --before REV [--ticks 5000] [--rounds 2] [--solo] [--out FILE]

The package as committed at REV is exported with `git archive` into a temporary folder under the
name `hwbc_before` (its imports rewritten), and both codes run through this checkout's
`hwbc_cli.bench` (same plant, same phases) in lockstep: one tick of the old code's closed loop,
one of the new code's, and so on, so that the host's slow and fast phases hit both alike. Both
closed loops then share the caches, which inflates both codes' absolute times (each tick finds the
other loop's data in the cache): --solo instead runs one code's whole closed loop, then the other's,
per variant and round (absolute times as `hwbc bench` measures them, ratios more exposed to drift). Prints a markdown table (median / p99 µs per part, RTF, and the
before/after ratio of the median tick); --out also writes the raw results as JSON.
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hwbc_cli.control.controller import Controller  # noqa: E402
from hwbc_cli.control.params import ControllerParams  # noqa: E402
from hwbc_cli.control.variants import VARIANTS  # noqa: E402
from hwbc_cli.experiment.bench import PARTS, PHASES, BenchRun, machine, run_lockstep  # noqa: E402
from hwbc_cli.model.robot import load_robot, robots_dir  # noqa: E402


def export_package(rev: str, dest: Path, name: str = "hwbc_before") -> None:
    """hwbc_cli/ at rev → dest/name/, with 'hwbc_cli' in its sources replaced by name."""
    tar = subprocess.run(
        ["git", "archive", rev, "hwbc_cli"], cwd=ROOT, check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(tar)) as t:
        t.extractall(dest, filter="data")
    (dest / "hwbc_cli").rename(dest / name)
    for f in (dest / name).glob("*.py"):
        f.write_text(f.read_text().replace("hwbc_cli", name))


def row(code: str, phase: str, res: dict) -> str:
    ph = res[phase]
    cells = [
        f"{ph['parts'][p]['median']:.0f} / {ph['parts'][p]['p99']:.0f}" if p in ph["parts"] else "–"
        for p in PARTS
    ]
    return f"| {code} | {phase} | " + " | ".join(cells) + f" | {ph['real_time_factor']:.2f} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", required=True, help="git revision of the code to compare with")
    ap.add_argument("--ticks", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--solo", action="store_true", help="alternate whole runs instead of ticks")
    ap.add_argument("--out", type=Path, help="write the raw results here (JSON)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        export_package(args.before, Path(tmp))
        sys.path.insert(0, tmp)
        before_ctrl = importlib.import_module("hwbc_before.controller").Controller
        before_params = importlib.import_module("hwbc_before.params").ControllerParams
        before_robot = importlib.import_module("hwbc_before.robot").load_robot("toro", robots_dir())
        after_robot = load_robot("toro")
        mode = "solo" if args.solo else "lockstep"
        raw: dict = {
            "machine": machine(),
            "before": args.before,
            "ticks": args.ticks,
            "mode": mode,
            "rounds": [],
        }
        for r in range(args.rounds):
            rnd: dict = {}
            for variant in VARIANTS:
                before = BenchRun(before_robot, variant, before_params(), before_ctrl)
                after = BenchRun(after_robot, variant, ControllerParams(), Controller)
                if args.solo:
                    run_lockstep([before], args.ticks)
                    run_lockstep([after], args.ticks)
                else:
                    run_lockstep([before, after], args.ticks)
                rnd[variant] = {"before": before.result(PHASES), "after": after.result(PHASES)}
                print(f"round {r + 1}, {variant}: done", file=sys.stderr)
            raw["rounds"].append(rnd)
    m = raw["machine"]
    print(
        f"Machine: {m['nproc']} × {m['cpu']}, Python {m['python']}, OPENBLAS_NUM_THREADS={m['OPENBLAS_NUM_THREADS']}"
    )
    print(
        f"before = {args.before}, after = this checkout, {raw['mode']}; {args.ticks} ticks per phase; cells median / p99 µs\n"
    )
    for r, rnd in enumerate(raw["rounds"], 1):
        print(f"### Round {r}\n")
        print("| variant | code | phase | " + " | ".join(PARTS) + " | RTF |")
        print("|---|---|---|" + "---:|" * (len(PARTS) + 1))
        for variant, both in rnd.items():
            for phase in PHASES:
                for code in ("before", "after"):
                    print(f"| {variant} " + row(code, phase, both[code]))
        print()
    print("### Median tick, before / after\n")
    print("| round | variant | phase | before | after | ratio | RTF before | RTF after |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for r, rnd in enumerate(raw["rounds"], 1):
        for variant, both in rnd.items():
            for phase in PHASES:
                b, a = (both[c][phase] for c in ("before", "after"))
                tb, ta = b["parts"]["tick"]["median"], a["parts"]["tick"]["median"]
                print(
                    f"| {r} | {variant} | {phase} | {tb:.0f} | {ta:.0f} | {tb / ta:.2f}× | "
                    f"{b['real_time_factor']:.2f} | {a['real_time_factor']:.2f} |"
                )
    if args.out:
        args.out.write_text(json.dumps(raw, indent=1))


if __name__ == "__main__":
    main()
