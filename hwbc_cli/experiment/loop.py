"""One run: a scenario with one variant, controller and plant in closed loop → an `Outcome`.

Nothing here touches the disk: the results store (results/store.py) writes the outcome, so an
executor (run/) can run this anywhere. Never raises for a fall, an exception in the run (status
`error`, with its traceback) or an interruption (`interrupted`): the time series up to then is in
the outcome either way.
"""

from __future__ import annotations

import logging
import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pandas as pd
from numba import njit

from hwbc_cli.control.controller import Controller, TickResult
from hwbc_cli.control.tasks import Reference
from hwbc_cli.errors import interrupt_in
from hwbc_cli.experiment.limits import JointLimitMonitor
from hwbc_cli.experiment.quantities import cop_excursion, pose_columns
from hwbc_cli.experiment.references import References
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.experiment.transitions import ContactSchedule
from hwbc_cli.model.constants import CONTROL_DT
from hwbc_cli.model.robot import Robot, load_robot
from hwbc_cli.model.supports import with_supports
from hwbc_cli.plant.plant import Plant

log = logging.getLogger(__name__)
LOG_EVERY = 5  # ticks between logged rows: 200 Hz at 1 kHz control
FLUSH_ROWS = 200  # rows per block handed to the sink: one simulated second
STOP_EVERY = 50  # ticks between two looks at the stop request
PROGRESS_EVERY = 200  # ticks between two progress reports
Progress = Callable[[float], None]
_AXES = ("x", "y", "z", "rx", "ry", "rz")
_WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
# The plant's true state in pinocchio's convention (model/state.py): base position and quaternion
# (x, y, z, w) in W, base twist (v, ω) in the base frame, then q_<joint>, dq_<joint>: enough to
# replay or inspect any logged instant.
STATE_BASE = [
    f"base_{a}" for a in ("x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz")
]
LABELS = ("qp_status", "relaxed")  # the time series' text columns, last; every other column is a number
PUSH_COLUMNS = ("push_fx", "push_fy", "push_fz")  # the pushes' applied force [N, W]; with pushes only


@dataclass
class Outcome:
    """What one run produced: its status and time series, and the facts run.json records."""

    scenario: Scenario
    variant: str
    status: str = "ok"  # ok | fell | interrupted | error
    reason: str = ""
    t_end: float = math.nan
    timeseries: pd.DataFrame | None = None  # 200 Hz rows (columns: `columns(robot)`) if run without a sink
    rows: int = 0  # rows logged (handed to the sink, or in `timeseries`)
    tick_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # controller time of every tick
    qp_status: dict[str, int] = field(default_factory=dict)  # ticks per QP status
    contact: dict[str, Any] = field(default_factory=dict)  # the plant's contact settings
    started: float = 0.0  # time.time() at the start
    wall_time_s: float = 0.0
    traceback: str = ""
    joint_limits: dict[str, Any] = field(default_factory=dict)  # limits.JointLimitMonitor.report()


def columns(robot: Robot, extra: tuple[str, ...] = ()) -> list[str]:
    """The time series' columns: poses by role, errors by quantity name, wrenches by contact name,
    the commanded torques, the plant's full state (STATE_BASE, q_<joint>, dq_<joint>), the tick time,
    then `extra` (the scenario's: `extra_columns`), the labels."""
    cols = ["t", "reference"]
    for f in ("com", *robot.hands):
        cols += [f"ref_{f}_{a}" for a in _AXES] + [f"{f}_{a}" for a in _AXES]
    cols += [f"{h}_{e}" for h in robot.hands for e in ("pos_err", "rot_err")]
    cols += ["com_pos_err", "com_rot_err"]
    cols += [f"F_cmd_{c}_{w}" for c in robot.contacts.names for w in _WRENCH]
    cols += [f"F_meas_{c}_{w}" for c in robot.contacts.names for w in _WRENCH]
    cols += [f"tau_{j}" for j in robot.joint_names]
    cols += STATE_BASE[:7] + [f"q_{j}" for j in robot.joint_names]
    cols += STATE_BASE[7:] + [f"dq_{j}" for j in robot.joint_names]
    cols += ["tick_us", *extra, *LABELS]
    return cols


