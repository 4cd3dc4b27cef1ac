"""A full disk (issue 29, item 13): the batch exits 1 with a clear line, and run.json says `error`
whenever it can be written (the `running` run.json keeps room for the outcome). The disk is a real
tmpfs of a size chosen from a first run's files: half its time series (full while the run writes),
or the run folder plus a little (full while the summary and figures are written)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from helpers import hwbc, short_scenario


def _mount(folder: Path, size: int) -> None:
    folder.mkdir()
    res = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True
    )
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root): {res.stderr.decode().strip()}")


@pytest.fixture
def disks(tmp_path):
    """disks(name, size): a tmpfs of `size` bytes at tmp_path/name, unmounted after the test."""
    mounted: list[Path] = []

    def make(name: str, size: int) -> Path:
        _mount(tmp_path / name, size)
        mounted.append(tmp_path / name)
        return tmp_path / name

    yield make
    for m in mounted:
        subprocess.run(["umount", str(m)], check=False)


def test_a_full_disk_exits_1_and_run_json_says_error(tmp_path, disks):
    scenario = short_scenario(tmp_path)
    ref = tmp_path / "ref"
    assert hwbc("run", str(scenario), "--variant", "hro", "--out", str(ref), "-q").returncode == 0
    series = (ref / "com_step" / "hro" / "timeseries.csv").stat().st_size
    folder = sum(p.stat().st_size for p in (ref / "com_step" / "hro").iterdir())

    during = disks("during", series // 2)  # full while the time series is written
    res = hwbc("run", str(scenario), "--variant", "hro", "--out", str(during / "res"), "-q")
    assert res.returncode == 1, res.stderr
    assert "None:" not in res.stderr and "Traceback" not in res.stderr
    info = json.loads((during / "res" / "com_step" / "hro" / "run.json").read_text())
    assert info["status"] == "error", info["status"]
    assert "No space left on device" in info["reason"] and "timeseries.csv" in info["reason"]

    after = disks("after", folder + 64 * 1024)  # the run fits, its summary and figures do not
    res = hwbc("run", str(scenario), "--variant", "hro", "--out", str(after / "res"), "-q")
    assert res.returncode == 1, res.stderr  # was 0
    assert "no summary and figures" in res.stderr and "No space left on device" in res.stderr
    assert not (after / "res" / "com_step" / "summary.csv").exists()
