"""Bad input, faults, interruptions and reruns never cost a user their results (DESIGN.md §10).

Everything but the NaN guard and the atomic write goes through the CLI in a subprocess: exit codes,
the one stderr message, files present or absent.
"""

from __future__ import annotations

import copy
import dataclasses
import io
import json
import logging
import math
import os
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import yaml_paths
from helpers import HWBC, ROOT, VALUES, hwbc, short_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from hwbc_cli.cli import app
from hwbc_cli.errors import SimulationError
from hwbc_cli.experiment.loop import LABELS, LOG_EVERY
from hwbc_cli.results.store import run_status, write_atomic
from hwbc_cli.results.timeseries import read_timeseries

STARTUP_TIMEOUT = 180  # s until a run reports that it simulates; generous for slow machines
RUN_TIMEOUT = 300
LONG = {"duration: 1.5": "duration: 30.0"}  # a run that is certainly still going when it is signalled


def _line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def _one_error_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: ") and "Traceback" not in stderr, stderr
    return lines[0]


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def _run_json(folder: Path) -> dict:
    return json.loads((folder / "run.json").read_text())


# -- 1. bad input: exit 2, one message naming file, line, field and what is allowed; nothing written ----

# (replace old -> new in the 1.5 s com_step, the line holding `marker`, the field path, what is allowed)
BAD_FIELDS = {
    "unknown key": ("robot: toro", "robot: toro\nsettle_tim: 1", "settle_tim:", "settle_tim", "allowed: name,"),
    "misspelt variant": (
        "variants: [int_over_com, com_over_int, hro]", "variants: [int-over-com]", "variants:",
        "variants[0]", "is not one of int_over_com, com_over_int, hro",
    ),
    "misspelt robot": ("robot: toro", "robot: torro", "robot:", "robot", "unknown robot 'torro' (robots in"),
    "wrong type": ("duration: 1.5", "duration: [1.5]", "duration:", "duration", "expected a number"),
    "negative duration": ("duration: 1.5", "duration: -1.5", "duration:", "duration", "must be > 0"),
    "zero duration": ("duration: 1.5", "duration: 0", "duration:", "duration", "must be > 0"),
    "negative gain": (
        "robot: toro", "robot: toro\ncontroller: {gains: {K_c: [1500, -1, 3000]}}", "controller:",
        "controller.gains.K_c[1]", "must be > 0",
    ),
    "huge gain": (
        "robot: toro", "robot: toro\ncontroller: {gains: {K_pose: 1.0e9}}", "controller:",
        "controller.gains.K_pose", "must be <= 1e+06",
    ),
    "unknown frame": ("  com:", "  hand_x: {}\n  com:", "hand_x", "references.hand_x", "allowed: com, hand_r, hand_l"),
    "unknown load frame": (
        "robot: toro", "robot: toro\nloads: [{frame: hand_x, mass: 5}]", "loads:", "loads[0].frame",
        "'hand_x' is not a role (hand_r, hand_l, sole_r, sole_l), site or body of robot toro",
    ),
    "cone without clarabel": (
        "robot: toro", "robot: toro\ncontroller: {friction: cone}", "controller:", "controller.friction",
        "needs qp_backend: clarabel, not daqp",
    ),
    "malformed YAML": ("duration: 1.5", "duration: 1.5\n  evaluate: [x", "evaluate: [x", "", "invalid YAML"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_FIELDS))
def test_bad_scenario_field_is_exit_2_with_file_line_field_and_allowed_values(tmp_path, case):
    old, new, marker, field, allowed = BAD_FIELDS[case]
    bad = short_scenario(tmp_path, **{old: new})
    out = tmp_path / "out"
    for cmd in (["validate", str(bad)], ["run", str(bad), "--out", str(out)]):
        res = hwbc(*cmd)
        assert res.returncode == 2, res.stderr
        msg = _one_error_line(res.stderr)
        assert f"{bad}:{_line_of(bad, marker)}:" in msg, msg
        assert f": {field}:" in msg if field else "invalid YAML" in msg, msg
        assert allowed in msg, msg
    assert not out.exists()


def _empty_file(tmp: Path) -> tuple[Path, str]:
    (tmp / "empty.yaml").write_text("")
    return tmp / "empty.yaml", "empty.yaml:1: (top level): the file is empty; expected keys name,"


def _empty_dir(tmp: Path) -> tuple[Path, str]:
    (tmp / "nothing").mkdir()
    (tmp / "nothing" / "notes.txt").write_text("not a scenario")
    return tmp / "nothing", "nothing: directory holds no *.yaml or *.yml scenario files"


