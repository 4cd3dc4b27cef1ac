"""Where a run came from: hwbc's version, the git revision of its sources, package versions, threads."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

PACKAGES = (
    "pin", "mujoco", "casadi", "clarabel", "daqp", "numba", "numpy", "pandas", "matplotlib", "typer",
    "pyyaml",
)  # fmt: skip
# What a run's result depends on in the checkout; changes elsewhere (results/ itself, docs) do not
# make a run "-dirty".
SOURCES = ("hwbc_cli", "robots", "scenarios", "pyproject.toml")
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def git_revision(root: Path | None = None) -> str:
    """HEAD of the checkout (hwbc's own by default), with "-dirty" if a tracked file of SOURCES
    differs from it."""
    try:
        root = root or Path(__file__).resolve().parents[2]
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no",
                                "--", *SOURCES], capture_output=True, text=True, timeout=5)  # fmt: skip
        return (
            out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
            if out.returncode == 0
            else "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for p in PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "missing"
    return out


def threads() -> dict[str, str | None]:
    return {k: os.environ.get(k) for k in THREAD_VARIABLES}


@functools.cache
def of_this_process() -> tuple[str, dict[str, str]]:
    """(git_revision(), package_versions()) once per process: the code a process runs is the code it
    loaded at its start, so every run of a batch records the same (and git runs once, not per run)."""
    return git_revision(), package_versions()
