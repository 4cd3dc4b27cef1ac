"""Where a run came from: hwbc's version, the git revision of its sources, package versions, threads."""

from __future__ import annotations

import functools
import hashlib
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


def source_digest(root: Path | None = None) -> str:
    """'' when SOURCES are as committed (or this is no git checkout); else 16 hex digits of what
    differs from HEAD: the uncommitted diff of SOURCES (`git diff --binary HEAD`) and the untracked
    files under them (path and bytes). git_revision says only "-dirty"; this says which edit, so two
    checkouts with the same edit agree and any further edit gives another digest."""
    root = root or Path(__file__).resolve().parents[2]
    git = ["git", "-C", str(root)]
    try:
        diff = subprocess.run(
            [*git, "diff", "--binary", "HEAD", "--", *SOURCES], capture_output=True, timeout=30
        )
        new = subprocess.run([*git, "ls-files", "-z", "--others", "--exclude-standard", "--", *SOURCES],
                             capture_output=True, timeout=30)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return ""
    if diff.returncode or new.returncode:
        return ""
    names = sorted(n for n in new.stdout.split(b"\0") if n)
    if not diff.stdout and not names:
        return ""
    h = hashlib.sha256(diff.stdout)
    for name in names:
        h.update(b"\0" + name + b"\0")
        try:
            h.update((root / os.fsdecode(name)).read_bytes())
        except OSError as exc:  # a link to nowhere, a folder git lists: its name and why
            h.update(str(exc.errno).encode())
    return h.hexdigest()[:16]


@functools.cache
def source_of_this_process() -> str:
    """source_digest() once per process (the code it loaded at its start, as of_this_process)."""
    return source_digest()


def revision_identity() -> str:
    """The code a sweep's point ids and worker check rest on: git_revision(), and for a checkout
    with uncommitted sources `+` their digest (`<sha>-dirty+<digest>`): a `-dirty` label alone made
    a resumed sweep reuse the records of another uncommitted edit (issue 29, item 8)."""
    revision, digest = of_this_process()[0], source_of_this_process()
    return f"{revision}+{digest}" if digest else revision