def _huge_file(tmp: Path) -> tuple[Path, str]:
    (tmp / "huge.yaml").write_text("# padding\n" * 200_000)
    return tmp / "huge.yaml", "huge.yaml: 2000000 bytes is more than the 1000000 bytes allowed"


def _missing_file(tmp: Path) -> tuple[Path, str]:
    return tmp / "missing.yaml", "missing.yaml: no such file"


def _binary_file(tmp: Path) -> tuple[Path, str]:
    (tmp / "binary.yaml").write_bytes(b"\xff\xfe\x00name")
    return tmp / "binary.yaml", "binary.yaml: not UTF-8 text"


@pytest.mark.parametrize("make", [_empty_file, _empty_dir, _huge_file, _missing_file, _binary_file])
def test_bad_scenario_file_is_exit_2_and_writes_nothing(tmp_path, make):
    path, expected = make(tmp_path)
    out = tmp_path / "out"
    res = hwbc("run", str(path), "--out", str(out))
    assert res.returncode == 2, res.stderr
    assert expected in _one_error_line(res.stderr)
    assert not out.exists()


def test_bad_options_are_exit_2_and_write_nothing(tmp_path):
    good = short_scenario(tmp_path)
    out = tmp_path / "out"
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    cases = [
        (["--robot", "torro"], "robot (--robot torro): unknown robot 'torro' (robots in"),
        (["--variant", "hro", "--variant", "int-over-com"], "int_over_com, com_over_int, hro"),
        (["--out", str(a_file)], f"--out: {a_file} exists and is not a folder"),
        (["--out", str(a_file / "sub")], f"--out: {a_file} is not a folder"),
        (["--out", ""], "--out: an empty folder name"),
    ]
    for args, expected in cases:
        res = hwbc("run", str(good), *(args if "--out" in args else [*args, "--out", str(out)]))
        assert res.returncode == 2, (args, res.stderr)
        assert expected in _one_error_line(res.stderr), args
    only_hro = short_scenario(tmp_path, **{"com_over_int, hro]": "hro]"})
    res = hwbc("run", str(only_hro), "--variant", "com_over_int", "--out", str(out))
    assert res.returncode == 2
    assert "--variant com_over_int: the scenario lists only int_over_com, hro" in _one_error_line(res.stderr)
    assert not out.exists()


def test_traceback_only_with_debug(tmp_path):
    bad = short_scenario(tmp_path, **{"duration: 1.5": "duration: -1"})
    out = tmp_path / "out"
    plain = hwbc("run", str(bad), "--out", str(out))
    debug = hwbc("run", str(bad), "--out", str(out), "--debug")
    assert plain.returncode == debug.returncode == 2
    assert "Traceback" not in plain.stderr
    assert "Traceback" in debug.stderr and "duration: -1 must be > 0" in debug.stderr
    assert not out.exists()


def test_compare_on_missing_empty_or_damaged_folder_is_exit_2(tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "damaged" / "x").mkdir(parents=True)
    (tmp_path / "damaged" / "x" / "summary.csv").write_text("")
    for name, expected in (
        ("missing", "missing: no such folder"),
        ("empty", "empty: no <scenario>/summary.csv found"),
        ("damaged", "damaged/x/summary.csv: empty file"),
    ):
        res = hwbc("compare", str(tmp_path / name))
        assert res.returncode == 2, res.stderr
        assert expected in _one_error_line(res.stderr)


# The loader fuzz of test_scenario.py, at the CLI: mutations of a real scenario file.
BASE_DOC = yaml.safe_load((ROOT / "scenarios" / "com_step.yaml").read_text())


@st.composite
def mutated_scenarios(draw) -> str:
    doc = copy.deepcopy(BASE_DOC)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(yaml_paths(doc))))
        if not path:
            doc = draw(VALUES)
            continue
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["drop", "replace", "insert"]))
        if op == "drop":
            del parent[path[-1]]
        elif op == "insert" and isinstance(parent[path[-1]], dict):
            parent[path[-1]][draw(st.text(max_size=10))] = draw(VALUES)
        else:
            parent[path[-1]] = draw(VALUES)
    return yaml.safe_dump(doc, allow_unicode=True)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    mutated_scenarios()
    | st.text(alphabet=st.sampled_from([*"name:robot duration [],{}-\n'\"&*!#0.5e", "\t"]))
)
def test_fuzzed_scenario_files_at_the_cli_never_traceback_or_write(text):
    runner = CliRunner()
    with tempfile.TemporaryDirectory() as d:
        path, out = Path(d) / "s.yaml", Path(d) / "out"
        path.write_text(text, encoding="utf-8")
        res = runner.invoke(app, ["validate", str(path)])
        assert res.exit_code in (0, 2), res.output
        assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
        assert "Traceback" not in res.output
        if res.exit_code == 2:  # invalid: `run` refuses it the same way and creates nothing
            assert f"error: {path}:" in res.output, res.output
            res = runner.invoke(app, ["run", str(path), "--out", str(out)])
            assert res.exit_code == 2 and "Traceback" not in res.output, res.output
            assert not out.exists()


