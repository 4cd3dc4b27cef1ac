"""Speed benchmark (issue "Speed"): the controller tick per part and the closed loop's real-time factor.

Each variant runs one closed-loop simulation (controller + MuJoCo plant at 1 kHz) through the
phases in order: "stand" holds the captured references, "com_step" then raises the CoM reference
by COM_STEP (the step of scenarios/com_step.yaml). Every phase is `ticks` ticks, after WARMUP ticks
that are not counted. Per part the median and the 99th percentile are reported in µs:

    pinocchio   the pinocchio passes (kinematics, joint and CoM Jacobians, frame placements; crba
                for the projected variants)
    kernel      kernels.tick_kernel, one call from there to the QP's rows: the frame placements,
                Jacobians and twists, T₆, T⁻¹₆, J̃, ξ (eq. 9), F_int, F_c, τ_pose, M's sparse factor,
                the projected task columns (eq. 3, 10, 21), G, the hard stage's rows and bounds
    qp_solve    the solver (and, if the hard stage fails, every later stage)
    qp          qp_solve and the check of its solution, F_bal and τ (eq. 17)
    tick        state in → τ out, everything above included
    loop        tick + plant step + state conversion + fall check

The real-time factor is simulated time / the summed wall time of the loop. Absolute times drift between runs
on a shared machine: compare variants or code versions within one run.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from hwbc_cli.control.controller import Controller
from hwbc_cli.control.params import ControllerParams, for_robot
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.model.constants import CONTROL_DT as DT
from hwbc_cli.model.robot import Robot, available_robots, load_robot
from hwbc_cli.plant.plant import Plant

PHASES = ("stand", "com_step")
PARTS = ("pinocchio", "kernel", "qp_solve", "qp", "tick", "loop")
COM_STEP = np.array([0.0, 0.0, 0.05])  # m, world frame: scenarios/com_step.yaml
WARMUP = 200


def machine() -> dict[str, Any]:
    """nproc, CPU model and the BLAS thread setting, for the record."""
    model = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            model = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {
        "nproc": os.cpu_count(),
        "cpu": model,
        "python": platform.python_version(),
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
    }


def _stats(x_s: Sequence[float]) -> dict[str, float]:
    us = np.asarray(x_s) * 1e6
    return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)), "max": float(us.max())}


class BenchRun:
    """One closed-loop run of one controller: `tick(phase, record)` advances it by one control period
    and, if record, keeps the tick's part timings. Several runs can be advanced in lockstep
    (`run_lockstep`), so that the host's slow and fast phases hit them alike."""

    def __init__(self, rob: Robot, variant: str, params: ControllerParams, controller: Callable[..., Any]):
        self.rob = rob
        self.ctrl = controller(rob, variant, params)
        self.plant = Plant(rob, control_dt=DT)
        qpos, qvel = rob.standing_mj_state()
        self.plant.reset(qpos, qvel)
        self.q, self.v = rob.state_map.to_pin(qpos, qvel)
        base = self.ctrl.capture_reference(self.q)
        self.refs = {"stand": base, "com_step": replace(base, x_c=base.x_c + COM_STEP)}
        self.parts: dict[str, dict[str, list[float]]] = {p: {} for p in PHASES}
        self.statuses: dict[str, dict[str, int]] = {p: {} for p in PHASES}
        self.fell = ""
        self._k = 0

    def tick(self, phase: str, record: bool = True) -> None:
        t0 = time.perf_counter()
        res = self.ctrl.tick(self.q, self.v, self.refs[phase])
        self.plant.step(res.tau)
        self.q, self.v = self.plant.measured_pin_state()
        why = self.plant.fall_reason()
        t1 = time.perf_counter()
        self._k += 1
        if why and not self.fell:
            self.fell = f"{phase}: {why} at tick {self._k}"
        if record:
            parts = self.parts[phase]
            for name, dt in res.timing.items():
                parts.setdefault(name, []).append(dt)
            parts.setdefault("loop", []).append(t1 - t0)
            self.statuses[phase][res.qp_status] = self.statuses[phase].get(res.qp_status, 0) + 1

    def result(self, phases: Sequence[str]) -> dict[str, Any]:
        """Per phase the part statistics, the real-time factor (simulated time / Σ loop time) and the
        QP statuses; over all phases the real-time factor and the fall, if any."""
        out: dict[str, Any] = {}
        for phase in phases:
            parts = self.parts[phase]
            out[phase] = {
                "parts": {p: _stats(parts[p]) for p in PARTS if p in parts},
                "real_time_factor": len(parts["loop"]) * DT / sum(parts["loop"]),
                "qp_status": self.statuses[phase],
            }
        loops = [t for phase in phases for t in self.parts[phase]["loop"]]
        out["real_time_factor"] = len(loops) * DT / sum(loops)
        out["fell"] = self.fell
        return out


