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
from typing import Any

import numpy as np
import pandas as pd
import pinocchio as pin

from hwbc_cli.control.controller import Controller, TickResult
from hwbc_cli.control.tasks import Reference
from hwbc_cli.errors import interrupt_in
from hwbc_cli.experiment.limits import JointLimitMonitor
from hwbc_cli.experiment.quantities import position_error, rotation_error
from hwbc_cli.experiment.references import References
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.model.constants import CONTROL_DT
from hwbc_cli.model.robot import Robot, load_robot
from hwbc_cli.plant.plant import Plant

log = logging.getLogger(__name__)
LOG_EVERY = 5  # ticks between logged rows: 200 Hz at 1 kHz control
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


@dataclass
class Outcome:
    """What one run produced: its status and time series, and the facts run.json records."""

    scenario: Scenario
    variant: str
    status: str = "ok"  # ok | fell | interrupted | error
    reason: str = ""
    t_end: float = math.nan
    timeseries: pd.DataFrame | None = None  # 200 Hz rows (columns: `columns(robot)`), None if no tick ran
    tick_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # controller time of every tick
    qp_status: dict[str, int] = field(default_factory=dict)  # ticks per QP status
    contact: dict[str, Any] = field(default_factory=dict)  # the plant's contact settings
    started: float = 0.0  # time.time() at the start
    wall_time_s: float = 0.0
    traceback: str = ""
    joint_limits: dict[str, Any] = field(default_factory=dict)  # limits.JointLimitMonitor.report()


def columns(robot: Robot) -> list[str]:
    """The time series' columns: poses by role, errors by quantity name, wrenches by contact name,
    the commanded torques, the plant's full state (STATE_BASE, q_<joint>, dq_<joint>)."""
    cols = ["t", "reference"]
    for f in ("com", *robot.hands):
        cols += [f"ref_{f}_{a}" for a in _AXES] + [f"{f}_{a}" for a in _AXES]
    cols += [f"{h}_{e}" for h in robot.hands for e in ("pos_err", "rot_err")]
    cols += ["com_pos_err", "com_rot_err"]
    cols += [f"F_cmd_{c}_{w}" for c in robot.contacts.names for w in _WRENCH]
    cols += [f"F_meas_{c}_{w}" for c in robot.contacts.names for w in _WRENCH]
    cols += [f"tau_{j}" for j in robot.joint_names]
    cols += STATE_BASE + [f"q_{j}" for j in robot.joint_names] + [f"dq_{j}" for j in robot.joint_names]
    cols += ["qp_status", "relaxed", "tick_us"]
    return cols