# -- 2. faults during a run: fell and error are recorded per run, the batch goes on; no NaN torque ------


def test_a_fall_is_recorded_with_time_and_reason_and_the_batch_goes_on(tmp_path):
    batch = tmp_path / "batch"
    batch.mkdir()
    falls = short_scenario(
        tmp_path, **{"name: com_step": "name: a_falls", "[0.0, 0.0, 0.05]": "[0.4, 0.0, 0.0]"}
    )
    falls.rename(batch / "a_falls.yaml")
    short_scenario(tmp_path).rename(batch / "b_ok.yaml")
    out = tmp_path / "out"
    res = hwbc("run", str(batch), "--variant", "hro", "--out", str(out))
    assert res.returncode == 1, res.stderr
    info = _run_json(out / "a_falls" / "hro")
    assert info["status"] == "fell" and f"at t = {info['t_end']:.3f} s" in info["reason"]
    assert 1.0 < info["t_end"] < 1.5  # the 0.4 m CoM step at t = 1 s pushes it over
    ts = pd.read_csv(out / "a_falls" / "hro" / "timeseries.csv")
    assert info["t_end"] - (LOG_EVERY + 1) * 1e-3 <= ts["t"].iloc[-1] < info["t_end"]  # data up to the fall
    assert (out / "a_falls" / "summary.csv").is_file()
    assert _run_json(out / "com_step" / "hro")["status"] == "ok"
    assert (out / "com_step" / "summary.csv").is_file()


def test_an_exception_in_one_run_is_recorded_as_error_and_the_others_finish(tmp_path, monkeypatch):
    """An exception inside a run (here injected into the run loop of one scenario at t = 0.2 s) ends
    that run `error`, with its rows until then; the batch goes on. (A broken robot is no longer such a
    case: it is bad input, refused before anything is written, tests/model/test_robot_validation.py.)"""
    from hwbc_cli.experiment import loop
    from hwbc_cli.experiment.scenario import load_scenario
    from hwbc_cli.run.base import run_batch

    tick = loop._Run.tick

    def failing(self, k):
        if self.scenario.name == "a_broken" and k == self.n_settle + 200:
            raise ValueError("injected")
        return tick(self, k)

    monkeypatch.setattr(loop._Run, "tick", failing)
    broken = load_scenario(short_scenario(tmp_path, "a.yaml", **{"name: com_step": "name: a_broken"}))
    ok = load_scenario(short_scenario(tmp_path))
    out = tmp_path / "out"
    pairs = [(s, v) for s in (broken, ok) for v in ("hro", "int_over_com")]
    records = run_batch(pairs, out)
    assert [r.status for r in records] == ["error", "error", "ok", "ok"]
    for v in ("hro", "int_over_com"):
        info = _run_json(out / "a_broken" / v)
        assert info["status"] == "error" and info["reason"] == "ValueError at t = 0.200 s: injected"
        assert "Traceback" in info["traceback"]  # for the user who wants it, not on the terminal
        ts = read_timeseries(out / "a_broken" / v / "timeseries.csv")
        assert len(ts) == info["timeseries_rows"] == (500 + 200) // LOG_EVERY  # every row before the error
        assert _run_json(out / "com_step" / v)["status"] == "ok"
    summary = pd.read_csv(out / "com_step" / "summary.csv")
    assert list(summary["variant"].unique()) == ["int_over_com", "hro"]  # in the scenario's order
    assert set(pd.read_csv(out / "a_broken" / "summary.csv")["status"]) == {"error"}


@pytest.fixture(scope="module")
def toro():
    from hwbc_cli.model.robot import load_robot

    return load_robot("toro")