def run_lockstep(runs: Sequence[BenchRun], ticks: int, phases: Sequence[str] = PHASES) -> None:
    """Advance the runs tick by tick in turn: WARMUP unrecorded ticks, then `ticks` per phase."""
    if unknown := [p for p in phases if p not in PHASES]:
        raise ValueError(f"unknown phases {unknown} (valid: {', '.join(PHASES)})")
    for _ in range(WARMUP):
        for run in runs:
            run.tick(phases[0], record=False)
    for phase in phases:
        for _ in range(ticks):
            for run in runs:
                run.tick(phase)


def run_bench(
    variants: Sequence[str] = VARIANTS,
    ticks: int = 5000,
    phases: Sequence[str] = PHASES,
    robots: Sequence[Robot | str] | None = None,
    backend: str | None = None,
    controller: Callable[..., Any] = Controller,
) -> dict[str, Any]:
    """Per robot, variant and phase: median/p99/max in µs of each part (PARTS) and the real-time
    factor. Every (robot, variant) run advances in lockstep with the others, so that robots and
    variants are compared under the same host phases.

    robots: default every robot of the robots folder. backend: the QP backend instead of each
    robot's (its gains stay the robot's). controller: the class to time (same constructor and tick as
    Controller), e.g. an older version to compare with in the same process. Parts it does not report
    are left out.
    """
    robs = [load_robot(r) if isinstance(r, str) else r for r in (robots or available_robots())]
    runs: dict[tuple[str, str], BenchRun] = {}
    for rob in robs:
        params = for_robot(rob.spec)
        params = replace(params, qp_backend=backend) if backend else params
        for variant in variants:
            runs[(rob.name, variant)] = BenchRun(rob, variant, params, controller)
    run_lockstep(list(runs.values()), ticks, phases)
    out: dict[str, Any] = {
        "machine": machine(),
        "qp_backend": backend or for_robot(robs[0].spec).qp_backend,
        "ticks": ticks,
        "phases": list(phases),
        "robots": {
            rob.name: {
                "nv": int(rob.model.nv),
                "variants": {v: runs[(rob.name, v)].result(phases) for v in variants},
            }
            for rob in robs
        },
    }
    return out


def format_table(result: dict[str, Any]) -> str:
    """Markdown table: one row per robot, variant and phase, median / p99 in µs per part, and the RTF."""
    m = result["machine"]
    header = (
        f"backend {result['qp_backend']}, {result['ticks']} ticks per phase; {m['nproc']} × {m['cpu']}\n\n"
    )
    first = next(iter(next(iter(result["robots"].values()))["variants"].values()))
    parts = [p for p in PARTS if p in first[result["phases"][0]]["parts"]]
    lines = [
        "| robot (nv) | variant | phase | " + " | ".join(parts) + " | RTF |",
        "|---|---|---|" + "---:|" * (len(parts) + 1),
    ]
    notes = []
    for name, rr in result["robots"].items():
        for variant, rv in rr["variants"].items():
            for phase in result["phases"]:
                ph = rv[phase]
                cells = [f"{ph['parts'][p]['median']:.0f} / {ph['parts'][p]['p99']:.0f}" for p in parts]
                lines.append(
                    f"| {name} ({rr['nv']}) | {variant} | {phase} | "
                    + " | ".join(cells)
                    + f" | {ph['real_time_factor']:.1f} |"
                )
            if rv["fell"]:
                notes.append(f"{name}/{variant}: {rv['fell']}")
    tail = "\n\ncells: median / p99 in µs; RTF = simulated time / summed loop time"
    if notes:
        tail += "\nfell: " + "; ".join(notes)
    return header + "\n".join(lines) + tail + "\n"
