"""timeseries.csv written as the run goes, and read back whole-lines-only.

The writer is the run loop's sink (experiment/loop.Sink): the header when the run starts, then a block
of rows at a time (one simulated second), each block one write to the operating system, so a process
killed at any point (SIGKILL, out of memory) leaves every block written before it readable; the
file is synced to disk when the run ends. The format is the one pandas' `to_csv(float_format=
FLOAT_FORMAT)` writes: numbers with 9 significant digits, an empty field for NaN.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np
import pandas as pd

from hwbc_cli.errors import stop_signals
from hwbc_cli.experiment.loop import LABELS

FLOAT_FORMAT = "%.9g"  # every CSV hwbc writes: 9 significant digits


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Ctrl-C, SIGTERM and SIGHUP wait until the block is done (then they arrive as usual): a write
    and the count of what it wrote can never be torn apart by an interruption."""
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, stop_signals())
    except (AttributeError, OSError, ValueError):  # no POSIX signal masks here
        old = None
    try:
        yield
    finally:
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


class TimeseriesWriter:
    """Streams one run's rows into `path` (truncated at open). `rows` counts the rows written."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._fd: int | None = None
        self._row = ""
        self.rows = 0

    def open(self, columns: list[str]) -> None:
        if list(columns[-len(LABELS) :]) != list(LABELS):
            raise ValueError(f"timeseries: the last columns must be {LABELS}, got {columns[-len(LABELS) :]}")
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o644)
        numbers = len(columns) - len(LABELS)
        self._row = ",".join([FLOAT_FORMAT] * numbers + ["%s"] * len(LABELS)) + "\n"
        with signals_held():
            self._write(",".join(_field(c) for c in columns) + "\n")

    def write(self, block: np.ndarray, labels: list[tuple[str, str]]) -> None:
        """One block of rows: numbers (rows × columns before the labels) and the labels per row."""
        fmt, nan = self._row, np.isnan(block).any(axis=1)
        lines = []
        for row, lab, has_nan in zip(block.tolist(), labels, nan.tolist(), strict=True):
            text = tuple(_field(s) for s in lab)
            if has_nan:  # pandas writes NaN as an empty field
                lines.append(",".join(["" if x != x else FLOAT_FORMAT % x for x in row] + list(text)) + "\n")
            else:
                lines.append(fmt % (*row, *text))
        with signals_held():  # `rows` always counts exactly the rows in the file
            self._write("".join(lines))
            self.rows += len(lines)

    def close(self) -> None:
        """Sync to disk and close (again: nothing)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

    def _write(self, text: str) -> None:
        if self._fd is None:
            raise ValueError(f"{self.path}: the writer is not open")
        data = memoryview(text.encode())
        while data:
            try:
                done = os.write(self._fd, data)
            except OSError as exc:  # a full disk: name the file in the one-line message
                raise OSError(exc.errno, exc.strerror, str(self.path)) from None
            data = data[done:]


def _field(s: str) -> str:
    """A CSV field as pandas writes it: quoted only if it holds a comma, a quote or a line break."""
    if any(c in s for c in ',"\n\r'):
        return '"' + s.replace('"', '""') + '"'
    return s


def read_timeseries(path: Path | IO[bytes]) -> pd.DataFrame:
    """timeseries.csv as a DataFrame; a last line cut short (a writer killed mid-write) is dropped."""
    data = path.read() if hasattr(path, "read") else Path(path).read_bytes()
    if data and not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
    return pd.read_csv(io.BytesIO(data))
