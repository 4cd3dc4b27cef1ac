"""Before/after of the controller tick in one process, alternating rounds (issue 19).

    .venv/bin/python benchmarks/ab_tick.py --before DIR [--rounds 15] [--ticks 400] [--variants a,b]

DIR holds a copy of the package as `hwbc_before` (e.g. the working tree before a change:
`cp -r hwbc_cli DIR/hwbc_before && sed -i 's/hwbc_cli/hwbc_before/g' $(find DIR/hwbc_before -name '*.py')`;
benchmarks/interleaved.py does the same from a git revision). Both codes tick TORO at its standing
state in a tight loop (as ../shared/peers/interleave.py times hwbc against TSID): per round and
variant, `--ticks` ticks of the old code, then of the new one. Prints, per variant, the median over
rounds of the round medians, the after/before ratio per round (median, p10, p90) and the median part
timings (TickResult.timing, µs).

--closed-loop N instead runs `hwbc bench`'s closed loop (controller + MuJoCo plant, phases stand and
com_step, N ticks each) of both codes in lockstep (hwbc_cli.experiment.bench.run_lockstep) and
prints the median tick and the real-time factor per code, variant and phase.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", required=True, type=Path)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--ticks", type=int, default=400)
    ap.add_argument("--variants", default="int_over_com,hro,com_over_int")
    ap.add_argument("--closed-loop", type=int, default=0, metavar="N")
    a = ap.parse_args()
    os.environ.setdefault("HWBC_ROBOTS", str(ROOT / "robots"))
    sys.path[:0] = [str(a.before), str(ROOT)]
    variants = a.variants.split(",")
    if a.closed_loop:
        closed_loop(variants, a.closed_loop)
        return
    codes = {}
    for name in ("hwbc_before", "hwbc_cli"):
        ctl = importlib.import_module(name + ".control.controller")
        rob = importlib.import_module(name + ".model.robot").load_robot("toro")
        ctl.compile_kernels()
        for v in variants:
            ctrl = ctl.Controller(rob, v)
            q, vv = rob.state_map.to_pin(*rob.standing_mj_state())
            codes[(name, v)] = (ctrl, q, vv, ctrl.capture_reference(q))

    def ticks(ctrl, q, v, ref, k):
        t, parts = np.empty(k), {}
        for i in range(k):
            t0 = time.perf_counter_ns()
            res = ctrl.tick(q, v, ref)
            t[i] = time.perf_counter_ns() - t0
            for p, x in res.timing.items():
                parts.setdefault(p, []).append(x)
        return float(np.median(t)) * 1e-3, {p: float(np.median(x)) * 1e6 for p, x in parts.items()}

    for c in codes.values():
        ticks(*c, 200)
    med: dict = {k: [] for k in codes}
    parts: dict = {k: [] for k in codes}
    for _ in range(a.rounds):
        for k, c in codes.items():
            m, p = ticks(*c, a.ticks)
            med[k].append(m)
            parts[k].append(p)
    print(f"{a.rounds} rounds × {a.ticks} ticks per code and variant; µs")
    for v in variants:
        b, n = med[("hwbc_before", v)], med[("hwbc_cli", v)]
        r = [x / y for x, y in zip(n, b, strict=True)]
        print(
            f"{v}: before {statistics.median(b):.1f}, after {statistics.median(n):.1f}; after/before "
            f"{statistics.median(r):.3f} (p10 {np.percentile(r, 10):.3f}, p90 {np.percentile(r, 90):.3f})"
        )
        for code in ("hwbc_before", "hwbc_cli"):
            ps = parts[(code, v)]
            cells = ", ".join(f"{p} {statistics.median(x[p] for x in ps):.1f}" for p in ps[0])
            print(f"    {code}: {cells}")


def closed_loop(variants: list[str], n: int) -> None:
    from hwbc_cli.control.params import for_robot
    from hwbc_cli.experiment.bench import PHASES, BenchRun, run_lockstep
    from hwbc_cli.model.robot import load_robot

    rob = load_robot("toro")
    runs = {}
    for name in ("hwbc_before", "hwbc_cli"):
        ctl = importlib.import_module(name + ".control.controller")
        ctl.compile_kernels()
        for v in variants:
            runs[(name, v)] = BenchRun(rob, v, for_robot(rob.spec), ctl.Controller)
    run_lockstep(list(runs.values()), n)
    print(f"closed loop, {n} ticks per phase, both codes in lockstep: median tick µs / real-time factor")
    for (name, v), run in runs.items():
        res = run.result(PHASES)
        cells = "; ".join(
            f"{ph} {np.median(run.parts[ph]['tick']) * 1e6:.1f} / {res[ph]['real_time_factor']:.2f}×"
            for ph in PHASES
        )
        print(
            f"{name} {v}: {cells}; overall {res['real_time_factor']:.2f}×{' FELL ' + res['fell'] if res['fell'] else ''}"
        )


if __name__ == "__main__":
    main()