def extra_columns(scenario: Scenario) -> tuple[str, ...]:
    """Columns only some scenarios log, so that the others' time series stay as they were: the
    pushes' force (PUSH_COLUMNS) with pushes, the CoP excursion when `evaluate` lists it."""
    return (
        *(PUSH_COLUMNS if scenario.pushes else ()),
        *(("cop_excursion",) if "cop_excursion" in scenario.evaluate else ()),
    )


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _put_row(
    block, i, t, signal, pose_at, ref_p, ref_R, buf, off, frames, F, w, tau, q, v, state_at, tick_us
):  # pragma: no cover (compiled)
    """Row i of the block: t, the signal, per role j (the CoM, then the hands) the 12 pose and 2
    error columns at pose_at[j] (pose_columns) from its reference (ref_p[j], ref_R[j]) and its pose
    in the tick's buffer (TickResult.raw: the CoM frame's, or frame frames[j]'s placement), then F, w,
    τ, q, v at state_at (_put_state) and the tick time. False (the state not written) if their sizes
    do not fill state_at."""
    row = block[i]
    row[0], row[1] = t, signal
    p, R = np.empty(3), np.empty((3, 3))
    for j in range(pose_at.shape[0]):
        if frames[j] < 0:
            a, b = off[0], off[1]
            for r in range(3):
                p[r] = buf[a + r]
                for c in range(3):
                    R[r, c] = buf[b + 3 * r + c]
        else:
            h = off[5] + 16 * frames[j]
            for r in range(3):
                p[r] = buf[h + 4 * r + 3]
                for c in range(3):
                    R[r, c] = buf[h + 4 * r + c]
        pose_columns(row, pose_at[j, 0], pose_at[j, 1], ref_p[j], ref_R[j], p, R)
    row[state_at[1]] = tick_us
    return _put_state(row, state_at, F, w, tau, q, v)


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _put_state(row, at, F, w, tau, q, v):  # pragma: no cover (compiled)
    """row[at[0] : at[1]] = F, w, τ, q, v in turn; False (nothing written) if their sizes do not
    sum to that span."""
    if F.shape[0] + w.shape[0] + tau.shape[0] + q.shape[0] + v.shape[0] != at[1] - at[0]:
        return False
    k = _copy(row, at[0], F)
    k = _copy(row, k, w)
    k = _copy(row, k, tau)
    k = _copy(row, k, q)
    _copy(row, k, v)
    return True


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False, inline="always")
def _copy(row, k, a):  # pragma: no cover (compiled)
    for i in range(a.shape[0]):
        row[k + i] = a[i]
    return k + a.shape[0]


class Sink(Protocol):
    """Where a run's rows go as it runs (the results store's time series file): `open` once with
    the column names, `write` a block of rows at least every simulated second, `close` on every exit
    path. An error raised here ends the run `error`; what was written before stays. The block is the
    run's own buffer, overwritten after the call: a sink copies what it keeps."""

    rows: int  # rows written so far; a write adds all its rows or none

    def open(self, columns: list[str]) -> None: ...

    def write(self, block: np.ndarray, labels: list[tuple[str, str]]) -> None: ...

    def close(self) -> None: ...


