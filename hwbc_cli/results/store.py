"""The results store (DESIGN.md §10): the one owner of a results folder's layout, run ids,
atomic writes, summary.csv and the figures.

    DIR/<scenario>/<variant>/timeseries.csv, run.json     one run (`begin`, the sink, `write`)
    DIR/<scenario>/summary.csv, figure.png, figure.pdf    rebuilt from the run folders (`finish`)

A run's run.json is written when it starts, with status `running` and the writer's pid and host, and
replaced atomically by the outcome when it ends; its time series is streamed (results/timeseries.py).
A run.json still `running` whose process is gone (SIGKILL, out of memory) reads as `interrupted`
(`run_status`). One batch writes a folder at a time (results/lock.py).

A summary only ever combines runs of the same resolved scenario (same `scenario_hash`, which covers
the robot's files as well as the scenario), so runs of two robots or two configurations never mix.
Every file is written atomically through a temporary name unique to host, process and call.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import logging
import math
import os
import secrets
import socket
import time
import uuid
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hwbc_cli import __version__
from hwbc_cli.experiment.loop import LOG_EVERY, Outcome
from hwbc_cli.experiment.quantities import QUANTITIES
from hwbc_cli.experiment.scenario import Scenario
from hwbc_cli.results import confine, provenance
from hwbc_cli.results.metrics import RUN_COLUMNS, SUMMARY_COLUMNS, summarize
from hwbc_cli.results.timeseries import FLOAT_FORMAT, TimeseriesWriter, read_timeseries, signals_held

log = logging.getLogger(__name__)
__all__ = ["FLOAT_FORMAT", "ResultsStore", "RunRecord", "run_status", "scenario_hash", "write_atomic"]
RUN_FILES = ("timeseries.csv", "run.json")
STARTED_FORMAT = "%Y-%m-%dT%H:%M:%S%z"  # run.json's `started`: local time, to the second
ROOM = 4096  # bytes of blanks after a `running` run.json: the outcome fits there when the disk is full
SCENARIO_FILES = ("summary.csv", "figure.png", "figure.pdf")
RENDERED = ("video.mp4", "contacts.png")  # made from a run by `hwbc render`: stale once it reruns


@dataclass(frozen=True)
class RunRecord:
    scenario: str
    variant: str
    status: str  # ok | fell | interrupted | error
    reason: str
    folder: Path
    joint_limits: tuple[str, ...] = ()  # joints that came within the margin of a stop


def scenario_hash(scenario: Scenario) -> str:
    """Identifies a resolved scenario: its every field (robot name included), its robot's files and
    the overrides it was made with."""
    text = json.dumps(scenario.to_dict(), sort_keys=True) + scenario.robot_digest
    if scenario.overrides:  # a run with --set never mixes with the file's, even if a value is unchanged
        text += json.dumps(scenario.overrides)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def summary_rows(
    scenario: Scenario, variant: str, df: pd.DataFrame | None, info: dict[str, Any]
) -> pd.DataFrame:
    """One run's rows of summary.csv (SUMMARY_COLUMNS, RUN_COLUMNS): the statistics of its time series
    (metrics.summarize, the recovery time after the scenario's last push), its status (run_status of
    its run.json) and the joints that touched a limit; without a time series (a run that could not
    write one) empty statistics. The one maker of these rows: summary.csv and every sweep record."""
    if df is not None:
        stats = summarize(
            df, scenario.name, variant, scenario.evaluate, scenario.steady_state_window, scenario.push_end
        )
    else:
        stats = pd.DataFrame([{"scenario": scenario.name, "variant": variant, "quantity": q, "unit": QUANTITIES[q],
                               "peak": math.nan, "rms": math.nan, "steady_state": math.nan}
                              for q in scenario.evaluate], columns=list(SUMMARY_COLUMNS))  # fmt: skip
    stats["status"] = info.get("status", "error")
    stats["joint_limits"] = "+".join(info.get("joint_limits", {}).get("touched", {}))
    return stats[[*SUMMARY_COLUMNS, *RUN_COLUMNS]]


def summary_columns(scenario: Scenario) -> list[str]:
    """The time-series columns the summary and the figure read: time, the reference, the evaluated
    errors (com_pos_err for the recovery time), each support contact's normal force."""
    forces = [f"F_{kind}_{c.role}_fz" for c in scenario.contacts for kind in ("cmd", "meas")]
    return ["t", "reference", *scenario.evaluate, "com_pos_err", *forces]


def _writer_id() -> str:
    """host-pid of this process (two hosts that share a results folder can have equal pids)."""
    host = "".join(c if c.isalnum() or c in "-_" else "_" for c in socket.gethostname())[:32]
    return f"{host}-{os.getpid()}"


