"""A finished run read back for replay: its time series → a MuJoCo qpos per logged row, and the
frame times of a video.

The time series logs the plant's true state in pinocchio's convention (experiment/loop.STATE_BASE,
then q_<joint>): base position, base quaternion (x, y, z, w), joint angles. That is all a replay
needs: re-posing MuJoCo's model from it (mj_kinematics) puts every body where the simulation had
it, to the round-off of the CSV's 9 significant digits. Rows are 200 Hz; a frame shows the last row
at or before its time (sample and hold: at most 5 ms old, and every drawn pose is one that happened).
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pandas as pd

from hwbc_cli.control.variants import REGISTRY, legend_order
from hwbc_cli.errors import HwbcError
from hwbc_cli.experiment.loop import STATE_BASE
from hwbc_cli.experiment.scenario import scenario_from_dict
from hwbc_cli.model.robot import Robot, load_robot
from hwbc_cli.model.state import quat_xyzw_to_wxyz
from hwbc_cli.model.supports import SupportContact, add_to_scene, with_supports
from hwbc_cli.results.store import run_status
from hwbc_cli.results.timeseries import read_timeseries

log = logging.getLogger(__name__)
RUN_FILES = ("run.json", "timeseries.csv")


@dataclass(frozen=True)
class Load:
    """A static load of the run's scenario (plant/disturbances.StaticLoad as run.json records it)."""

    target: str
    mass: float
    onset: float


@dataclass(frozen=True)
class PushShown:
    """A push of the run's scenario (plant/disturbances.Push as run.json records it: a force, or an
    impulse spread over its duration), world frame."""

    target: str
    force: tuple[float, float, float]  # N
    start: float
    end: float

    @property
    def magnitude(self) -> float:
        return math.hypot(*self.force)


def _pushes(scenario: dict[str, Any]) -> tuple[PushShown, ...]:
    out = []
    for p in scenario.get("pushes", []):
        duration = float(p["duration"])
        f = p["force"] if "force" in p else [x / duration for x in p["impulse"]]
        start = float(p["start"])
        out.append(
            PushShown(str(p["frame"]), (float(f[0]), float(f[1]), float(f[2])), start, start + duration)
        )
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Run:
    """One run folder: run.json and the time series (rows cut short by a killed writer dropped)."""

    folder: Path
    info: dict[str, Any]
    series: pd.DataFrame
    status: str  # ok | fell | interrupted | error (a `running` run whose process is gone: interrupted)
    reason: str
    loads: tuple[Load, ...] = field(default=())
    pushes: tuple[PushShown, ...] = field(default=())

    @property
    def variant(self) -> str:
        return str(self.info.get("variant", self.folder.name))

    @property
    def label(self) -> str:
        """The variant's paper label (control/variants.py), or its name if the registry lacks it."""
        v = REGISTRY.get(self.variant)
        return v.label if v is not None else self.variant

    @property
    def scenario(self) -> str:
        return str(self.info.get("scenario", {}).get("name", self.folder.parent.name))

    @property
    def paper(self) -> str:
        return str(self.info.get("scenario", {}).get("paper", ""))

    @property
    def robot(self) -> str:
        return str(self.info.get("robot", ""))

    @property
    def t(self) -> np.ndarray:
        return self.series["t"].to_numpy(dtype=float)

    @property
    def t_end(self) -> float:
        return float(self.series["t"].iloc[-1])


def is_run_dir(folder: Path) -> bool:
    return (Path(folder) / "run.json").is_file()


STATE_BOUND = 1e6  # m or rad: a pose beyond it is no pose a run reaches (a damaged file), not drawn


def _check_series(path: Path, series: pd.DataFrame) -> None:
    """HwbcError (one line) unless t increases strictly and the state columns (base_*, q_*) are finite
    and within STATE_BOUND: a damaged series is refused, never drawn as NaN or backwards in time."""
    t = pd.to_numeric(series["t"], errors="coerce").to_numpy(dtype=float)
    if not np.isfinite(t).all():
        raise HwbcError(f"{path}: t is not a finite number at row {int(np.argmin(np.isfinite(t))) + 2}")
    if (bad := np.flatnonzero(np.diff(t) <= 0)).size:
        raise HwbcError(
            f"{path}:{bad[0] + 3}: t = {t[bad[0] + 1]:g} s does not follow {t[bad[0]]:g} s (damaged?)"
        )
    state = [c for c in series.columns if c.startswith(("base_", "q_"))]
    values = series[state].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    ok = np.isfinite(values) & (np.abs(values) <= STATE_BOUND)
    if not ok.all():
        row, col = np.argwhere(~ok)[0]
        raise HwbcError(f"{path}:{row + 2}: {state[col]} = {values[row, col]:g} at t = {t[row]:g} s is no pose "
                        f"(not finite, or beyond {STATE_BOUND:g}): the series is damaged")  # fmt: skip


