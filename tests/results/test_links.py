"""A symbolic link planted in an output folder never makes hwbc write, truncate or delete anything
outside it (issue 29, security item 1; results/confine.py).

Each test plants the hostile link beside a victim folder outside the output folder, runs the real
thing (the CLI in a subprocess, a real simulation, the sweep's record writer), and asserts that the
victim folder is exactly as it was: same names, same bytes."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from hwbc_cli.results import confine
from hwbc_cli.results.lock import FolderUnusable, folder_lock
from hwbc_cli.results.store import write_atomic
from hwbc_cli.sweep import records
from tests.helpers import hwbc, short_scenario

SHORT = ("--variant", "hro")  # short_scenario: 0.5 s settling, 1.5 s


def _victim(tmp_path: Path) -> Path:
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "precious.txt").write_text("do not touch\n")
    (victim / "run.json").write_text('{"mine": true}\n')
    (victim / "timeseries.csv").write_text("t\n0\n")
    return victim


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _run(tmp_path: Path, out: Path):
    return hwbc("run", str(short_scenario(tmp_path)), *SHORT, "--out", str(out), "-q")


def test_a_planted_lock_link_neither_truncates_nor_creates_its_target(tmp_path):
    victim = _victim(tmp_path)
    before = _snapshot(victim)
    for name, target in (("L01", victim / "precious.txt"), ("L08", victim / "new_file.txt")):
        out = tmp_path / name
        out.mkdir()
        (out / ".hwbc-lock").symlink_to(target)
        res = _run(tmp_path, out)
        assert res.returncode == 2, res.stderr
        assert "symbolic link" in res.stderr and ".hwbc-lock" in res.stderr
        assert _snapshot(victim) == before  # neither truncated nor created
        assert sorted(p.name for p in out.iterdir()) == [".hwbc-lock"]  # nothing written beside it


def test_folder_lock_refuses_a_link_in_process(tmp_path):
    victim = _victim(tmp_path)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / ".hwbc-lock").symlink_to(victim / "precious.txt")
    with pytest.raises(FolderUnusable, match="symbolic link"), folder_lock(tmp_path / "out"):
        pass
    assert (victim / "precious.txt").read_text() == "do not touch\n"


@pytest.mark.parametrize("where", ["variant", "scenario"])
def test_a_linked_run_folder_is_refused_before_any_run(tmp_path, where):
    victim = _victim(tmp_path)
    before = _snapshot(victim)
    out = tmp_path / "out"
    if where == "variant":  # DIR/com_step/hro -> victim
        (out / "com_step").mkdir(parents=True)
        (out / "com_step" / "hro").symlink_to(victim)
    else:  # DIR/com_step -> victim
        out.mkdir()
        (out / "com_step").symlink_to(victim)
    res = _run(tmp_path, out)
    assert res.returncode == 2, res.stderr
    assert "symbolic link inside the output folder" in res.stderr
    assert _snapshot(victim) == before  # old files there are not deleted, none written


def test_write_atomic_replaces_a_file_link_and_refuses_a_folder_link(tmp_path):
    victim = _victim(tmp_path)
    before = _snapshot(victim)
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.csv").symlink_to(victim / "precious.txt")
    write_atomic(out / "summary.csv", "a,b\n", out)
    assert not (out / "summary.csv").is_symlink() and (out / "summary.csv").read_text() == "a,b\n"
    (out / "figures").symlink_to(victim)
    with pytest.raises(confine.LinkRefused, match="symbolic link"):
        write_atomic(out / "figures" / "x.png", b"png", out)
    (out / "deep").mkdir()
    (out / "deep" / "er").symlink_to(victim)
    with pytest.raises(confine.LinkRefused):
        write_atomic(out / "deep" / "er" / "more" / "run.json", "{}", out)
    with pytest.raises(confine.LinkRefused):
        confine.unlink(out, out / "figures" / "precious.txt")
    assert _snapshot(victim) == before
    assert not list(out.rglob(".*.tmp-*"))  # no temporary file left behind


def test_a_sweep_record_behind_a_link_is_neither_written_nor_read(tmp_path):
    victim = _victim(tmp_path)
    (victim / "hro").mkdir()
    (victim / "hro" / "run.json").write_text(json.dumps({"status": "ok"}))
    (victim / "hro" / "summary.csv").write_text("scenario\n")
    before = _snapshot(victim)
    out = tmp_path / "sweep"
    (out / "points").mkdir(parents=True)
    (out / "points" / "abc123").symlink_to(victim)
    with pytest.raises(confine.LinkRefused, match="abc123"):
        records.check_links(out)
    assert records.read_record(out, "abc123", "hro") is None  # a finished-looking record is not reused
    result = {"summary_csv": "x\n", "run_json": json.dumps({"status": "ok"})}
    with pytest.raises(confine.LinkRefused):
        records.write_record(out, "abc123", "hro", result, {"point_id": "abc123"})
    assert _snapshot(victim) == before
    os.unlink(out / "points" / "abc123")
    records.check_links(out)  # and a clean folder passes
    records.write_record(out, "abc123", "hro", result, {"point_id": "abc123"})
    assert (
        json.loads((out / "points" / "abc123" / "hro" / "run.json").read_text())["sweep"]["point_id"]
        == "abc123"
    )