class _Run:
    """The state of one run while it goes: robot, controller, plant, references, the rows not yet
    handed to the sink (all of them without a sink)."""

    def __init__(self, scenario: Scenario, variant: str, sink: Sink | None) -> None:
        # a scenario's support contacts join the soles; their hands leave the interaction task
        robot = with_supports(load_robot(scenario.robot), scenario.contacts)
        # ... or join and leave it during the run (experiment/transitions.py): one structure per phase
        self.schedule: ContactSchedule | None = None
        self.ctrl: Controller | ContactSchedule
        if any(c.scheduled for c in scenario.contacts):
            self.ctrl = self.schedule = ContactSchedule(robot, variant, scenario.params, scenario.contacts)
            robot = self.schedule.robot  # every contact and every role that interacts at some time
        else:
            self.ctrl = Controller(robot, variant, scenario.params)
        self.robot = robot
        self.plant = Plant(robot, scenario.disturbances, scenario.plant)
        qpos, qvel = robot.standing_mj_state()
        self.plant.reset(qpos, qvel, t0=-scenario.settle_time)
        self.t = round(self.plant.t, 9)  # the plant's time at the next tick, rounded (tick)
        self.q, self.v = robot.state_map.to_pin(qpos, qvel)
        self.scenario = scenario
        self.refs = self._capture()
        self.n_settle = round(scenario.settle_time / CONTROL_DT)
        self.n_total = self.n_settle + round(scenario.duration / CONTROL_DT)
        self.limits = JointLimitMonitor(robot.joint_names, robot.q_range, CONTROL_DT)
        self._qpos_idx = robot.state_map.qpos_idx  # where the joints stand in MuJoCo's qpos
        self.columns = columns(robot, extra_columns(scenario))
        self.pushes = scenario.pushes
        self.cop = (
            (
                (self.plant.contacts.array("x_min"), self.plant.contacts.array("x_max")),
                (self.plant.contacts.array("y_min"), self.plant.contacts.array("y_max")),
            )
            if "cop_excursion" in scenario.evaluate
            else None
        )
        # noise, quantization or delay between plant and controller: the true state is logged apart
        self.sensed = scenario.plant.sensing.active
        self.sink = sink
        self.block = np.empty((FLUSH_ROWS, len(self.columns) - len(LABELS)))
        at = {c: i for i, c in enumerate(self.columns)}
        # where each role's 12 pose columns and 2 error columns start: the CoM, then the hands
        self._pose_at = np.array([(at[f"ref_{f}_x"], at[f"{f}_pos_err"]) for f in ("com", *robot.hands)])
        self._ref: Reference | None = None  # the reference whose poses _ref_p, _ref_R hold
        self._ref_p, self._ref_R = np.zeros((len(self._pose_at), 3)), np.zeros((len(self._pose_at), 3, 3))
        self._index: dict[str, int] | None = None  # the frame index _frames was made from
        self._frames = np.zeros(0, dtype=np.int64)
        # F_cmd, F_meas, τ, q, v: one run of columns, [start, end)
        first = (
            f"F_cmd_{robot.contacts.names[0]}_fx" if robot.contacts.names else "tau_" + robot.joint_names[0]
        )
        self._state_at = np.array([at[first], at["tick_us"]], dtype=np.int64)
        self.labels: list[tuple[str, str]] = []
        self.blocks: list[tuple[np.ndarray, list[tuple[str, str]]]] = []  # without a sink
        self.rows = 0  # rows logged in all
        self.ticks = np.empty(self.n_total)
        self.k = 0  # ticks done
        self.qp_status: dict[str, int] = {}

    def _capture(self) -> References:
        return References(self.scenario, self.robot.hands, self.ctrl.capture_reference(self.q))

    def tick(self, k: int) -> str | None:
        """Advance one control period; the fall reason, if the robot fell."""
        if k == self.n_settle:  # the scenario clock starts: capture the references
            self.refs = self._capture()
        t = self.t
        ref = self.refs.at(max(t, 0.0)) if k >= self.n_settle else self.refs.base
        if self.schedule is not None:  # the task structure and contact loads of time t
            ref = self.schedule.prepare(t, self.q, ref)
        res = self.ctrl.tick(self.q, self.v, ref)
        self.ticks[k] = res.timing["tick"]
        self.k = k + 1
        self.qp_status[res.qp_status] = self.qp_status.get(res.qp_status, 0) + 1
        if k % LOG_EVERY == 0:
            self._log(t, self.refs.signal(t) if t >= 0 else 0.0, ref, res)
        self.plant.step(res.tau)
        self.q, self.v = self.plant.measured_pin_state()  # what the controller's sensors report
        self.t = round(self.plant.t, 9)  # the next tick's; MuJoCo adds 1e-3 per tick: 0.9999999999 is 1 s
        self.limits.update(self.t, self.plant.qpos, self._qpos_idx)
        return self.plant.fall_reason()

    def _log(self, t: float, signal: float, ref: Reference, res: TickResult) -> None:
        """One row into the block (numbers) and the labels (QP status, relaxed stages); a full block
        goes to the sink. One compiled call writes the numbers straight into the block's row (each
        numpy call on a 3-vector would cost more than its arithmetic: this runs 200 times per
        simulated second)."""
        if ref is not self._ref:  # the references' poses stacked as the row kernel takes them
            self._ref = ref
            self._ref_p[0], self._ref_R[0] = ref.x_c, ref.R_c
            for j, h in enumerate(self.robot.hands, start=1):
                self._ref_p[j], self._ref_R[j] = ref.hands[h]
        buf, off, index = res.raw()
        if index is not self._index:  # the frames' rows in the tick's buffer (one layout per structure)
            self._index, self._frames = index, np.array([-1, *(index[h] for h in self.robot.hands)])
        q, v = self.q, self.v  # the true state: what the controller was given, unless sensing is modelled
        if self.sensed:
            q, v = self.robot.state_map.to_pin(self.plant.data.qpos, self.plant.data.qvel)
        wrenches = self.plant.contact_wrenches()
        i = len(self.labels)
        ok = _put_row(
            self.block, i, round(t, 6), signal, self._pose_at, self._ref_p, self._ref_R, buf, off, self._frames,
            res.F_bal, wrenches, res.tau, q, v, self._state_at, round(res.timing["tick"] * 1e6, 1),
        )  # fmt: skip
        if not ok:
            raise ValueError(f"logged row: {self._state_at[1] - self._state_at[0]} state columns expected")
        end = self._state_at[1]
        if self.pushes:  # the force the plant applies in the period that starts now
            end += 3
            self.block[i, end - 2 : end + 1] = np.sum([p.force_vector(t) for p in self.pushes], axis=0)
        if self.cop is not None:
            self.block[i, end + 1] = float(cop_excursion(wrenches, *self.cop))
        self.labels.append((res.qp_status, "+".join(res.relaxed)))
        self.rows += 1
        if len(self.labels) == FLUSH_ROWS:
            self.flush()

    def flush(self) -> None:
        """Hand the rows logged since the last flush to the sink (or keep them, without one)."""
        n = len(self.labels)
        if not n:
            return
        labels = self.labels
        if self.sink is None:
            self.blocks.append((self.block[:n].copy(), labels))
            self.labels = []
            return
        before = self.sink.rows
        try:
            self.sink.write(self.block[:n], labels)  # the sink copies what it keeps (Sink)
        finally:  # an interruption before the write keeps the rows for the last flush; after it, not
            if self.sink.rows - before >= n:
                self.labels = []

    def outcome(self, out: Outcome) -> None:
        """Fill `out` with what this run has produced so far."""
        if self.blocks:
            out.timeseries = frame(self.columns, self.blocks)
        out.rows = self.rows
        out.tick_s = self.ticks[: self.k].copy()
        out.qp_status = self.qp_status
        out.contact = self.plant.settings()
        out.joint_limits = self.limits.report()
        if warning := self.limits.warning():
            log.warning("%s/%s: %s", self.scenario.name, out.variant, warning)


