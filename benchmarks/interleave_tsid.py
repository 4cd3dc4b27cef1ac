#!/usr/bin/env python
# ruff: noqa  (a copy of ../shared/peers/interleave.py, kept line for line close to it)
"""One process, interleaved rounds: hwbc's controller tick (TORO-like, nv 31) and TSID's tick (Talos reduced to
25 joints with bounds, nv 31), both at a standing state in a tight loop (no plant step between ticks, so both
keep warm caches). Prints per-round medians and the median of the per-round ratios.
Needs a venv with both tsid and the project installed (the project path on sys.path or installed -e).
Usage: interleave_tsid.py [ROUNDS] [TICKS_PER_ROUND] [--talos]   (--talos: hwbc on Talos, 27 joints, against TSID on that joint set)

A copy of ../shared/peers/interleave.py (issue 19) that also times com_over_int; run it from
../shared/peers (it imports common and bench_tsid_talos from there) or with that folder on PYTHONPATH:
    cd ../shared/peers && OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /work/peer-venv/bin/python \
        /work/main/benchmarks/interleave_tsid.py 30 500"""

import os, sys, time, statistics

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "peers"))
import numpy as np
import common  # noqa: F401  (imports pinocchio before tsid)
from bench_tsid_talos import TalosTSID, time_standing
import importlib


def _find(name, modules):
    """The project's symbol `name` from the first of `modules` that has it (module paths move as the code does)."""
    for m in modules:
        try:
            return getattr(importlib.import_module(m), name)
        except (ImportError, AttributeError):
            pass
    raise SystemExit(f"cannot find {name} in {modules}: adjust the list in interleave.py")


load_robot = _find("load_robot", ["hwbc_cli.robot", "hwbc_cli.model.robot", "hwbc_cli.model", "hwbc_cli"])
Controller = _find(
    "Controller", ["hwbc_cli.controller", "hwbc_cli.control.controller", "hwbc_cli.control", "hwbc_cli"]
)
compile_kernels = _find(
    "compile_kernels",
    [
        "hwbc_cli.control.controller",
        "hwbc_cli.bench",
        "hwbc_cli.control.kernels",
        "hwbc_cli.kernels",
        "hwbc_cli",
    ],
)

args = [a for a in sys.argv[1:] if not a.startswith("--")]
rounds = int(args[0]) if len(args) > 0 else 20
n = int(args[1]) if len(args) > 1 else 500
# --talos: hwbc on its Talos (27 joints, nv 33: torso yaw, 2 x 7 arm, 2 x 6 leg; robots/talos) against
# TSID on the same joint set (torso pitch, head, grippers locked), instead of TORO against Talos r25.
talos = "--talos" in sys.argv
compile_kernels()
rob = load_robot("talos" if talos else "toro")
if talos:
    _locked = common._locked_joint_names

    def _hwbc_set(variant):
        if variant != "hwbc27":
            return _locked(variant)
        return (
            _locked("r32")
            + [f"gripper_{s}_joint" for s in ("left", "right")]
            + ["head_1_joint", "head_2_joint", "torso_2_joint"]
        )

    common._locked_joint_names = _hwbc_set
    import bench_tsid_talos

    bench_tsid_talos.common._locked_joint_names = _hwbc_set
out = {}
for variant in ("int_over_com", "hro", "com_over_int"):
    ctrl = Controller(rob, variant)
    qpos, qvel = rob.standing_mj_state()
    q, v = rob.state_map.to_pin(qpos, qvel)
    ref = ctrl.capture_reference(q)
    out[variant] = (ctrl, q, v, ref)
ts = TalosTSID("hwbc27" if talos else "r25", True)
print(f"hwbc: {rob.spec.name} (nv {rob.model.nv}); TSID: Talos nv {ts.model.nv}")
time_standing(ts, 200)


def hwbc_ticks(ctrl, q, v, ref, k):
    t = np.empty(k)
    for i in range(k):
        t0 = time.perf_counter_ns()
        ctrl.tick(q, v, ref)
        t[i] = time.perf_counter_ns() - t0
    return t * 1e-3


for c in out.values():
    hwbc_ticks(*c, 200)
ratios = {v: [] for v in out}
med = {v: [] for v in out}
tmed = []
for r in range(rounds):
    res, _, _ = time_standing(ts, n)
    tm = float(np.median(res["tick total"]))
    tmed.append(tm)
    for v, c in out.items():
        hm = float(np.median(hwbc_ticks(*c, n)))
        med[v].append(hm)
        ratios[v].append(hm / tm)
print(
    f"TSID {ts.variant}+bounds tick: median of round medians {statistics.median(tmed):.1f} us (range {min(tmed):.0f}-{max(tmed):.0f})"
)
for v in out:
    print(
        f"hwbc {v}: {statistics.median(med[v]):.1f} us (range {min(med[v]):.0f}-{max(med[v]):.0f}); "
        f"ratio to TSID, median over {rounds} rounds: {statistics.median(ratios[v]):.3f} "
        f"(p10 {np.percentile(ratios[v], 10):.3f}, p90 {np.percentile(ratios[v], 90):.3f})"
    )
