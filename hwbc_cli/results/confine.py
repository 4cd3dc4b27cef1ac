"""Nothing hwbc writes or deletes inside an output folder goes through a symbolic link.

A results folder can come from someone else (a shared folder, an archive, a git checkout: git stores
links), so a planted `DIR/com_step/hro -> /elsewhere` or `DIR/.hwbc-lock -> /victim` must not make
hwbc write, truncate or delete files outside DIR. The folder the user names (`--out DIR`) is theirs
and may itself be a link; everything below it is walked one component at a time with
`O_NOFOLLOW | O_DIRECTORY` from a descriptor of the parent, so a link is refused even if it appears
between a check and a write. A file that is itself a link is never opened: it is replaced (rename)
or removed (unlink), which acts on the link, not on its target.
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Iterator
from pathlib import Path

from hwbc_cli.errors import HwbcError


class LinkRefused(HwbcError):
    """A symbolic link (or a file where a folder belongs) inside an output folder."""


def _parts(root: Path, path: Path) -> tuple[str, ...]:
    """path's components below root (lexically, no '..'); LinkRefused if path is not below root."""
    root_s, path_s = os.path.normpath(os.path.abspath(root)), os.path.normpath(os.path.abspath(path))
    if path_s == root_s:
        return ()
    rel = os.path.relpath(path_s, root_s)
    if rel == ".." or rel.startswith(".." + os.sep):
        raise LinkRefused(f"{path}: outside the output folder {root}")
    return tuple(p for p in rel.split(os.sep) if p not in ("", "."))


def _refusal(root: Path, at: Path, exc: OSError) -> LinkRefused:
    if exc.errno in (errno.ELOOP, errno.EMLINK) or os.path.islink(at):
        return LinkRefused(
            f"{at}: a symbolic link inside the output folder {root}; hwbc never writes through a "
            "link there (it could point anywhere): remove the link, or give another --out"
        )
    if exc.errno == errno.ENOTDIR:
        return LinkRefused(
            f"{at}: not a folder (hwbc needs a folder there): remove it, or give another --out"
        )
    return LinkRefused(f"{at}: {exc.strerror}")


@contextlib.contextmanager
def folder_fd(root: Path, folder: Path, create: bool = True) -> Iterator[int]:
    """A descriptor of `folder` (below or equal to `root`), reached without following any link
    below root, creating the missing folders if `create`. LinkRefused if a component is a link or
    not a folder; FileNotFoundError if one is missing and not `create`."""
    root = Path(root)
    if create:  # the output folder itself is the user's: made as they named it
        root.mkdir(parents=True, exist_ok=True)
    fd = os.open(root, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    at = root
    try:
        for name in _parts(root, Path(folder)):
            at = at / name
            if create:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(name, 0o755, dir_fd=fd)
            try:
                nfd = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC, dir_fd=fd)
            except OSError as exc:
                if exc.errno == errno.ENOENT:
                    raise
                raise _refusal(root, at, exc) from None
            os.close(fd)
            fd = nfd
        yield fd
    finally:
        os.close(fd)


def ensure_dir(root: Path, folder: Path) -> Path:
    """mkdir -p of `folder` below `root`, never through a link (LinkRefused). Returns folder."""
    with folder_fd(root, folder):
        return Path(folder)


def check(root: Path, folder: Path) -> None:
    """LinkRefused if an existing component of `folder` below `root` is a link or not a folder
    (nothing is created; a missing part is fine: hwbc will create it)."""
    try:
        with folder_fd(root, folder, create=False):
            pass
    except FileNotFoundError:
        return


def unlink(root: Path, path: Path) -> None:
    """Remove a file below root if it is there (a link is removed itself, never its target); the
    folders on the way are not followed through links (LinkRefused) nor created."""
    path = Path(path)
    try:
        with folder_fd(root, path.parent, create=False) as fd, contextlib.suppress(FileNotFoundError):
            os.unlink(path.name, dir_fd=fd)
    except FileNotFoundError:
        return
