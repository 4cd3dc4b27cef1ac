"""Contact transitions (experiment/transitions.py, scenarios/multi_contact/hand_to_table.yaml): the
schedule's schema, the load scale, the QP's runtime contact bounds, and in closed loop the right hand
reaching a table, carrying load while the CoM shifts, and letting go, with bounded jumps per tick."""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest
import yaml
from helpers import ROOT

from hwbc_cli.control.controller import Controller
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import ScenarioError
from hwbc_cli.experiment.loop import Outcome, _Run
from hwbc_cli.experiment.scenario import load_scenario, scenario_from_dict
from hwbc_cli.model.constants import CONTROL_DT
from hwbc_cli.model.robot import load_robot
from hwbc_cli.model.supports import releasing, with_supports
from hwbc_cli.results.store import scenario_hash

FILE = ROOT / "scenarios" / "multi_contact" / "hand_to_table.yaml"
BASE = yaml.safe_load(FILE.read_text())
HAND = "contacts.hand_r"
# The bounds on the per-tick change of the commanded torques (max over joints) and contact forces
# (max over the force components of all three contacts), README "Contact transitions":
# - at a switch the hand's force is pinned to 0 (load scale 0), so what jumps is the interaction
#   spring's press on the table (K_hand x the reference 2 mm below the table top: 1.2 N on TORO),
#   which the soles take over, and the re-projection of the CoM and posture tasks: measured at most
#   0.61 N·m / 2.1 N at engage and 0.14 N·m / 0.49 N at release on TORO (Talos, not tested here:
#   1.02 N·m / 4.2 N and 1.04 N·m / 1.3 N);
# - during a ramp the cap s·f_max rises or falls by f_max · dt / ramp = 0.12 N per tick on the hand
#   and the soles follow: at most 0.15 N·m / 0.47 N per tick (Talos 0.17 N·m / 0.51 N).
# Quiet standing changes them by 1e-4 per tick, the CoM shift by 0.06 N·m / 0.06 N. Without the cap
# and ramp (test_without_the_ramp_the_switch_jumps) the QP loads the hand in one tick: 37 N·m / 42 N.
SWITCH_TAU, SWITCH_F = 1.5, 5.0  # N·m, N per tick at a switch (both robots)
RAMP_TAU, RAMP_F = 0.3, 1.0  # N·m, N per tick during a ramp


def _with(path: str, value) -> dict:
    d = copy.deepcopy(BASE)
    *head, last = path.split(".")
    node = d
    for k in head:
        node = node[k]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return d


BAD = [
    (f"{HAND}.f_max", None, f"{HAND}.f_max: required with engage or release"),
    (f"{HAND}.f_max", 15.0, f"{HAND}.f_max: 15 N is below f_des 20 N"),
    (f"{HAND}.ramp", 0.0, f"{HAND}.ramp: 0 must be >= 0.001"),
    (f"{HAND}.ramp", 100.0, f"{HAND}.ramp: 100 must be <= 60"),
    (f"{HAND}.release", 1.8, f"{HAND}.release: 1.8 s is before the load is ramped in"),
    (f"{HAND}.release", 7.6, f"{HAND}.release: the hand leaves the support at release + ramp = 8.1 s"),
    (f"{HAND}.engage", -1.0, f"{HAND}.engage: -1 must be >= 0"),
    (f"{HAND}.lift", 0.5, f"{HAND}.lift: 0.5 must be <= 0.3"),
    (f"{HAND}.when", 1.0, f"{HAND}.when: unknown key"),
]