def test_non_finite_torque_never_reaches_the_plant(toro):
    from hwbc_cli.plant.plant import Plant

    plant = Plant(toro)
    plant.reset(*toro.standing_mj_state())
    ctrl, t = plant.data.ctrl.copy(), plant.t
    for bad in (np.nan, np.inf):
        tau = np.zeros(toro.n)
        tau[3] = bad
        with pytest.raises(SimulationError, match=f"non-finite for {toro.joint_names[3]}"):
            plant.step(tau)
        assert np.array_equal(plant.data.ctrl, ctrl) and plant.t == t


def test_controller_holds_the_previous_torque_when_the_new_one_is_not_finite(toro, caplog, monkeypatch):
    """Both ways a torque leaves a tick: the compiled one (an infinite posture stiffness makes
    HRO's N_null term NaN: K_pose (θ − θ^d) = ∞ · 0) and the staged solver's (its τ replaced by NaN).
    Either time the tick holds the previous torque, says so and reports the tick failed."""
    from hwbc_cli.control import kernels
    from hwbc_cli.control.controller import Controller

    monkeypatch.setattr(logging.getLogger("hwbc_cli"), "propagate", True)  # CliRunner tests turn it off
    qpos, qvel = toro.standing_mj_state()
    q, v = toro.state_map.to_pin(qpos, qvel)

    ctrl = Controller(toro, "hro")
    ref = ctrl.capture_reference(q)
    first = ctrl.tick(q, v, ref)
    ctrl.tasks.pose_gains = (math.inf, ctrl.tasks.pose_gains[1])
    second = ctrl.tick(q, v, ref)
    assert np.array_equal(second.tau, first.tau) and second.qp_status == "failed"
    assert "non-finite torque" in caplog.text

    caplog.clear()
    ctrl = Controller(toro, "int_over_com")
    first = ctrl.tick(q, v, ref)
    ctrl.tick_qp.act[0] = 0  # no guess from the last tick: the hard stage runs, and fails
    monkeypatch.setattr(ctrl.tick_qp, "solve_prepared", lambda *a: kernels.HARD_FAILED)
    staged = ctrl.tick_qp.solve_staged
    monkeypatch.setattr(
        ctrl.tick_qp, "solve_staged", lambda *a: dataclasses.replace(staged(*a), tau=np.full(toro.n, np.nan))
    )
    second = ctrl.tick(q, v, ref)
    assert np.array_equal(second.tau, first.tau) and second.qp_status == "failed"
    assert "non-finite torque" in caplog.text


# -- 3. interruptions, atomic files, reruns ---------------------------------------------------------------


def test_a_stop_signal_inside_an_import_is_delivered_again_outside_it(monkeypatch):
    """Raised inside the import machinery (a weakref callback of its module locks), KeyboardInterrupt
    would be printed as "Exception ignored" and dropped: the handler sends the signal again 10 ms
    later instead, and raises when it arrives in ordinary code."""
    from hwbc_cli.errors import Interrupts

    sent: list[tuple[int, int]] = []
    monkeypatch.setattr(os, "kill", lambda pid, sig: sent.append((pid, sig)))

    def frame(filename):
        return type("Frame", (), {"f_code": type("Code", (), {"co_filename": filename})})()

    handler = Interrupts()
    handler(signal.SIGINT, frame("<frozen importlib._bootstrap>"))  # returns: no exception there
    deadline = time.monotonic() + 5.0
    while not sent and time.monotonic() < deadline:
        time.sleep(0.005)
    assert sent == [(os.getpid(), signal.SIGINT)] and handler.received == []
    with pytest.raises(KeyboardInterrupt, match="SIGINT"):
        handler(signal.SIGINT, frame(__file__))
    assert handler.received == ["SIGINT"]