def temporary_name(path: Path) -> Path:
    """A sibling of path no other writer uses: host, process id and a random part."""
    return path.with_name(f".{path.name}.tmp-{_writer_id()}-{secrets.token_hex(4)}")


def write_atomic(path: Path, data: str | bytes, root: Path | None = None) -> None:
    """Write to a temporary file in the same folder, then rename: never a half-written file.

    root: the output folder `path` lies in; the folders between root and path are created and
    reached without following a symbolic link (results/confine.py: LinkRefused), and a `path` that
    is a link is replaced, never written through. None: the user named `path` itself, which may
    lie anywhere (its folder is created as before)."""
    path = Path(path)
    if root is None:
        path.parent.mkdir(parents=True, exist_ok=True)
        root = path.parent
    body = data.encode() if isinstance(data, str) else data
    with confine.folder_fd(root, path.parent) as dfd:
        tmp = temporary_name(path).name
        try:
            with signals_held():  # an interruption waits for the rename
                _write_and_rename(dfd, tmp, path, body)
        except BaseException:  # also KeyboardInterrupt: no temporary file is left behind
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=dfd)
            raise


def _write_and_rename(dfd: int, tmp: str, path: Path, body: bytes) -> None:
    """tmp (a new file in the folder dfd) holds body, synced, then is renamed to path's name; an
    OSError names path (a full disk: the one-line message says which file)."""
    try:
        fd = os.open(tmp, _NEW_FILE, 0o644, dir_fd=dfd)
        try:
            view = memoryview(body)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path.name, src_dir_fd=dfd, dst_dir_fd=dfd)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None


_NEW_FILE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC


