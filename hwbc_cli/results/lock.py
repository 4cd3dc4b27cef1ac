"""One writer per results folder: DIR/.hwbc-lock, held with flock(2) for as long as a batch writes.

The operating system releases the lock when its holder dies (SIGKILL included), so a lock left by a
dead process is taken over without anyone removing files; the file's content (pid, host, since,
command) only names the holder in the message a second writer gets. The lock is re-entrant within
a process (the CLI takes it before anything is written, `run_batch` takes it again) and not
inherited: pool workers write under their parent's lock.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import logging
import os
import socket
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hwbc_cli.errors import HwbcError

log = logging.getLogger(__name__)
LOCK_FILE = ".hwbc-lock"
_HELD: dict[Path, tuple[int, int]] = {}  # folder → (file descriptor, depth) held by this process


class FolderBusy(HwbcError):
    """Another process writes the results folder."""


class FolderUnusable(HwbcError):
    """The results folder cannot be created or written (a file in the way, /proc, read-only...)."""


def holder(folder: Path) -> dict[str, Any] | None:
    """Who holds the folder's lock now (its recorded pid, host, since, command), or None if free."""
    path = Path(folder) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC | os.O_NOFOLLOW)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _content(fd) or {"pid": "?", "host": "?"}
        except OSError:  # a filesystem without locks: nobody can tell
            return None
        return None
    finally:
        os.close(fd)


def _content(fd: int) -> dict[str, Any]:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        info = json.loads(os.read(fd, 65536) or b"{}")
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def _describe(info: dict[str, Any]) -> str:
    return f"pid {info.get('pid', '?')} on host {info.get('host', '?')}, since {info.get('since', '?')}"


def _make_folder(folder: Path) -> list[Path]:
    """mkdir -p, returning the folders it created (to remove them again if the lock fails)."""
    created: list[Path] = []
    missing = folder
    while not missing.exists():
        created.append(missing)
        missing = missing.parent
    for d in reversed(created):
        d.mkdir()
    return created


@contextlib.contextmanager
def folder_lock(folder: Path | str) -> Iterator[Path]:
    """Hold DIR's lock (creating DIR if needed) for the `with` block.

    FolderBusy if a live process holds it; FolderUnusable if DIR cannot be created or written. Both
    are raised before anything is written (a folder created for the lock is removed again)."""
    folder = Path(folder)
    key = folder.resolve()
    if key in _HELD:
        fd, depth = _HELD[key]
        _HELD[key] = (fd, depth + 1)
        try:
            yield folder
        finally:
            fd, depth = _HELD[key]
            _HELD[key] = (fd, depth - 1)
        return
    fd = _acquire(folder)
    _HELD[key] = (fd, 1)
    try:
        yield folder
    finally:
        del _HELD[key]
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)  # free: the file stays (removing it would race with a new holder)
        os.close(fd)


def check_usable(folder: Path) -> None:
    """The results folder exists as a writable folder or can be created (nothing is written)."""
    if folder.exists() and not folder.is_dir():
        raise FolderUnusable(f"--out: {folder} exists and is not a folder")
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise FolderUnusable(f"--out: {existing} is not a folder, so {folder} cannot be created")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise FolderUnusable(f"--out: {existing} is not writable")
    if (folder / LOCK_FILE).is_symlink():
        raise FolderUnusable(_LINKED.format(folder=folder, lock=folder / LOCK_FILE))


_LINKED = (
    "--out {folder}: {lock} is a symbolic link; hwbc never writes through a link in its output "
    "folder (it could point anywhere): remove it, or give another --out"
)


def _acquire(folder: Path) -> int:
    check_usable(folder)
    created: list[Path] = []
    try:
        created = _make_folder(folder)
        # O_NOFOLLOW: a planted link `.hwbc-lock -> /victim` must not truncate or create its target
        fd = os.open(folder / LOCK_FILE, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        _remove(created)
        if exc.errno == errno.ELOOP:
            raise FolderUnusable(_LINKED.format(folder=folder, lock=folder / LOCK_FILE)) from None
        where = exc.filename or folder
        raise FolderUnusable(f"--out {folder}: cannot write there ({where}: {exc.strerror})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        info = _content(fd)
        os.close(fd)
        raise FolderBusy(
            f"--out {folder}: another hwbc run writes there ({_describe(info)}); "
            "wait for it to end or give another --out"
        ) from None
    except OSError as exc:  # a filesystem without flock (some network mounts): go on, unguarded
        if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS):
            os.close(fd)
            raise FolderUnusable(
                f"--out {folder}: cannot lock {folder / LOCK_FILE}: {exc.strerror}"
            ) from None
        log.warning("%s: the filesystem has no locks; two runs on this folder would not be stopped", folder)
    previous = _content(fd)
    if previous.get("pid") and previous.get("pid") != os.getpid():
        log.warning("%s: taking over the lock of %s: that process is gone", folder, _describe(previous))
    me = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "since": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "command": " ".join(sys.argv),
    }
    try:
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, (json.dumps(me) + "\n").encode())
    except OSError as exc:
        os.close(fd)
        _remove(created)
        raise FolderUnusable(f"--out {folder}: cannot write {folder / LOCK_FILE}: {exc.strerror}") from None
    return fd


def _remove(created: list[Path]) -> None:
    for d in created:  # innermost first
        with contextlib.suppress(OSError):
            (d / LOCK_FILE).unlink(missing_ok=True)
            d.rmdir()