def load_run(folder: Path) -> Run:
    """A run folder as `hwbc run` writes it; HwbcError (one line) if it cannot be replayed."""
    folder = Path(folder)
    if not folder.is_dir():
        raise HwbcError(f"{folder}: no such folder")
    if not (folder / "run.json").is_file():
        raise HwbcError(
            f"{folder}: no run.json (a run folder holds run.json and timeseries.csv, as `hwbc run` writes them)"
        )
    try:
        info = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError) as exc:
        raise HwbcError(f"{folder / 'run.json'}: unreadable ({exc})") from None
    if not isinstance(info, dict) or not isinstance(info.get("scenario"), dict) or not info.get("robot"):
        raise HwbcError(f"{folder / 'run.json'}: not a run.json of hwbc (no scenario or robot in it)")
    path = folder / "timeseries.csv"
    if not path.is_file():
        scenario = info["scenario"].get("name", folder.parent.name)
        raise HwbcError(
            f"{folder}: no timeseries.csv (the committed results hold none: run it again, e.g. "
            f"`hwbc run scenarios/{scenario}.yaml --variant {info.get('variant', folder.name)} --out DIR`)"
        )
    try:
        series = read_timeseries(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise HwbcError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from None
    if series.empty or "t" not in series:
        raise HwbcError(f"{path}: no rows (the run ended before its first logged instant)")
    _check_series(path, series)
    status, reason = run_status(info)
    loads = tuple(
        Load(str(ld["frame"]), float(ld["mass"]), float(ld.get("onset", 0.0)))
        for ld in info["scenario"].get("loads", [])
    )
    return Run(folder, info, series, status, reason, loads, _pushes(info["scenario"]))


def scenario_runs(folder: Path) -> list[Path]:
    """The run folders of a scenario folder (its subfolders holding run.json), in the paper's legend
    order; folders of variants the registry does not know come last, by name."""
    folder = Path(folder)
    # a variant folder that is a symbolic link is not a run of this folder (it could point anywhere)
    subs = sorted(p for p in folder.iterdir() if not p.is_symlink() and p.is_dir() and is_run_dir(p)) if folder.is_dir() else []  # fmt: skip
    known = [v.name for v in legend_order([p.name for p in subs if p.name in REGISTRY])]
    return [folder / v for v in known] + [p for p in subs if p.name not in REGISTRY]


def resolve(path: Path) -> list[Path]:
    """The run folders that `hwbc render PATH` shows: PATH itself if it is a run folder, else the
    run folders inside it (a scenario folder: one tile per variant)."""
    path = Path(path)
    if not path.is_dir():
        raise HwbcError(f"{path}: no such folder (give a run folder or a scenario folder of `hwbc run`)")
    if is_run_dir(path):
        return [path]
    runs = scenario_runs(path)
    if not runs:
        raise HwbcError(
            f"{path}: neither a run folder (run.json, timeseries.csv) nor a scenario folder with "
            "variant folders in it"
        )
    return runs


def qpos_rows(series: pd.DataFrame, robot: Robot) -> np.ndarray:
    """(rows, nq) MuJoCo qpos of every logged row: the base pose and the joints from the time
    series, the locked joints at their locked values (robot.yaml), everything else at qpos0."""
    joints = [f"q_{j}" for j in robot.joint_names]
    base = STATE_BASE[:7]
    missing = [c for c in (*base, *joints) if c not in series]
    if missing:
        raise HwbcError(
            f"the time series lacks {len(missing)} state columns of robot {robot.name} "
            f"({', '.join(missing[:4])}{', …' if len(missing) > 4 else ''}): written by another hwbc "
            "version or for another robot"
        )
    sm, m = robot.state_map, robot.mj_model
    qpos = np.tile(m.qpos0, (len(series), 1))
    for name, value in robot.spec.locked_joints.items():
        qpos[:, m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = value
    b = series[list(base)].to_numpy(dtype=float)
    quat = b[:, 3:7] / np.linalg.norm(b[:, 3:7], axis=1, keepdims=True)  # 9 digits: renormalise
    a = sm.free_qpos
    qpos[:, a : a + 3] = b[:, :3]
    qpos[:, a + 3 : a + 7] = quat_xyzw_to_wxyz(quat)
    qpos[:, sm.qpos_idx] = series[joints].to_numpy(dtype=float)
    return qpos


class Replay:
    """A run's poses on a MuJoCo model of its robot (the robot's scene, or a model compiled from it
    with the same joints, e.g. with a render-only floor texture: video.scene_model)."""

    def __init__(self, run: Run, robot: Robot | None = None, model: mujoco.MjModel | None = None) -> None:
        self.run = run
        self.robot = robot or robot_of(run)
        self.model = model if model is not None else self.robot.mj_model
        if self.model.nq != self.robot.mj_model.nq:
            raise HwbcError(f"replay model of {self.robot.name}: {self.model.nq} qpos, the robot has "
                            f"{self.robot.mj_model.nq}")  # fmt: skip
        self.data = mujoco.MjData(self.model)
        self.t = run.t
        self.qpos = qpos_rows(run.series, self.robot)
        finite = np.isfinite(self.qpos).all(axis=1)
        if not finite.all():  # a run that ended in an error can log a last non-finite state
            self.qpos[~finite] = self.qpos[np.flatnonzero(finite)[-1]] if finite.any() else self.model.qpos0

    def index(self, t: float) -> int:
        """The row shown at time t: the last one at or before t (the first before the series starts)."""
        k = int(np.searchsorted(self.t, t + 1e-9, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)

    def pose(self, k: int) -> mujoco.MjData:
        """The model re-posed at row k (positions of every body, geom and site; no dynamics)."""
        self.data.qpos[:] = self.qpos[k]
        mujoco.mj_kinematics(self.model, self.data)
        return self.data

    def com(self, data: mujoco.MjData | None = None) -> np.ndarray:
        """The whole-body CoM of the posed model [m, W] (the model's masses: no plant model error)."""
        d = data if data is not None else self.data
        mass = self.model.body_mass
        return (mass @ d.xipos) / mass.sum()

    def site(self, name: str) -> int:
        """The site id of a role or contact name of the robot (hand_r, sole_l …)."""
        return self.robot.site_ids[name]


def robot_of(run: Run) -> Robot:
    """The robot the run used: its robot file, with the scenario's support contacts (a hand on a
    table: model/supports.py) if it had any."""
    robot = load_robot(run.robot)
    recorded = run.info.get("robot_digest")
    if recorded and recorded != robot.spec.digest:
        log.warning(
            "%s: robot %s's files changed since the run (digest %s, now %s): the replay poses today's model",
            run.folder, robot.name, recorded, robot.spec.digest,
        )  # fmt: skip
    return with_supports(robot, supports_of(run))


def supports_of(run: Run) -> tuple[SupportContact, ...]:
    """The support contacts of the run's scenario, read back from its resolved form in run.json."""
    resolved = run.info.get("scenario", {})
    if not resolved.get("contacts"):
        return ()
    try:
        return scenario_from_dict(resolved, source=str(run.folder / "run.json")).contacts
    except HwbcError as exc:
        log.warning(
            "%s: its support contacts cannot be read back (%s): the video shows none", run.folder, exc
        )
        return ()


def scene_spec_of(run: Run) -> mujoco.MjSpec:
    """The MjSpec of the run's scene (its robot's scene file, plus its supports): what a renderer
    compiles its own copy from."""
    robot = load_robot(run.robot)
    spec = mujoco.MjSpec.from_file(str(robot.spec.scene_file))
    add_to_scene(spec, robot, supports_of(run))
    return spec


def frame_times(t_start: float, t_end: float, fps: float, speed: float) -> np.ndarray:
    """Simulated times of a video's frames: t_start, then every speed/fps seconds up to t_end."""
    step = speed / fps
    n = int(math.floor((t_end - t_start) / step + 1e-9)) + 1
    return t_start + step * np.arange(max(n, 1))


def start_time(runs: list[Run]) -> float:
    """Videos start at the scenario's t = 0 (the settling before it is quiet standing), or at the
    first row of a run interrupted before then."""
    return min(max(0.0, float(r.t[0])) if r.t_end >= 0.0 else float(r.t[0]) for r in runs)