class ResultsStore:
    """A results folder. Only this class decides where a run's files go."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self._begun: dict[tuple[str, str], dict[str, Any]] = {}  # _identity of runs begun, not yet written

    def run_dir(self, scenario: str, variant: str) -> Path:
        return self.root / scenario / variant

    def recorded(self, scenario: str, variant: str, since: float) -> RunRecord | None:
        """The record of a run as its run.json tells it, if that run started at `since` or later (a
        run.json of an earlier batch, or none: None). A run still `running` whose process is gone
        reads `interrupted` (run_status)."""
        folder = self.run_dir(scenario, variant)
        try:
            confine.check(self.root, folder)
            info = json.loads((folder / "run.json").read_text())
            started = _started_at(info.get("started"))
            touched = tuple(info.get("joint_limits", {}).get("touched", {}))
        except (OSError, ValueError, AttributeError, TypeError, confine.LinkRefused):
            return None
        if started is None or started < math.floor(since):
            return None
        return RunRecord(scenario, variant, *run_status(info), folder, touched)

    def check_run_dir(self, scenario: str, variant: str) -> None:
        """LinkRefused if the run's folder, or its scenario's, is a symbolic link or a file (checked for
        every run of a batch before the first starts: nothing is written then)."""
        confine.check(self.root, self.run_dir(scenario, variant))

    def begin(self, scenario: Scenario, variant: str) -> TimeseriesWriter:
        """Before a run starts: an older run's files in its folder never survive a new start, the
        scenario's summary and figure go until `finish` rebuilds them (no summary that disagrees
        with the folders), and run.json says `running`. Returns the time series' writer (the run
        loop's sink)."""
        folder = confine.ensure_dir(self.root, self.run_dir(scenario.name, variant))  # no link on the way
        for stale in (*RUN_FILES, *RENDERED, *(f.name for f in folder.glob(".*.tmp*"))):
            confine.unlink(self.root, folder / stale)
        for stale in (*SCENARIO_FILES, "video.mp4"):  # the side-by-side video shows this run too
            confine.unlink(self.root, folder.parent / stale)
        identity = self._begun[(scenario.name, variant)] = _identity(scenario, variant, time.time())
        info = {"status": "running", "reason": "", **identity}
        # trailing blanks (still JSON): room to record the outcome in place if the disk fills up
        write_atomic(folder / "run.json", json.dumps(info, indent=2) + "\n" + " " * ROOM + "\n", self.root)
        return TimeseriesWriter(folder / "timeseries.csv")

    def write(self, out: Outcome) -> RunRecord:
        """The run's run.json (its outcome), and its time series if the run kept it in memory."""
        folder = self.run_dir(out.scenario.name, out.variant)
        if out.timeseries is not None:
            write_atomic(
                folder / "timeseries.csv",
                out.timeseries.to_csv(index=False, float_format=FLOAT_FORMAT),
                self.root,
            )
        identity = self._begun.pop((out.scenario.name, out.variant), None)
        touched = tuple(out.joint_limits.get("touched", {}))
        try:
            write_atomic(folder / "run.json", json.dumps(run_info(out, identity), indent=2) + "\n", self.root)
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT) or identity is None:
                raise
            reason = f"{out.reason}; " if out.reason else ""
            reason += f"run.json holds the outcome only: {exc.strerror} ({exc.filename})"
            status = "error" if out.status == "ok" else out.status
            self._record_in_place(folder / "run.json", {**identity, "status": status, "reason": reason,
                                                        "t_end": round(out.t_end, 6) if math.isfinite(out.t_end) else None})  # fmt: skip
            return RunRecord(out.scenario.name, out.variant, status, reason, folder, touched)
        return RunRecord(out.scenario.name, out.variant, out.status, out.reason, folder, touched)

    def _record_in_place(self, path: Path, info: dict[str, Any]) -> None:
        """The outcome written over the `running` run.json in place, into the room `begin` left (a full
        disk gives no block for a new file); OSError if it does not fit."""
        text = json.dumps(info, separators=(",", ":")).encode() + b"\n"
        with confine.folder_fd(self.root, path.parent, create=False) as dfd:
            fd = os.open(path.name, os.O_WRONLY | os.O_NOFOLLOW | os.O_CLOEXEC, dir_fd=dfd)
            try:
                if len(text) > os.fstat(fd).st_size:
                    raise OSError(errno.ENOSPC, "no room left in run.json for the outcome", str(path))
                with signals_held():
                    os.pwrite(fd, text, 0)
                    os.ftruncate(fd, len(text))
                    os.fsync(fd)
            finally:
                os.close(fd)

    def finish(self, scenario: Scenario) -> pd.DataFrame:
        """Rebuild DIR/<scenario>/summary.csv and the figure from the variant folders of this exact
        scenario (same scenario hash); folders of another configuration are left out, with a warning."""
        from hwbc_cli.results.plots import scenario_figure  # matplotlib only when a figure is made

        folder = self.root / scenario.name
        included, excluded = self.sources(scenario)
        for variant, why in excluded.items():
            log.warning("%s left out of summary.csv: %s; rerun it or delete it", folder / variant, why)
        frames, series = [], {}
        needed = summary_columns(scenario)  # ~10 of ~160 columns: an hour's run summarizes in ~100 MB
        for variant, info in included.items():
            df = read_timeseries(folder / variant / "timeseries.csv", needed)
            series[variant] = (df, info)
            frames.append(summary_rows(scenario, variant, df, info))
        summary = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
        if frames:
            text = summary.to_csv(index=False, float_format=FLOAT_FORMAT)
            write_atomic(folder / "summary.csv", text, self.root)
            for ext, data in scenario_figure(scenario, series).items():
                write_atomic(folder / f"figure.{ext}", data, self.root)
        else:  # nothing of this configuration left: an older summary or figure would mislead
            for name in SCENARIO_FILES:
                confine.unlink(self.root, folder / name)
        return summary

    def discard_summary(self, scenario: str) -> None:
        """Remove a scenario's summary.csv and figures (a rebuild that did not finish)."""
        for name in SCENARIO_FILES:
            with contextlib.suppress(OSError, confine.LinkRefused):
                confine.unlink(self.root, self.root / scenario / name)

    def sources(self, scenario: Scenario) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
        """The variant folders `finish` uses ({variant: run.json}) and those it leaves out
        ({variant: why}): only complete folders of this exact scenario (same scenario hash)."""
        folder, h = self.root / scenario.name, scenario_hash(scenario)
        included: dict[str, dict[str, Any]] = {}
        excluded: dict[str, str] = {}
        for variant in scenario.variants:
            vdir = folder / variant
            if vdir.is_symlink() or folder.is_symlink():  # never read through a link (results/confine.py)
                excluded[variant] = "a symbolic link (hwbc reads no run through a link)"
                continue
            if not all((vdir / f).is_file() and not (vdir / f).is_symlink() for f in RUN_FILES):
                continue
            try:
                info = json.loads((vdir / "run.json").read_text())
            except (OSError, ValueError) as exc:
                excluded[variant] = f"unreadable run.json ({exc})"
                continue
            if not isinstance(info, dict) or info.get("scenario_hash") != h:
                other = info.get("robot") if isinstance(info, dict) else None
                what = f"robot {other}" if other and other != scenario.robot else "other scenario hash"
                excluded[variant] = f"from another configuration of {scenario.name} ({what})"
                continue
            included[variant] = {**info, **dict(zip(("status", "reason"), run_status(info), strict=True))}
        return included, excluded