class _Run:
    """The state of one run while it goes: robot, controller, plant, references, the rows so far."""

    def __init__(self, scenario: Scenario, variant: str) -> None:
        self.robot = robot = load_robot(scenario.robot)
        self.ctrl = Controller(robot, variant, scenario.params)
        self.plant = Plant(robot, scenario.disturbances, scenario.plant)
        qpos, qvel = robot.standing_mj_state()
        self.plant.reset(qpos, qvel, t0=-scenario.settle_time)
        self.q, self.v = robot.state_map.to_pin(qpos, qvel)
        self.scenario = scenario
        self.refs = self._capture()
        self.n_settle = round(scenario.settle_time / CONTROL_DT)
        self.n_total = self.n_settle + round(scenario.duration / CONTROL_DT)
        self.limits = JointLimitMonitor(robot.joint_names, robot.q_range, CONTROL_DT)
        self.rows: list[list[Any]] = []
        self.ticks: list[float] = []
        self.qp_status: dict[str, int] = {}

    def _capture(self) -> References:
        return References(self.scenario, self.robot.hands, self.ctrl.capture_reference(self.q))

    def tick(self, k: int) -> str | None:
        """Advance one control period; the fall reason, if the robot fell."""
        if k == self.n_settle:  # the scenario clock starts: capture the references
            self.refs = self._capture()
        t = round(self.plant.t, 9)  # MuJoCo adds 1e-3 per tick: 0.9999999999 is the tick at t = 1 s
        ref = self.refs.at(max(t, 0.0)) if k >= self.n_settle else self.refs.base
        res = self.ctrl.tick(self.q, self.v, ref)
        self.ticks.append(res.timing["tick"])
        self.qp_status[res.qp_status] = self.qp_status.get(res.qp_status, 0) + 1
        if k % LOG_EVERY == 0:
            self.rows.append(self._row(t, self.refs.signal(t) if t >= 0 else 0.0, ref, res))
        self.plant.step(res.tau)
        qpos, qvel = self.plant.measured_state()  # what the controller's sensors report
        self.q, self.v = self.robot.state_map.to_pin(qpos, qvel)
        self.limits.update(round(self.plant.t, 9), self.plant.data.qpos[self.robot.state_map.qpos_idx])
        return self.plant.fall_reason()

    def _row(self, t: float, signal: float, ref: Reference, res: TickResult) -> list[Any]:
        d = res.dyn
        row: list[Any] = [round(t, 6), signal]
        poses = [("com", ref.x_c, ref.R_c, d.x_c, d.R_c)]
        poses += [(h, *ref.hands[h], d.p[h], d.R[h]) for h in self.robot.hands]
        errs = {}
        for name, p_d, R_d, p, R in poses:
            row += [*p_d, *pin.log3(R_d), *p, *pin.log3(R)]
            errs[name] = (float(position_error(p, p_d)), float(rotation_error(R, R_d)))
        for h in self.robot.hands:
            row += list(errs[h])
        row += list(errs["com"])
        row += [*res.F_bal, *self.plant.contact_wrenches(), *res.tau]
        q, v = self.robot.state_map.to_pin(self.plant.data.qpos, self.plant.data.qvel)
        n = self.robot.n
        row += [*q[:7], *v[:6], *q[7 : 7 + n], *v[6 : 6 + n]]
        row += [res.qp_status, "+".join(res.relaxed), round(res.timing["tick"] * 1e6, 1)]
        return row

    def outcome(self, out: Outcome) -> None:
        """Fill `out` with what this run has produced so far."""
        if self.rows:
            out.timeseries = pd.DataFrame(self.rows, columns=columns(self.robot))
        out.tick_s = np.array(self.ticks)
        out.qp_status = self.qp_status
        out.contact = self.plant.settings()
        out.joint_limits = self.limits.report()
        if warning := self.limits.warning():
            log.warning("%s/%s: %s", self.scenario.name, out.variant, warning)


def simulate(
    scenario: Scenario,
    variant: str,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> Outcome:
    """Simulate one scenario with one variant (the scenario names its robot). progress(fraction) is
    called now and then; stop() is asked every STOP_EVERY ticks and ends the run `interrupted`."""
    out = Outcome(scenario, variant, started=time.time())
    run: _Run | None = None
    try:
        run = _Run(scenario, variant)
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
        run.outcome(out)
    out.wall_time_s = time.time() - out.started
    if progress is not None:
        progress(1.0)
    return out


def _failed(out: Outcome, exc: Exception, run: _Run | None) -> None:
    if (interrupt := interrupt_in(exc)) is not None:  # a signal during a compiled kernel
        _interrupted(out, interrupt, run)
        return
    log.debug("run %s/%s failed", out.scenario.name, out.variant, exc_info=True)
    where = f" at t = {run.plant.t:.3f} s" if run is not None else ""
    out.status, out.reason = "error", f"{type(exc).__name__}{where}: {exc}"
    out.traceback = traceback.format_exc()


def _interrupted(out: Outcome, exc: KeyboardInterrupt, run: _Run | None) -> None:
    t_end = run.plant.t if run is not None else math.nan
    out.status, out.reason = "interrupted", f"interrupted ({str(exc) or 'SIGINT'}) at t = {t_end:.3f} s"