class _Cli:
    """`hwbc ... --debug` in the background; waits for its runs to report that they simulate."""

    def __init__(self, *args: str) -> None:
        env = {**os.environ, "COLUMNS": "200", "MPLBACKEND": "Agg"}
        self.proc = subprocess.Popen([*HWBC, *args, "--debug"], cwd=ROOT, env=env, text=True,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.lines.append(line)

    def wait_simulating(self, n: int = 1) -> None:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while sum("simulating" in line for line in self.lines) < n:
            assert self.proc.poll() is None, "".join(self.lines)
            assert time.monotonic() < deadline, "".join(self.lines)
            time.sleep(0.05)

    def finish(self) -> tuple[int, str]:
        self.proc.wait(timeout=RUN_TIMEOUT)
        self._reader.join(timeout=10)
        return self.proc.returncode, "".join(self.lines)


def _assert_valid_partial(vdir: Path, duration: float = 30.0) -> dict:
    info = _run_json(vdir)
    assert info["status"] == "interrupted", info["reason"]
    assert info["ticks"] > 0 and info["t_end"] is not None and info["t_end"] < duration
    ts = pd.read_csv(vdir / "timeseries.csv")
    assert list(ts.columns)[:2] == ["t", "reference"] and list(ts.columns)[-3:] == ["tick_us", *LABELS]
    # every logged tick, none half-written (the signal may land between a tick and its row)
    assert 0 <= -(-info["ticks"] // LOG_EVERY) - len(ts) <= 1
    assert not ts.drop(columns=["relaxed"]).isna().any().any()
    assert np.allclose(np.diff(ts["t"]), LOG_EVERY * 1e-3)
    assert ts["t"].iloc[-1] <= info["t_end"]
    assert not [p for p in vdir.iterdir() if ".tmp" in p.name]
    return info


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_flushes_the_run_marks_it_interrupted_and_starts_no_other(tmp_path, sig):
    scenario = short_scenario(tmp_path, **LONG)
    out = tmp_path / "out"
    cli = _Cli("run", str(scenario), "--variant", "hro", "--variant", "int_over_com", "--out", str(out))
    cli.wait_simulating()
    time.sleep(1.0)  # about a second of simulation
    cli.proc.send_signal(sig)
    code, stderr = cli.finish()
    assert code == 1, stderr
    info = _assert_valid_partial(out / "com_step" / "hro")
    assert sig.name in info["reason"]
    assert not (out / "com_step" / "int_over_com").exists()
    assert "1 of 2 runs were not started" in stderr


def test_a_signal_in_a_parallel_batch_stops_every_running_run_and_starts_no_new_one(tmp_path):
    scenario = short_scenario(tmp_path, **LONG)  # three variants, two processes
    out = tmp_path / "out"
    cli = _Cli("run", str(scenario), "--jobs", "2", "--out", str(out))
    cli.wait_simulating(2)
    time.sleep(1.0)
    cli.proc.send_signal(signal.SIGINT)
    code, stderr = cli.finish()
    assert code == 1, stderr
    started = sorted(p.name for p in (out / "com_step").iterdir() if p.is_dir())
    assert started == ["com_over_int", "int_over_com"], stderr
    for v in started:
        _assert_valid_partial(out / "com_step" / v)
    assert "Traceback" not in stderr


def test_a_killed_run_leaves_its_flushed_rows_and_a_run_json_that_is_not_ok(tmp_path):
    scenario = short_scenario(tmp_path)
    out = tmp_path / "out"
    assert hwbc("run", str(scenario), "--variant", "hro", "--out", str(out)).returncode == 0
    long = short_scenario(tmp_path, **LONG)
    cli = _Cli("run", str(long), "--variant", "hro", "--out", str(out))
    cli.wait_simulating()
    cli.proc.send_signal(signal.SIGKILL)
    cli.finish()
    vdir = out / "com_step" / "hro"
    # the earlier run's files went when the new run started; the new run says it never finished
    info = _run_json(vdir)
    assert info["status"] == "running" and info["writer"]["pid"] == cli.proc.pid
    assert run_status(info)[0] == "interrupted"  # its process is gone
    assert not (out / "com_step" / "summary.csv").exists()
    assert read_timeseries(vdir / "timeseries.csv")["t"].is_monotonic_increasing


def test_write_atomic_keeps_the_old_file_when_writing_fails(tmp_path):
    target = tmp_path / "timeseries.csv"
    write_atomic(target, "t\n0.0\n")
    with pytest.raises(UnicodeEncodeError):
        write_atomic(target, "t\n0.0\n\ud800")  # fails while writing
    assert target.read_text() == "t\n0.0\n"
    assert [p.name for p in tmp_path.iterdir()] == ["timeseries.csv"]


def test_a_rerun_never_silently_mixes_old_and_new_results(tmp_path):
    out = tmp_path / "out"
    (tmp_path / "first").mkdir()
    (tmp_path / "other").mkdir()
    first = short_scenario(tmp_path / "first")
    assert hwbc("run", str(first), "--variant", "hro", "--out", str(out)).returncode == 0
    # the same scenario name, another configuration: the old hro results are left out, and said so
    other = short_scenario(tmp_path / "other", **{"duration: 1.5": "duration: 1.4"})
    res = hwbc("run", str(other), "--variant", "int_over_com", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "com_step/hro left out of summary.csv: from another configuration" in res.stderr
    assert list(pd.read_csv(out / "com_step" / "summary.csv")["variant"].unique()) == ["int_over_com"]
    # back to the first configuration: hro's folder matches again, and the warning says it is older
    res = hwbc("run", str(first), "--variant", "com_over_int", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "summary.csv includes hro from an earlier run" in res.stderr
    assert "com_step/int_over_com left out of summary.csv" in res.stderr
    assert list(pd.read_csv(out / "com_step" / "summary.csv")["variant"].unique()) == ["com_over_int", "hro"]


# -- 4. determinism ---------------------------------------------------------------------------------------


def _without_column(csv_text: str, column: str) -> str:
    df = pd.read_csv(io.StringIO(csv_text), dtype=str, keep_default_na=False)
    return df.drop(columns=[column]).to_csv(index=False)


def test_the_same_scenario_twice_gives_identical_results_but_for_tick_times(tmp_path):
    scenario = short_scenario(tmp_path)
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        res = hwbc("run", str(scenario), "--variant", "hro", "--out", str(out))
        assert res.returncode == 0, res.stderr
    a, b = (out / "com_step" for out in outs)
    assert (a / "summary.csv").read_bytes() == (b / "summary.csv").read_bytes()
    ts_a, ts_b = ((d / "hro" / "timeseries.csv").read_text() for d in (a, b))
    assert _without_column(ts_a, "tick_us") == _without_column(ts_b, "tick_us")  # text, not a tolerance
    assert ts_a.splitlines()[0] == ts_b.splitlines()[0]
    timing = ("started", "wall_time_s", "tick_us", "run_id", "writer")
    info_a, info_b = ({k: v for k, v in _run_json(d / "hro").items() if k not in timing} for d in (a, b))
    assert info_a == info_b


def test_run_json_revision_is_dirty_only_when_the_sources_differ(tmp_path):
    """Writing results (tracked files under results/) must not mark the next run "-dirty"; a changed
    source file must."""
    import subprocess

    from hwbc_cli.results.provenance import git_revision

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    for f in ("hwbc_cli/a.py", "results/s/summary.csv", "README.md"):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text("0\n")
    git("init", "-q")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x")
    head = git_revision(tmp_path)
    assert len(head) == 40 and not head.endswith("-dirty")
    (tmp_path / "results/s/summary.csv").write_text("1\n")
    (tmp_path / "README.md").write_text("1\n")
    assert git_revision(tmp_path) == head
    (tmp_path / "hwbc_cli/a.py").write_text("1\n")
    assert git_revision(tmp_path) == head + "-dirty"


def test_a_signal_during_a_compiled_kernel_counts_as_an_interruption(tmp_path, monkeypatch):
    """A signal that lands inside a numba kernel surfaces as SystemError("... returned a result with
    an exception set") caused by the KeyboardInterrupt (seen in CI: a SIGINT test recorded `error`).
    The run must still be `interrupted`, with its partial data, and a plain error stay an error."""
    from hwbc_cli.errors import interrupt_in
    from hwbc_cli.experiment import loop
    from hwbc_cli.experiment.scenario import load_scenario
    from hwbc_cli.run.job import Job, run_job

    scenario = load_scenario(short_scenario(tmp_path), ROOT / "robots")
    real_tick = loop.Controller.tick
    calls = {"n": 0}

    def tick(self, q, v, ref, cause):
        calls["n"] += 1
        if calls["n"] == 700:
            try:
                raise cause
            except BaseException as exc:
                raise SystemError("CPUDispatcher(...) returned a result with an exception set") from exc
        return real_tick(self, q, v, ref)

    cases = (
        (KeyboardInterrupt("SIGTERM"), "interrupted", "interrupted (SIGTERM)"),
        (ValueError("boom"), "error", "SystemError"),
    )
    for cause, status, reason in cases:
        calls["n"] = 0
        monkeypatch.setattr(
            loop.Controller, "tick", lambda self, q, v, ref, c=cause: tick(self, q, v, ref, c)
        )
        rec = run_job(Job(scenario, "hro"), tmp_path / status)
        info = _run_json(tmp_path / status / "com_step" / "hro")
        assert rec.status == info["status"] == status, info["reason"]
        assert info["reason"].startswith(reason), info["reason"]
        assert abs(info["t_end"] - (0.699 - scenario.settle_time)) < 2e-3
        assert (tmp_path / status / "com_step" / "hro" / "timeseries.csv").is_file()
    assert interrupt_in(ValueError()) is None