def process_start(pid: int) -> float | None:
    """When process `pid` started (seconds since the epoch, to the kernel's clock tick), from Linux's
    /proc; None where it cannot be told (no /proc, no such process)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        ticks = int(stat[stat.rindex(")") + 2 :].split()[19])  # field 22, after the command's ")"
        boot = next(int(line.split()[1]) for line in Path("/proc/stat").read_text().splitlines()
                    if line.startswith("btime "))  # fmt: skip
    except (OSError, ValueError, IndexError, StopIteration):
        return None
    return boot + ticks / os.sysconf("SC_CLK_TCK")


def _alive(writer: Any, started: Any = None) -> bool:
    """Whether a run.json's writer process may still run (on another host: cannot tell, so yes). A
    live pid is the writer only if that process started when the writer did (`process_start` in
    run.json; older files: not after the run began): a pid reused by a later process is not."""
    if not isinstance(writer, dict) or writer.get("host") != socket.gethostname():
        return True
    try:
        pid = int(writer["pid"])
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, KeyError, TypeError, ValueError, OverflowError):
        return True
    now = process_start(pid)
    if now is None:
        return True
    recorded = writer.get("process_start")
    if isinstance(recorded, int | float):
        return abs(now - recorded) < 1.0  # boot time and clock ticks round to a second at worst
    began = _started_at(started)
    return began is None or now <= began + 1.0


def _started_at(text: Any) -> float | None:
    """run.json's `started` (STARTED_FORMAT) as seconds since the epoch; None if it is not one."""
    try:
        return datetime.strptime(str(text), STARTED_FORMAT).timestamp()
    except ValueError:
        return None


def run_status(info: dict[str, Any]) -> tuple[str, str]:
    """(status, reason) of a run.json: a run still `running` whose process is gone counts as
    `interrupted` (killed by SIGKILL, out of memory or a crash; its time series is kept)."""
    status, reason = str(info.get("status", "?")), str(info.get("reason", ""))
    if status == "running" and not _alive(info.get("writer"), info.get("started")):
        w = info.get("writer", {})
        return "interrupted", (
            f"the run's process (pid {w.get('pid', '?')}) ended without recording an outcome "
            "(killed, e.g. SIGKILL or out of memory); timeseries.csv holds the rows written until then"
        )
    return status, reason


def _identity(scenario: Scenario, variant: str, started: float) -> dict[str, Any]:
    """What run.json says of a run from its start: which run (a new id), of what, from which code,
    by whom."""
    revision, packages = provenance.of_this_process()
    return {
        "run_id": f"{time.strftime('%Y%m%dT%H%M%S', time.gmtime(started))}-{uuid.uuid4().hex[:8]}",
        "scenario": scenario.to_dict(),
        "scenario_file": str(scenario.path),
        "overrides": list(scenario.overrides),
        "scenario_hash": scenario_hash(scenario),
        "variant": variant,
        "robot": scenario.robot,
        "robot_digest": scenario.robot_digest,
        "hwbc_version": __version__,
        "git_revision": revision,
        "packages": packages,
        "started": time.strftime(STARTED_FORMAT, time.localtime(started)),
        "writer": {"host": socket.gethostname(), "pid": os.getpid(), "process_start": _PROCESS_START},
        "log_every_ticks": LOG_EVERY,
        "threads": provenance.threads(),
    }


_PROCESS_START = process_start(os.getpid())  # this process's, in every run.json it writes (_alive)


def run_info(out: Outcome, identity: dict[str, Any] | None = None) -> dict[str, Any]:
    """run.json: status, the resolved scenario, provenance, the plant's settings, tick statistics.
    identity: the run's `_identity` from `begin` (a new one if it was not begun)."""
    tick_us = out.tick_s * 1e6
    info: dict[str, Any] = {
        "status": out.status,
        "reason": out.reason,
        "t_end": round(out.t_end, 6) if math.isfinite(out.t_end) else None,
        **(identity or _identity(out.scenario, out.variant, out.started)),
        "contact": out.contact,
        "wall_time_s": round(out.wall_time_s, 3),
        "ticks": int(len(tick_us)),
        "timeseries_rows": out.rows,
        "qp_status_ticks": out.qp_status,  # ticks per QP status; `failed` ticks held the previous torque
        "joint_limits": out.joint_limits,  # joints within a margin of their stops: when, how long
        "tick_us": {
            k: float(f(tick_us))
            for k, f in (("median", np.median), ("p99", lambda x: np.percentile(x, 99)), ("max", np.max))
        }
        if len(tick_us)
        else {},  # fmt: skip
    }
    if out.traceback:
        info["traceback"] = out.traceback
    return info