def frame(cols: list[str], blocks: list[tuple[np.ndarray, list[tuple[str, str]]]]) -> pd.DataFrame:
    """The time series as a DataFrame (columns `cols`) from blocks of (numbers, labels)."""
    numbers = [c for c in cols if c not in LABELS]
    df = pd.DataFrame(np.concatenate([b for b, _ in blocks]), columns=numbers)
    labels = [lab for _, labs in blocks for lab in labs]
    for j, name in enumerate(LABELS):
        df[name] = [lab[j] for lab in labels]
    return df[cols]


def simulate(
    scenario: Scenario,
    variant: str,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
    sink: Sink | None = None,
) -> Outcome:
    """Simulate one scenario with one variant (the scenario names its robot). progress(fraction) is
    called now and then; stop() is asked every STOP_EVERY ticks and ends the run `interrupted`.

    With a sink the rows go to it a simulated second at a time and on every way out (a fall, an
    error, an interruption), and are not kept: memory stays flat however long the run. Without one
    they are returned in `Outcome.timeseries`."""
    out = Outcome(scenario, variant, started=time.time())
    run: _Run | None = None
    try:
        run = _Run(scenario, variant, sink)
        if sink is not None:
            sink.open(run.columns)
        log.info("%s/%s: simulating %d ticks", scenario.name, variant, run.n_total)
        for k in range(run.n_total):
            if why := run.tick(k):
                out.status, out.reason = "fell", f"{why} at t = {run.plant.t:.3f} s"
                break
            if stop is not None and k % STOP_EVERY == 0 and stop():
                out.status, out.reason = (
                    "interrupted",
                    f"interrupted (batch stopped) at t = {run.plant.t:.3f} s",
                )
                break
            if progress is not None and k % PROGRESS_EVERY == 0:
                progress(k / run.n_total)
    except Exception as exc:  # one run's failure must not end the batch: record it
        _failed(out, exc, run)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM turned into KeyboardInterrupt("SIGTERM") by the CLI
        _interrupted(out, exc, run)
    if run is not None:
        out.t_end = run.plant.t
        _close(out, run)
        run.outcome(out)
    out.wall_time_s = time.time() - out.started
    if progress is not None:
        progress(1.0)
    return out