@pytest.mark.parametrize(("path", "value", "expected"), BAD, ids=[b[2].split(":")[1].strip() for b in BAD])
def test_a_bad_schedule_is_one_problem_naming_its_field(path: str, value, expected: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(_with(path, value))
    assert len(exc.value.problems) == 1, exc.value.problems
    assert exc.value.problems[0].startswith(f"<dict>: {expected}"), exc.value.problems[0]


def test_a_schedule_belongs_to_its_keys() -> None:
    d = _with(f"{HAND}.release", None)  # engage only: lift has nothing to follow
    with pytest.raises(ScenarioError, match=r"hand_r.lift: needs release"):
        scenario_from_dict(d)
    del d["contacts"]["hand_r"]["lift"]
    d["contacts"]["hand_r"]["engage"] = 7.8
    with pytest.raises(
        ScenarioError, match=r"hand_r.engage: the load is ramped in until 8.3 s, after the run"
    ):
        scenario_from_dict(d)
    d = yaml.safe_load((ROOT / "scenarios" / "multi_contact" / "hand_on_table.yaml").read_text())
    d["contacts"]["hand_r"]["ramp"] = 0.5  # no schedule: a ramp of nothing
    with pytest.raises(ScenarioError, match=r"hand_r.ramp: needs engage or release"):
        scenario_from_dict(d)
    d["contacts"]["hand_r"].pop("ramp")
    d["evaluate"] = ["com_pos_err", "hand_r_pos_err"]  # unscheduled: the hand is no interaction task
    with pytest.raises(ScenarioError, match=r"hand_r is a support contact"):
        scenario_from_dict(d)


def test_the_schedule_round_trips_and_only_given_keys_are_written() -> None:
    s = load_scenario(FILE)
    (c,) = s.contacts
    assert (c.engage, c.release, c.ramp, c.f_max, c.lift) == (1.5, 5.5, 0.5, 60.0, 0.03)
    again = scenario_from_dict(s.to_dict())
    assert again.contacts == s.contacts and scenario_hash(again) == scenario_hash(s)
    static = load_scenario(ROOT / "scenarios" / "multi_contact" / "hand_on_table.yaml")
    written = static.to_dict()["contacts"]["hand_r"]
    assert not {"engage", "release", "ramp", "f_max", "lift"} & set(written)


def test_the_load_scale_ramps_in_and_out() -> None:
    (c,) = load_scenario(FILE).contacts
    for t, s, on in ((-1.0, 0.0, False), (1.499, 0.0, False), (1.5, 0.0, True), (1.75, 0.5, True),
                     (3.0, 1.0, True), (5.75, 0.5, True), (5.999, 0.002, True), (6.0, 0.0, False)):  # fmt: skip
        assert c.engaged(t) is on and c.load_scale(t) == pytest.approx(s), t
    static = replace(c, engage=None, release=None)
    assert static.engaged(-5.0) and static.load_scale(-5.0) == 1.0


@pytest.fixture(scope="module")
def robot():
    return with_supports(load_robot("toro"), load_scenario(FILE).contacts)


def test_releasing_gives_the_hand_back_to_the_interaction_task(robot) -> None:
    off = releasing(robot, ("hand_r",))
    assert off.contacts.names == ("sole_r", "sole_l") and off.hands == ("hand_r", "hand_l")
    # the interaction frame is the contact frame: the same point on and off the support
    assert off.frame_ids["hand_r"] == robot.frame_ids["hand_r"] == robot.model.getFrameId("hand_r_contact")
    assert releasing(robot, ()) is robot


def test_at_load_scale_zero_the_hand_carries_nothing_and_scale_one_restores_it(robot) -> None:
    ctrl = Controller(robot, "int_over_com")
    q, v = robot.q_stand.copy(), np.zeros(robot.model.nv)
    ref = ctrl.capture_reference(q)
    F1 = ctrl.tick(q, v, ref).F_bal
    ctrl.scale_contact_loads({"hand_r": 0.0})
    res = ctrl.tick(q, v, ref)
    assert res.qp_status == "optimal"
    np.testing.assert_allclose(res.F_bal[12:17], 0.0, atol=1e-9)  # m_z: weighted 1e6, ~0
    assert abs(res.F_bal[17]) < 1e-6
    ctrl.scale_contact_loads({"hand_r": 0.5})
    res = ctrl.tick(q, v, ref)
    assert 0.5 * 10.0 - 1e-6 <= res.F_bal[14] <= 0.5 * 60.0 + 1e-6
    # the rows rewritten in place give what a controller built with the scaled contact gives
    (c,) = load_scenario(FILE).contacts
    half = replace(c, f_min=0.5 * c.f_min, f_des=0.5 * c.f_des, f_max=0.5 * (c.f_max or 0.0))
    fresh = Controller(with_supports(load_robot("toro"), (half,)), "int_over_com")
    np.testing.assert_allclose(fresh.tick(q, v, ref).F_bal, res.F_bal, atol=1e-9)
    ctrl.scale_contact_loads({"hand_r": 1.0})
    np.testing.assert_allclose(ctrl.tick(q, v, ref).F_bal, F1, atol=1e-9)


# ---- closed loop ---------------------------------------------------------------------------------


class PerTick:
    """One run of a scenario with the commanded torque and wrenches of every tick (the time series
    has every 5th)."""

    def __init__(self, scenario, variant: str) -> None:
        run = _Run(scenario, variant, None)
        ts, taus, Fs = [], [], []
        tick = run.ctrl.tick

        def record(q, v, ref):
            res = tick(q, v, ref)
            taus.append(res.tau.copy())
            Fs.append(res.F_bal.copy())
            return res

        run.ctrl.tick = record  # type: ignore[method-assign]
        self.fell = None
        for k in range(run.n_total):
            ts.append(round(run.plant.t, 9))
            if why := run.tick(k):
                self.fell = why
                break
        self.t, self.tau, self.F = np.array(ts), np.array(taus), np.array(Fs)
        self.out = Outcome(scenario, variant)
        run.outcome(self.out)
        self.switches = run.schedule.switches if run.schedule is not None else []

    def jumps(self, lo: float, hi: float) -> tuple[float, float]:
        """max |Δτ| and max |ΔF| (forces) per tick over the ticks in [lo, hi)."""
        m = (self.t[1:] >= lo - 1e-9) & (self.t[1:] < hi - 1e-9)
        dF = np.abs(np.diff(self.F, axis=0))[m].reshape(int(m.sum()), -1, 6)[:, :, :3]
        return float(np.abs(np.diff(self.tau, axis=0))[m].max()), float(dF.max())


_RUNS: dict[tuple[str, str], PerTick] = {}


def run(variant: str, nocap: bool = False) -> PerTick:
    key = (variant, "nocap" if nocap else "")
    if key not in _RUNS:
        s = load_scenario(FILE)
        if nocap:  # no cap, a one-tick ramp: the QP's free choice from the first tick
            s = replace(s, contacts=(replace(s.contacts[0], f_max=1962.0, ramp=CONTROL_DT),))
        _RUNS[key] = PerTick(s, variant)
    return _RUNS[key]


@pytest.mark.slow
@pytest.mark.parametrize("variant", VARIANTS)
def test_the_switches_and_ramps_jump_less_than_the_bound(variant: str) -> None:
    r = run(variant)
    assert r.fell is None and r.out.qp_status == {"optimal": r.t.size}
    assert r.switches == [(1.5, "hand_r", "engage"), (6.0, "hand_r", "release")]
    for t_switch in (1.5, 6.0):
        tau, F = r.jumps(t_switch, t_switch + 1e-3)
        assert tau < SWITCH_TAU and F < SWITCH_F, (t_switch, tau, F)
    for lo, hi in ((1.501, 2.0), (5.5, 5.9995)):
        tau, F = r.jumps(lo, hi)
        assert tau < RAMP_TAU and F < RAMP_F, (lo, tau, F)
    quiet_tau, quiet_F = r.jumps(-1.0, 0.0)
    assert quiet_tau < 1e-2 and quiet_F < 1e-2


@pytest.mark.slow
def test_without_the_ramp_the_switch_jumps() -> None:
    """The reason for the cap: with none, the QP loads the hand to its optimum in one tick."""
    tau, F = run("int_over_com", nocap=True).jumps(1.5, 1.502)
    assert tau > 10 * SWITCH_TAU and F > 5 * SWITCH_F  # measured 37 N·m, 42 N


@pytest.mark.slow
@pytest.mark.parametrize("variant", VARIANTS)
def test_the_hand_touches_carries_its_cap_and_lets_go(variant: str) -> None:
    df = run(variant).out.timeseries
    before = df[(df.t >= 1.2) & (df.t < 1.5)]
    assert (before.F_meas_hand_r_fz > 0.3).all() and (before.F_cmd_hand_r_fz == 0).all()  # touching
    steady = df[(df.t >= 4.7) & (df.t < 5.5)]  # the CoM shifted, before the ramp-out
    np.testing.assert_allclose(steady.F_cmd_hand_r_fz, 60.0, atol=1e-6)  # at its cap f_max
    cmd = steady[[f"F_cmd_hand_r_f{a}" for a in "xyz"]].to_numpy()
    meas = steady[[f"F_meas_hand_r_f{a}" for a in "xyz"]].to_numpy()
    assert np.abs(cmd - meas).max() < 2.0  # agree (measured 0.07 N; HRO 0.85 N): test_hand_on_table.FORCE_TOL
    after = df[df.t >= 6.5]  # released and lifted
    assert (after.F_cmd_hand_r_fz == 0).all() and (after.F_meas_hand_r_fz == 0).all()
    assert after.hand_r_pos_err.iloc[-100:].max() < 1e-3  # on its captured, lifted reference (last 0.5 s)
    assert after.hand_r_z.iloc[-1] - steady.hand_r_z.mean() > 0.025  # lifted 3 cm off the table
