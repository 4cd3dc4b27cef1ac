"""Where there is no screen or no OpenGL: one `error:` line, exit 2, nothing written."""

from __future__ import annotations

import ctypes.util
import shutil
from pathlib import Path

import pytest
from helpers import hwbc


def test_view_on_a_headless_machine(run_dir: Path) -> None:
    proc = hwbc("view", str(run_dir), env={"DISPLAY": "", "WAYLAND_DISPLAY": ""})
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "hwbc render" in lines[0], proc.stderr


BACKENDS = ["invalid"]  # mujoco refuses it at import (RuntimeError)
if ctypes.util.find_library("OSMesa") is None:  # OSMesa not installed: the context cannot start
    BACKENDS.append("osmesa")


@pytest.mark.parametrize("backend", BACKENDS)
def test_no_gl_backend(run_dir: Path, tmp_path: Path, backend: str) -> None:
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    proc = hwbc("render", str(run), env={"MUJOCO_GL": backend})
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: no OpenGL backend"), proc.stderr
    assert f"MUJOCO_GL={backend}" in lines[0] and "libegl1" in lines[0] and "MUJOCO_GL=osmesa" in lines[0]
    assert not (run / "video.mp4").exists() and not (run / "contacts.png").exists()
    assert not list(run.glob(".*tmp*"))


def test_contacts_command(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "c.png"
    proc = hwbc("contacts", str(run_dir), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert f"{out}: contact view" in proc.stdout and out.stat().st_size > 10_000
    bad = hwbc("contacts", str(run_dir.parent), "--out", str(out))  # a scenario folder: one file each
    assert bad.returncode == 2 and bad.stderr.count("error:") == 1