def _close(out: Outcome, run: _Run) -> None:
    """The last rows to the sink and the sink closed; a failure there (a full disk) makes the run an
    `error`, keeping what happened before in the reason."""
    try:
        try:
            run.flush()
        finally:
            if run.sink is not None:
                run.sink.close()
    except Exception as exc:
        out.status = "error"
        if isinstance(exc, OSError) and exc.strerror and exc.strerror in out.reason:
            return  # the same failure again (a full disk): the reason says it already
        why = f"writing the time series failed: {_describe(exc)}"
        out.reason = f"{out.reason}; then {why}" if out.reason else f"{why} (t = {run.plant.t:.3f} s)"
        out.traceback = out.traceback or traceback.format_exc()


def _failed(out: Outcome, exc: Exception, run: _Run | None) -> None:
    if (interrupt := interrupt_in(exc)) is not None:  # a signal during a compiled kernel
        _interrupted(out, interrupt, run)
        return
    log.debug("run %s/%s failed", out.scenario.name, out.variant, exc_info=True)
    where = f" at t = {run.plant.t:.3f} s" if run is not None else ""
    if isinstance(exc, OSError) and exc.strerror:  # a full disk: the rows written before it stay
        out.status, out.reason = "error", f"{exc.strerror}{where}: {exc.filename} (the rows before are kept)"
    else:
        out.status, out.reason = "error", f"{type(exc).__name__}{where}: {exc}"
    out.traceback = traceback.format_exc()


def _describe(exc: Exception) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.strerror}: {exc.filename}"
    return f"{type(exc).__name__}: {exc}"


def _interrupted(out: Outcome, exc: KeyboardInterrupt, run: _Run | None) -> None:
    t_end = run.plant.t if run is not None else math.nan
    out.status, out.reason = "interrupted", f"interrupted ({str(exc) or 'SIGINT'}) at t = {t_end:.3f} s"
