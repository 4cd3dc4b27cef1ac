"""timeseries.csv written as the run goes, and read back whole-lines-only.

The writer is the run loop's sink (experiment/loop.Sink): the header when the run starts, then a block
of rows at a time (one simulated second), each block one write to the operating system, so a process
killed at any point (SIGKILL, out of memory) leaves every block written before it readable; the
file is synced to disk when the run ends. The format is the one pandas' `to_csv(float_format=
FLOAT_FORMAT)` writes: numbers with 9 significant digits, an empty field for NaN.

The numbers are formatted by a compiled kernel (`format_g9`) that writes exactly what Python's
`FLOAT_FORMAT % x` writes, ~5x faster (Python's formatter was the runner's largest cost after the
controller and MuJoCo); the few numbers it cannot decide exactly, Python formats.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
from numba import njit

from hwbc_cli.errors import stop_signals
from hwbc_cli.experiment.loop import LABELS

FLOAT_FORMAT = "%.9g"  # every CSV hwbc writes: 9 significant digits
_P10 = 300  # the compiled formatter takes 1e-290 <= |x| <= 1e290 (the scale 10^n for |n| <= 300)
_FIELD = 17  # bytes a number can take: sign, 9 digits, point, "e-300" or "0.000", comma
_SCRATCH = 24  # format_g9 forms the digits at out[k + 24 : k + 33]: out needs 33 bytes past k
_PAIRS = np.frombuffer("".join(f"{i:02d}" for i in range(100)).encode(), dtype=np.uint8).copy()


def _pow10() -> np.ndarray:
    """Row n + _P10: 10^n as an unevaluated double-double (hi, lo) with hi + lo exact to 2⁻¹⁰⁶,
    for |n| <= _P10 (integer arithmetic: int → float and int / int round correctly)."""
    out = np.zeros((2 * _P10 + 1, 2))
    for n in range(_P10 + 1):
        d = 10**n
        h = float(d)
        out[_P10 + n] = h, float(d - int(h))
        if n:
            h = 1 / d
            num, den = h.as_integer_ratio()
            out[_P10 - n] = h, (den - num * d) / (den * d)
    return out


_POW10 = _pow10()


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


_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC | os.O_NOFOLLOW  # never through a link


class TimeseriesWriter:
    """Streams one run's rows into `path` (truncated at open). `rows` counts the rows written."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._fd: int | None = None
        self._buf = np.empty(0, dtype=np.uint8)  # the formatted numbers of a block
        self._labels: dict[tuple[str, ...], bytes] = {}  # a row's labels → their CSV text
        self.rows = 0

    def open(self, columns: list[str]) -> None:
        if list(columns[-len(LABELS) :]) != list(LABELS):
            raise ValueError(f"timeseries: the last columns must be {LABELS}, got {columns[-len(LABELS) :]}")
        self._fd = os.open(self.path, _FLAGS, 0o644)
        with signals_held():
            self._write((",".join(_field(c) for c in columns) + "\n").encode())

    def write(self, block: np.ndarray, labels: list[tuple[str, str]]) -> None:
        """One block of rows: numbers (rows × columns before the labels) and the labels per row."""
        block = np.ascontiguousarray(block, dtype=float)
        if block.shape[0] != len(labels):
            raise ValueError(f"timeseries: {block.shape[0]} rows of numbers, {len(labels)} of labels")
        if self._buf.size < block.size * _FIELD + _SCRATCH + 9:  # once per run: ~0.5 MB of text
            self._buf = np.empty(block.size * _FIELD + _SCRATCH + 9, dtype=np.uint8)
        buf, ends = self._buf, np.empty(block.shape[0] + 1, dtype=np.int64)
        exact = format_rows(block, _POW10, buf, ends).tolist()
        mv, at = memoryview(buf.data), ends.tolist()
        parts: list[bytes | memoryview] = []
        for i, lab in enumerate(labels):
            if exact[i]:
                parts.append(mv[at[i] : at[i + 1]])
            else:  # a number the kernel left to Python; pandas writes NaN as an empty field
                parts.append(
                    ",".join(["" if x != x else FLOAT_FORMAT % x for x in block[i].tolist()]).encode()
                )
            if (text := self._labels.get(lab)) is None:  # a run has a handful of distinct labels
                text = self._labels[lab] = ("," + ",".join(_field(s) for s in lab) + "\n").encode()
            parts.append(text)
        with signals_held():  # `rows` always counts exactly the rows in the file
            self._write(b"".join(parts))
            self.rows += len(labels)

    def close(self) -> None:
        """Sync to disk and close (again: nothing)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

    def _write(self, text: bytes) -> None:
        if self._fd is None:
            raise ValueError(f"{self.path}: the writer is not open")
        data = memoryview(text)
        while data:
            try:
                done = os.write(self._fd, data)
            except OSError as exc:  # a full disk: name the file in the one-line message
                raise OSError(exc.errno, exc.strerror, str(self.path)) from None
            data = data[done:]


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def format_rows(block, pow10, buf, ends):  # pragma: no cover (compiled)
    """Each row of `block` as FLOAT_FORMAT % x joined by commas (NaN: an empty field) into buf, row i
    at buf[ends[i] : ends[i + 1]]; per row whether it is exact (False: a number needs Python)."""
    exact = np.ones(block.shape[0], dtype=np.bool_)
    k = 0
    for i in range(block.shape[0]):
        ends[i] = k
        for j in range(block.shape[1]):
            if j:
                buf[k] = 44  # ','
                k += 1
            end = format_g9(buf, k, block[i, j], pow10)
            if end < 0:
                exact[i] = False
                break
            k = end
    ends[block.shape[0]] = k
    return exact


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False, inline="always")
def _two_prod(a, b):  # pragma: no cover (compiled)
    """(p, err) with p = fl(a·b) and p + err = a·b exactly (Dekker's product: no FMA needed)."""
    p = a * b
    c = 134217729.0 * a  # 2²⁷ + 1: Veltkamp's split
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False, inline="always")
def _scaled(a, e, pow10):  # pragma: no cover (compiled)
    """a · 10^(8 − e) as a double-double (hi, lo), relative error below 2⁻¹⁰⁴."""
    ph, pl = pow10[8 - e + _P10, 0], pow10[8 - e + _P10, 1]
    hi, lo = _two_prod(a, ph)
    lo += a * pl
    s = hi + lo
    return s, lo - (s - hi)


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def format_g9(out, k, x, pow10):  # pragma: no cover (compiled)
    """FLOAT_FORMAT % x ("%.9g") written at out[k:] (NaN: nothing; out needs _SCRATCH + 9 bytes
    past k); the end, or −1 if x is for
    Python's formatter: its 10th significant digit within 1e-9 of a tie, or |x| outside
    [1e-290, 1e290].

    y = |x| · 10^(8 − e), e = ⌊log₁₀|x|⌋, lies in [1e8, 1e9) and is known to 1e-22 (double-double);
    Python (dtoa) rounds y's exact value half-to-even, so away from a tie the nearest integer is its
    9 digits. Then %g's layout: fixed-point for −4 <= e < 9, else d.dddddddde±XX, trailing zeros
    and a bare point dropped."""
    if x != x:
        return k
    neg = x < 0.0 or (x == 0.0 and math.copysign(1.0, x) < 0.0)
    a = -x if neg else x
    if neg:
        out[k] = 45  # '-'
        k += 1
    if a == 0.0:
        out[k] = 48
        return k + 1
    if a == math.inf:
        out[k], out[k + 1], out[k + 2] = 105, 110, 102  # 'inf'
        return k + 3
    if a < 1e-290 or a > 1e290:
        return -1
    e = int(math.floor((math.frexp(a)[1] - 1) * 0.30102999566398120))  # e or e − 1: fixed below
    hi, lo = _scaled(a, e, pow10)
    if hi < 1e8:  # (not with the estimate above; kept for any other one)
        e -= 1
        hi, lo = _scaled(a, e, pow10)
    elif hi >= 1e9:
        e += 1
        hi, lo = _scaled(a, e, pow10)
    d = math.floor(hi)
    frac = (hi - d) + lo  # hi − d is exact
    if frac < 0.0:
        d -= 1.0
        frac += 1.0
    elif frac >= 1.0:
        d += 1.0
        frac -= 1.0
    if abs(frac - 0.5) < 1e-9:
        return -1
    m = int(d) + (1 if frac > 0.5 else 0)
    if m >= 1000000000:  # 999999999.5 and up: 1e9, one more decimal exponent
        m //= 10
        e += 1
    # the nine digits two at a time (a table of "00" … "99": half the divisions) into scratch space
    # past the field, trailing zeros dropped, then copied where %g's layout puts them
    z = k + _SCRATCH
    for i in range(4):
        r = m % 100
        m //= 100
        out[z + 7 - 2 * i], out[z + 8 - 2 * i] = _PAIRS[2 * r], _PAIRS[2 * r + 1]
    out[z] = 48 + m
    n = 9
    while n > 1 and out[z + n - 1] == 48:
        n -= 1
    if -4 <= e < 9:
        if e < 0:
            out[k], out[k + 1] = 48, 46  # '0.' and the zeros after the point
            for i in range(-e - 1):
                out[k + 2 + i] = 48
            k += 1 - e
            for i in range(n):
                out[k + i] = out[z + i]
            return k + n
        for i in range(min(n, e + 1)):
            out[k + i] = out[z + i]
        for i in range(n, e + 1):  # the integer part's trailing zeros
            out[k + i] = 48
        if n <= e + 1:
            return k + e + 1
        out[k + e + 1] = 46  # '.'
        for i in range(e + 1, n):
            out[k + 1 + i] = out[z + i]
        return k + n + 1
    out[k] = out[z]
    if n > 1:
        out[k + 1] = 46
        for i in range(1, n):
            out[k + 1 + i] = out[z + i]
        k += n + 1
    else:
        k += 1
    out[k] = 101  # 'e'
    out[k + 1] = 45 if e < 0 else 43
    k += 2
    ee = -e if e < 0 else e
    if ee >= 100:
        out[k] = 48 + ee // 100
        k += 1
    out[k], out[k + 1] = 48 + (ee // 10) % 10, 48 + ee % 10
    return k + 2


def _field(s: str) -> str:
    """A CSV field as pandas writes it: quoted only if it holds a comma, a quote or a line break."""
    if any(c in s for c in ',"\n\r'):
        return '"' + s.replace('"', '""') + '"'
    return s


def read_timeseries(path: Path | IO[bytes], columns: Sequence[str] | None = None) -> pd.DataFrame:
    """timeseries.csv as a DataFrame; a last line cut short (a writer killed mid-write) is dropped.

    columns: only these (those the file has): a summary reads ~10 of a series' ~160 columns, so a run
    of an hour takes ~100 MB to summarize instead of several GB. A file is parsed as it is read, never
    held whole in memory."""
    usecols = None if columns is None else set(columns).__contains__
    if hasattr(path, "read"):
        return _parse(path.read(), usecols)
    with open(path, "rb") as fh:
        end = _whole_lines(fh)
        if end == 0:
            return _parse(b"", usecols)
        fh.seek(0)
        return pd.read_csv(io.BufferedReader(_Upto(fh, end), 1 << 20), usecols=usecols)


def _whole_lines(fh: IO[bytes]) -> int:
    """The length of the file's whole lines: up to and with its last newline."""
    end = fh.seek(0, os.SEEK_END)
    while end > 0:
        start = max(0, end - (1 << 20))
        fh.seek(start)
        chunk = fh.read(end - start)
        if (i := chunk.rfind(b"\n")) >= 0:
            return start + i + 1
        end = start
    return 0


class _Upto(io.RawIOBase):
    """The first `left` bytes of a file, read as they are asked for."""

    def __init__(self, fh: IO[bytes], left: int) -> None:
        self.fh, self.left = fh, left

    def readable(self) -> bool:
        return True

    def readinto(self, b: Any) -> int:
        if self.left <= 0:
            return 0
        n = self.fh.readinto(memoryview(b)[: self.left])  # type: ignore[attr-defined]
        self.left -= n or 0
        return n or 0


def _parse(data: bytes, usecols: Callable[[str], bool] | None) -> pd.DataFrame:
    if data and not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
    return pd.read_csv(io.BytesIO(data), usecols=usecols)
