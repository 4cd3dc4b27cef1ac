"""run(scenario, variant) → results on disk (DESIGN.md §10).

DIR/<scenario>/<variant>/timeseries.csv, run.json; DIR/<scenario>/summary.csv and figure.png/.pdf
are rebuilt from the variant folders by `finish_scenario`. Every file is written atomically.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import platform
import subprocess
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pinocchio as pin

from . import __version__
from .controller import Controller, Reference
from .errors import interrupt_in
from .metrics import position_error, rotation_error, summarize
from .robot import Robot, load_robot
from .scenario import Scenario
from .sim import Plant
from .trajectories import position_offset, rotation_offset

log = logging.getLogger(__name__)
LOG_EVERY = 5  # ticks between logged rows: 200 Hz at 1 kHz control
PACKAGES = (
    "pin",
    "mujoco",
    "casadi",
    "clarabel",
    "daqp",
    "numba",
    "numpy",
    "pandas",
    "matplotlib",
    "typer",
    "pyyaml",
)
Progress = Callable[[float], None]


@dataclass(frozen=True)
class RunRecord:
    scenario: str
    variant: str
    status: str  # ok | fell | interrupted | error
    reason: str
    folder: Path


def scenario_hash(scenario: Scenario) -> str:
    return hashlib.sha256(json.dumps(scenario.to_dict(), sort_keys=True).encode()).hexdigest()[:16]


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write to a temporary file in the same folder, then rename: never a half-written file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:  # also KeyboardInterrupt: no temporary file is left behind
        tmp.unlink(missing_ok=True)
        raise


# What a run's result depends on in the checkout; changes elsewhere (results/ itself, docs) do not
# make a run "-dirty".
SOURCES = ("hwbc_cli", "robots", "scenarios", "pyproject.toml")


def git_revision(root: Path | None = None) -> str:
    """HEAD of the checkout (hwbc's own by default), with "-dirty" if a tracked file of SOURCES
    differs from it."""
    try:
        root = root or Path(__file__).resolve().parent.parent
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no",
                                "--", *SOURCES], capture_output=True, text=True, timeout=5)  # fmt: skip
        return (
            out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
            if out.returncode == 0
            else "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for p in PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "missing"
    return out


class _References:
    """The scenario's reference trajectories composed with the poses captured at t = 0."""

    def __init__(self, scenario: Scenario, robot: Robot, base: Reference) -> None:
        self.base = base
        refs = scenario.references
        frames = ["com", *robot.hands.values()]
        self.pos = {f: position_offset(refs[f].position) for f in frames if f in refs}
        self.rot = {f: rotation_offset(refs[f].orientation) for f in frames if f in refs}
        _, self.signal = primary_signal(scenario)

    def at(self, t: float) -> Reference:
        b = self.base

        def pose(frame: str, p0: np.ndarray, R0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            p = p0 + self.pos[frame](t) if frame in self.pos else p0
            R = pin.exp3(self.rot[frame](t)) @ R0 if frame in self.rot else R0
            return p, R

        x_c, R_c = pose("com", b.x_c, b.R_c)
        hands = {h: pose(h, *b.hands[h]) for h in b.hands}
        return Reference(x_c=x_c, R_c=R_c, hands=hands, theta=b.theta)


def primary_signal(scenario: Scenario) -> tuple[str, Callable[[float], float]]:
    """The scalar shown on top of the paper-style figure: the first non-constant reference
    (projected on its direction/axis), or the total load force."""
    for frame, ref in scenario.references.items():
        for kind, spec, make in (
            ("position", ref.position, position_offset),
            ("orientation", ref.orientation, rotation_offset),
        ):
            if spec.kind == "constant":
                continue
            vec = spec.offset or spec.direction or spec.axis
            u = np.asarray(vec, float) / np.linalg.norm(np.asarray(vec, float))
            f = make(spec)
            who = "CoM" if frame == "com" else frame
            if kind == "position":
                return f"Desired {who} position offset [m]", lambda t, f=f, u=u: float(f(t) @ u)
            return f"Desired {who} orientation [deg]", lambda t, f=f, u=u: math.degrees(float(f(t) @ u))
    if scenario.loads:
        loads = scenario.loads
        return "External load force [N]", lambda t: sum(ld.mass * 9.81 for ld in loads if t >= ld.onset)
    return "Reference", lambda t: 0.0


def _columns(robot: Robot) -> list[str]:
    cols = ["t", "reference"]
    for f in ("com", *robot.hands.values()):
        cols += [f"ref_{f}_{a}" for a in ("x", "y", "z", "rx", "ry", "rz")]
        cols += [f"{f}_{a}" for a in ("x", "y", "z", "rx", "ry", "rz")]
    cols += [f"{h}_{e}" for h in robot.hands.values() for e in ("pos_err", "rot_err")]
    cols += ["com_pos_err", "com_rot_err"]
    comp = ("fx", "fy", "fz", "mx", "my", "mz")
    cols += [f"F_cmd_{s}_{c}" for s in robot.feet.values() for c in comp]
    cols += [f"F_meas_{s}_{c}" for s in robot.feet.values() for c in comp]
    cols += [f"tau_{j}" for j in robot.joint_names]
    cols += ["qp_status", "relaxed", "tick_us"]
    return cols


def run(
    scenario: Scenario,
    variant: str,
    out: Path,
    robot_name: str | None = None,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> RunRecord:
    """Simulate one scenario with one variant and write its folder. Never raises for a fall, an
    exception in the run (status `error`, traceback in run.json) or an interruption (`interrupted`):
    the time series up to then is written either way."""
    folder = out / scenario.name / variant
    folder.mkdir(parents=True, exist_ok=True)
    for stale in ("timeseries.csv", "run.json", *(f.name for f in folder.glob(".*.tmp*"))):
        (folder / stale).unlink(missing_ok=True)  # an older run's results never survive a new start
    for stale in ("summary.csv", "figure.png", "figure.pdf"):  # rebuilt by finish_scenario; until then
        (folder.parent / stale).unlink(missing_ok=True)  # no summary that disagrees with the folders
    started = time.time()
    rows: list[list[Any]] = []
    ticks: list[float] = []
    qp_status: dict[str, int] = {}
    status, reason, t_end = "ok", "", float("nan")
    trace = ""
    robot, plant = None, None
    try:
        robot = load_robot(robot_name or scenario.robot)
        ctrl = Controller(robot, variant, scenario.params)
        plant = Plant(robot, scenario.loads, scenario.plant)
        qpos, qvel = robot.standing_mj_state()
        plant.reset(qpos, qvel, t0=-scenario.settle_time)
        q, v = robot.state_map.to_pin(qpos, qvel)
        refs = _References(scenario, robot, ctrl.capture_reference(q))
        n_settle = round(scenario.settle_time / 1e-3)
        n_total = n_settle + round(scenario.duration / 1e-3)
        hands = list(robot.hands.values())
        log.info("%s/%s: simulating %d ticks", scenario.name, variant, n_total)
        for k in range(n_total):
            if k == n_settle:  # the scenario clock starts: capture the references
                refs = _References(scenario, robot, ctrl.capture_reference(q))
            t = round(plant.t, 9)  # MuJoCo adds 1e-3 per tick: 0.9999999999 is the tick at t = 1 s
            ref = refs.at(max(t, 0.0)) if k >= n_settle else refs.base
            res = ctrl.tick(q, v, ref)
            ticks.append(res.timing["tick"])
            qp_status[res.qp_status] = qp_status.get(res.qp_status, 0) + 1
            if k % LOG_EVERY == 0:
                rows.append(_row(t, refs.signal(t) if t >= 0 else 0.0, ref, res, plant, hands))
            plant.step(res.tau)
            qpos, qvel = plant.state()
            q, v = robot.state_map.to_pin(qpos, qvel)
            why = plant.fall_reason()
            if why:
                status, reason, t_end = "fell", f"{why} at t = {plant.t:.3f} s", plant.t
                break
            if stop is not None and k % 50 == 0 and stop():
                status, reason, t_end = (
                    "interrupted",
                    f"interrupted (batch stopped) at t = {plant.t:.3f} s",
                    plant.t,
                )
                break
            if progress is not None and k % 200 == 0:
                progress(k / n_total)
    except Exception as exc:  # one run's failure must not end the batch: record it
        t_end = plant.t if plant is not None else float("nan")
        if (interrupt := interrupt_in(exc)) is not None:  # a signal during a compiled kernel
            status, reason = "interrupted", f"interrupted ({str(interrupt) or 'SIGINT'}) at t = {t_end:.3f} s"
        else:
            log.debug("run %s/%s failed", scenario.name, variant, exc_info=True)
            where = f" at t = {t_end:.3f} s" if math.isfinite(t_end) else ""
            status, reason = "error", f"{type(exc).__name__}{where}: {exc}"
            trace = traceback.format_exc()
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM turned into KeyboardInterrupt("SIGTERM") by the CLI
        t_end = plant.t if plant is not None else float("nan")
        status, reason = "interrupted", f"interrupted ({str(exc) or 'SIGINT'}) at t = {t_end:.3f} s"
    if status == "ok" and plant is not None:
        t_end = plant.t
    if robot is not None and rows:
        df = pd.DataFrame(rows, columns=_columns(robot))
        write_atomic(folder / "timeseries.csv", df.to_csv(index=False, float_format="%.9g"))
    tick_us = np.array(ticks) * 1e6
    info = {
        "status": status,
        "reason": reason,
        "t_end": round(t_end, 6) if math.isfinite(t_end) else None,
        "scenario": scenario.to_dict(),
        "scenario_file": str(scenario.path),
        "scenario_hash": scenario_hash(scenario),
        "variant": variant,
        "robot": robot_name or scenario.robot,
        "hwbc_version": __version__,
        "git_revision": git_revision(),
        "packages": package_versions(),
        "contact": _contact_settings(plant.model) if plant is not None else {},
        "wall_time_s": round(time.time() - started, 3),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        "ticks": int(len(ticks)),
        "qp_status_ticks": qp_status,  # ticks per QP status; `failed` ticks held the previous torque
        "tick_us": {
            k: float(f(tick_us))
            for k, f in (("median", np.median), ("p99", lambda x: np.percentile(x, 99)), ("max", np.max))
        }
        if ticks
        else {},  # fmt: skip
        "log_every_ticks": LOG_EVERY,
        "threads": {
            k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
        },
    }
    if trace:
        info["traceback"] = trace
    write_atomic(folder / "run.json", json.dumps(info, indent=2) + "\n")
    if progress is not None:
        progress(1.0)
    return RunRecord(scenario.name, variant, status, reason, folder)


def _contact_settings(m) -> dict[str, Any]:  # type: ignore[no-untyped-def]
    import mujoco

    return {
        "timestep": float(m.opt.timestep),
        "integrator": mujoco.mjtIntegrator(m.opt.integrator).name,
        "cone": mujoco.mjtCone(m.opt.cone).name,
        "impratio": float(m.opt.impratio),
        "foot_geoms": [
            {"name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or str(g), "condim": int(m.geom_condim[g]),
             "friction": m.geom_friction[g].tolist(), "solref": m.geom_solref[g].tolist(),
             "solimp": m.geom_solimp[g].tolist()}
            for g in range(m.ngeom) if m.geom_contype[g] & 1 and m.geom_bodyid[g] != 0
        ],
    }  # fmt: skip


def _row(t: float, signal: float, ref: Reference, res, plant: Plant, hands: list[str]) -> list[Any]:  # type: ignore[no-untyped-def]
    d = res.dyn
    row: list[Any] = [round(t, 6), signal]
    poses = [("com", ref.x_c, ref.R_c, d.x_c, d.R_c)] + [(h, *ref.hands[h], d.p[h], d.R[h]) for h in hands]
    for _, p_d, R_d, p, R in poses:
        row += [*p_d, *pin.log3(R_d), *p, *pin.log3(R)]
    errs = {}
    for name, p_d, R_d, p, R in poses:
        errs[name] = (float(position_error(p, p_d)), float(rotation_error(R, R_d)))
    for h in hands:
        row += list(errs[h])
    row += list(errs["com"])
    row += [*res.F_bal, *plant.foot_wrenches(), *res.tau]
    row += [res.qp_status, "+".join(res.relaxed), round(res.timing["tick"] * 1e6, 1)]
    return row


def finish_scenario(scenario: Scenario, out: Path) -> pd.DataFrame:
    """Rebuild DIR/<scenario>/summary.csv (and the figure) from the variant folders of this
    exact scenario (same resolved-scenario hash); folders of another configuration are ignored."""
    from .plots import scenario_figure

    folder = out / scenario.name
    included, excluded = summary_sources(scenario, out)
    for variant, why in excluded.items():
        log.warning("%s left out of summary.csv: %s; rerun it or delete it", folder / variant, why)
    frames, series = [], {}
    for variant, info in included.items():
        df = pd.read_csv(folder / variant / "timeseries.csv")
        series[variant] = (df, info)
        frames.append(summarize(df, scenario.name, variant, scenario.evaluate, scenario.steady_state_window))
    summary = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if frames:
        write_atomic(folder / "summary.csv", summary.to_csv(index=False, float_format="%.9g"))
        scenario_figure(scenario, series, folder)
    else:  # nothing of this configuration left: an older summary or figure would mislead
        for name in ("summary.csv", "figure.png", "figure.pdf"):
            (folder / name).unlink(missing_ok=True)
    return summary


def summary_sources(scenario: Scenario, out: Path) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """The variant folders finish_scenario uses ({variant: run.json}) and those it leaves out
    ({variant: why}): only complete folders of this exact scenario (same resolved-scenario hash)."""
    folder, h = out / scenario.name, scenario_hash(scenario)
    included: dict[str, dict[str, Any]] = {}
    excluded: dict[str, str] = {}
    for variant in scenario.variants:
        vdir = folder / variant
        if not (vdir / "run.json").is_file() or not (vdir / "timeseries.csv").is_file():
            continue
        try:
            info = json.loads((vdir / "run.json").read_text())
        except (OSError, ValueError) as exc:
            excluded[variant] = f"unreadable run.json ({exc})"
            continue
        if not isinstance(info, dict) or info.get("scenario_hash") != h:
            excluded[variant] = f"from another configuration of {scenario.name} (other scenario hash)"
            continue
        included[variant] = info
    return included, excluded
