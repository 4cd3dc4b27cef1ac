"""Fault injection (issue 13, "lose nothing"): processes killed, signalled in every phase, a full
disk, two writers on one folder, results folders that cannot be written. Real processes, real
signals, real filesystem errors (RLIMIT_FSIZE, /dev/full, /proc): nothing is mocked.

Whatever happens: the exit code says it (1 interrupted or failed, 2 bad input), stderr has one
line per problem and no traceback, the time series holds every row flushed before the fault, and
no summary.csv or figure is ever stale.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import HWBC, ROOT, hwbc, short_scenario

from hwbc_cli.experiment.loop import FLUSH_ROWS, LOG_EVERY, simulate
from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.results.lock import LOCK_FILE, FolderBusy, folder_lock
from hwbc_cli.results.store import run_status
from hwbc_cli.results.timeseries import TimeseriesWriter, read_timeseries
from hwbc_cli.run.base import run_batch

TIMEOUT = 300  # s: generous for a loaded 2-core machine
LONG = {"duration: 1.5": "duration: 30.0"}  # still running whenever it is signalled
ROW_DT = LOG_EVERY * 1e-3  # s between two logged rows


class Proc:
    """`hwbc ARGS` in the background, its stderr collected as it comes."""

    def __init__(self, *args: str, env: dict[str, str] | None = None, **popen) -> None:
        env = {**os.environ, "COLUMNS": "200", "MPLBACKEND": "Agg", **(env or {})}
        self.proc = subprocess.Popen([*HWBC, *args], cwd=ROOT, env=env, text=True, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, **popen)  # fmt: skip
        self.err: list[str] = []
        self.out = ""
        self._threads = [threading.Thread(target=self._read_err, daemon=True),
                         threading.Thread(target=self._read_out, daemon=True)]  # fmt: skip
        for t in self._threads:
            t.start()

    def _read_err(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.err.append(line)

    def _read_out(self) -> None:
        assert self.proc.stdout is not None
        self.out = self.proc.stdout.read()

    def wait_for(self, ready, what: str) -> None:
        deadline = time.monotonic() + TIMEOUT
        while not ready():
            assert self.proc.poll() is None, f"ended before {what}: {self.stderr}"
            assert time.monotonic() < deadline, f"no {what} after {TIMEOUT} s: {self.stderr}"
            time.sleep(0.01)

    def signal(self, sig: int) -> None:
        self.proc.send_signal(sig)

    def finish(self) -> int:
        self.proc.wait(timeout=TIMEOUT)
        for t in self._threads:
            t.join(timeout=10)
        return self.proc.returncode

    @property
    def stderr(self) -> str:
        return "".join(self.err)


def _rows(csv: Path) -> int:
    """Complete data lines in a time series file now (0 if absent)."""
    try:
        return max(csv.read_bytes().count(b"\n") - 1, 0)
    except FileNotFoundError:
        return 0


def _no_traceback(stderr: str) -> None:
    assert "Traceback" not in stderr and "╭" not in stderr, stderr


def _check_rows(ts, t_end: float | None = None) -> None:
    """Rows every ROW_DT without a gap, no NaN (but the `relaxed` label), up to t_end."""
    assert len(ts) > 0
    assert np.allclose(np.diff(ts["t"]), ROW_DT)
    assert not ts.drop(columns=["relaxed"]).isna().any().any()
    if t_end is not None:
        assert ts["t"].iloc[-1] <= t_end + 1e-9


# -- killed and signalled runs -------------------------------------------------------------------------


def test_sigkill_leaves_every_flushed_second_readable_and_a_run_json_that_is_not_ok(tmp_path):
    out = tmp_path / "out"
    csv = out / "com_step" / "hro" / "timeseries.csv"
    launched = time.time()
    run = Proc("run", str(short_scenario(tmp_path, **LONG)), "--variant", "hro", "--out", str(out))
    run.wait_for(lambda: _rows(csv) >= 2 * FLUSH_ROWS, "two flushed seconds")
    run.signal(signal.SIGKILL)
    assert run.finish() == -signal.SIGKILL
    ts = read_timeseries(csv)
    assert len(ts) >= 2 * FLUSH_ROWS and len(ts) % FLUSH_ROWS == 0  # whole blocks: one write each
    _check_rows(ts)
    assert ts["t"].iloc[0] == pytest.approx(-0.5)  # from the first tick of the settling phase on
    info = json.loads((csv.parent / "run.json").read_text())
    writer = info["writer"]
    assert info["status"] == "running" and (writer["host"], writer["pid"]) == (
        socket.gethostname(),
        run.proc.pid,
    )
    assert launched - 1.0 <= writer["process_start"] <= launched + 5.0  # the process, not only its pid
    status, reason = run_status(info)
    assert status == "interrupted" and f"pid {run.proc.pid}" in reason
    assert not (out / "com_step" / "summary.csv").exists()
    # the dead writer's lock is taken over by the next run, which says so
    again = hwbc("run", str(short_scenario(tmp_path, "b.yaml", **{"name: com_step": "name: other"})),
                 "--variant", "hro", "--out", str(out))  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert f"taking over the lock of pid {run.proc.pid}" in again.stderr
    # its summary is of its own scenario; the killed run's folder is left as it was, still readable
    assert (out / "other" / "summary.csv").is_file() and len(read_timeseries(csv)) == len(ts)


def test_two_signals_stop_once_and_the_second_cannot_break_the_clean_up(tmp_path):
    out = tmp_path / "out"
    run = Proc("run", str(short_scenario(tmp_path, **LONG)), "--variant", "hro", "--out", str(out))
    csv = out / "com_step" / "hro" / "timeseries.csv"
    run.wait_for(lambda: _rows(csv) >= FLUSH_ROWS, "a flushed second")
    run.signal(signal.SIGINT)
    time.sleep(0.05)
    run.signal(signal.SIGINT)
    assert run.finish() == 1, run.stderr
    _no_traceback(run.stderr)
    info = json.loads((csv.parent / "run.json").read_text())
    assert info["status"] == "interrupted" and "SIGINT" in info["reason"]
    ts = read_timeseries(csv)
    _check_rows(ts, info["t_end"])
    assert len(ts) == info["timeseries_rows"]  # every logged row reached the file
    assert (out / "com_step" / "summary.csv").is_file()  # the summary of what ran, complete


def test_sigint_during_start_up_exits_1_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    run = Proc("run", str(short_scenario(tmp_path)), "--out", str(out))
    time.sleep(0.3)  # the imports (typer, rich, numpy) or the scenario and robot load
    run.signal(signal.SIGINT)
    assert run.finish() == 1, run.stderr
    _no_traceback(run.stderr)
    assert "Aborted!" in run.stderr
    assert not out.exists()


def test_sigint_during_the_kernel_compile_stops_it_at_once(tmp_path):
    """An empty numba cache: the compile runs in a child process, and a Ctrl-C ends it at once,
    where inside LLVM it used to be swallowed (the run then went on and exited 0)."""
    out = tmp_path / "out"
    run = Proc(
        "run", str(short_scenario(tmp_path)), "--out", str(out), env={"NUMBA_CACHE_DIR": str(tmp_path / "nc")}
    )
    run.wait_for(lambda: "compiling the controller's kernels" in run.stderr, "the compile note")
    time.sleep(1.0)
    t0 = time.monotonic()
    run.signal(signal.SIGINT)
    assert run.finish() == 1, run.stderr
    assert time.monotonic() - t0 < 10.0  # not after the 10-25 s compile
    _no_traceback(run.stderr)
    assert not out.exists()


def test_sigint_while_settling_records_the_settling_rows(tmp_path):
    out = tmp_path / "out"
    scenario = short_scenario(tmp_path, **{"settle_time: 0.5": "settle_time: 20.0"})
    run = Proc("run", str(scenario), "--variant", "int_over_com", "--out", str(out))
    csv = out / "com_step" / "int_over_com" / "timeseries.csv"
    run.wait_for(lambda: _rows(csv) >= FLUSH_ROWS, "a flushed second")
    run.signal(signal.SIGINT)
    assert run.finish() == 1, run.stderr
    _no_traceback(run.stderr)
    info = json.loads((csv.parent / "run.json").read_text())
    assert info["status"] == "interrupted" and info["t_end"] < 0.0
    ts = read_timeseries(csv)
    _check_rows(ts, info["t_end"])
    assert ts["t"].iloc[0] == pytest.approx(-20.0)


def test_sigint_while_the_summaries_are_written_leaves_them_complete_or_absent(tmp_path):
    """The signal is sent the moment the last run has recorded its outcome: in the summary phase
    (reading the runs back, matplotlib, the figures) or, at the latest, the results table."""
    out = tmp_path / "out"
    scenario = short_scenario(tmp_path)
    variants = ("int_over_com", "com_over_int", "hro")
    run = Proc("run", str(scenario), "--out", str(out))

    def all_recorded() -> bool:
        try:
            return all(
                json.loads((out / "com_step" / v / "run.json").read_text())["status"] != "running"
                for v in variants
            )
        except (OSError, ValueError):
            return False

    run.wait_for(all_recorded, "every run recorded")
    run.signal(signal.SIGINT)
    assert run.finish() == 1, run.stderr
    _no_traceback(run.stderr)
    folder = out / "com_step"
    present = [(folder / f).is_file() for f in ("summary.csv", "figure.png", "figure.pdf")]
    assert all(present) or not any(present), present  # never a summary without its figures, or stale
    if all(present):
        import pandas as pd

        assert set(pd.read_csv(folder / "summary.csv")["variant"]) == set(variants)
    for v in variants:  # the runs themselves are complete either way
        assert json.loads((folder / v / "run.json").read_text())["status"] == "ok"


# -- a full disk -----------------------------------------------------------------------------------------


def _file_size_limit(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))  # Python ignores SIGXFSZ: EFBIG

    return apply


def test_a_full_disk_ends_the_run_as_error_in_one_line_and_keeps_what_was_flushed(tmp_path):
    """RLIMIT_FSIZE makes the kernel refuse writes past 600 kB, as a full disk refuses them (the
    time series grows ~0.4 MB per simulated second: the 2 s run cannot fit)."""
    out = tmp_path / "out"
    run = Proc("run", str(short_scenario(tmp_path)), "--variant", "hro", "--out", str(out),
               preexec_fn=_file_size_limit(600_000))  # fmt: skip
    assert run.finish() == 1, run.stderr
    _no_traceback(run.stderr)
    vdir = out / "com_step" / "hro"
    info = json.loads((vdir / "run.json").read_text())
    assert (
        info["status"] == "error"
        and "File too large" in info["reason"]
        and "timeseries.csv" in info["reason"]
    )
    assert (vdir / "timeseries.csv").stat().st_size <= 600_000
    ts = read_timeseries(vdir / "timeseries.csv")  # a last line cut by the limit is dropped
    assert len(ts) >= FLUSH_ROWS
    _check_rows(ts)
    table = [line for line in run.out.splitlines() if "com_step" in line and "hro" in line]
    assert table and "error" in table[0]


def test_no_space_left_at_the_first_write_is_a_run_error(tmp_path):
    """/dev/full refuses every write with ENOSPC: the run ends `error` at once, with the reason."""
    scenario = load_scenario(short_scenario(tmp_path))
    out = simulate(scenario, "hro", sink=TimeseriesWriter(Path("/dev/full")))
    assert out.status == "error"
    assert "No space left on device" in out.reason and "/dev/full" in out.reason
    assert out.timeseries is None


class _Blocks:
    """A sink that keeps what it is handed, to see how."""

    def __init__(self) -> None:
        self.blocks: list[int] = []
        self.closed = 0
        self.rows = 0

    def open(self, columns: list[str]) -> None:
        self.columns = columns

    def write(self, block, labels) -> None:
        assert len(block) == len(labels)
        self.blocks.append(len(block))
        self.rows += len(block)

    def close(self) -> None:
        self.closed += 1


def test_a_sink_gets_a_block_every_simulated_second_and_the_run_keeps_nothing(tmp_path):
    scenario = load_scenario(short_scenario(tmp_path))  # 0.5 s settling + 1.5 s: 400 rows
    sink = _Blocks()
    out = simulate(scenario, "hro", sink=sink)
    assert out.status == "ok" and out.timeseries is None  # nothing kept in memory
    assert sink.blocks == [FLUSH_ROWS, FLUSH_ROWS] and out.rows == 2 * FLUSH_ROWS
    assert sink.closed == 1


class _InterruptedOnce(TimeseriesWriter):
    """The first block's write is interrupted before anything reaches the file (Ctrl-C while the
    rows are formatted)."""

    def write(self, block, labels) -> None:
        if not getattr(self, "interrupted", False):
            self.interrupted = True
            raise KeyboardInterrupt("SIGINT")
        super().write(block, labels)


def test_an_interruption_during_a_flush_loses_no_row_and_duplicates_none(tmp_path):
    scenario = load_scenario(short_scenario(tmp_path))
    sink = _InterruptedOnce(tmp_path / "timeseries.csv")
    out = simulate(scenario, "hro", sink=sink)
    assert out.status == "interrupted"
    ts = read_timeseries(tmp_path / "timeseries.csv")
    assert len(ts) == out.rows == FLUSH_ROWS == -(-len(out.tick_s) // LOG_EVERY)  # the block, once
    _check_rows(ts, out.t_end)


# -- one writer per folder -------------------------------------------------------------------------------


def test_a_second_run_on_a_busy_folder_is_refused_naming_the_holder(tmp_path):
    out = tmp_path / "out"
    first = Proc("run", str(short_scenario(tmp_path, **LONG)), "--variant", "hro", "--out", str(out))
    csv = out / "com_step" / "hro" / "timeseries.csv"
    first.wait_for(lambda: _rows(csv) > 0, "the first run's rows")
    other = short_scenario(tmp_path, "b.yaml", **{"name: com_step": "name: other"})
    second = hwbc("run", str(other), "--variant", "hro", "--out", str(out))
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert f"pid {first.proc.pid} on host {socket.gethostname()}" in lines[0]
    assert not (out / "other").exists()  # nothing of the second run written
    first.signal(signal.SIGTERM)
    assert first.finish() == 1
    assert json.loads((csv.parent / "run.json").read_text())["status"] == "interrupted"


def test_the_library_refuses_a_folder_another_process_holds(tmp_path):
    code = f"from hwbc_cli.results.lock import folder_lock\nwith folder_lock({str(tmp_path)!r}):\n    print('held', flush=True); input()"
    holder = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        scenario = load_scenario(short_scenario(tmp_path))
        with pytest.raises(FolderBusy, match=f"pid {holder.pid}"):
            run_batch([(scenario, "hro")], tmp_path)
        assert not (tmp_path / "com_step").exists()
    finally:
        holder.communicate("\n", timeout=30)
    with folder_lock(tmp_path), folder_lock(tmp_path):  # free again; re-entrant within a process
        assert json.loads((tmp_path / LOCK_FILE).read_text())["pid"] == os.getpid()
    assert (tmp_path / LOCK_FILE).read_text() == ""  # released: empty


def test_a_stale_lock_file_of_a_dead_process_is_taken_over(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    (out / LOCK_FILE).write_text(json.dumps({"pid": pid, "host": socket.gethostname(), "since": "earlier"}))
    res = hwbc("run", str(short_scenario(tmp_path)), "--variant", "hro", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert f"taking over the lock of pid {pid}" in res.stderr
    assert (out / LOCK_FILE).read_text() == ""


# -- results folders that cannot be written --------------------------------------------------------------


@pytest.mark.parametrize(
    ("out", "expected"),
    [
        ("/proc/hwbc-results", "/proc/hwbc-results"),
        ("/sys/hwbc-results", "/sys/hwbc-results"),
        ("/proc/self/status/x", "not a folder"),
        ("FILE", "exists and is not a folder"),
        ("FILE/sub", "not a folder"),
        ("", "empty folder name"),
        ("   ", "empty folder name"),
    ],
)
def test_an_unusable_results_folder_is_one_line_exit_2_and_nothing_written(tmp_path, out, expected):
    (tmp_path / "FILE").write_text("in the way\n")
    scenario = short_scenario(tmp_path)
    target = out.replace("FILE", str(tmp_path / "FILE"))
    before = sorted(p.name for p in tmp_path.iterdir())
    res = hwbc("run", str(scenario), "--variant", "hro", "--out", target)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before
