"""The few error types hwbc raises; the CLI turns them into exit codes."""

import re
from typing import Any

# What a terminal would act on: C0 controls but tab and newline, DEL, C1 controls (CSI \x9b, OSC \x9d),
# and the bidirectional overrides that reorder what a line shows.
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def printable(text: str) -> str:
    """text as hwbc prints it to a terminal: every control character but newline and tab written as
    its escape \\u001b. Results files (claim text, reasons, names in run.json) may come from anyone; an
    ESC sequence in them would clear the screen or set the window title. Valid inside JSON strings too
    (where such characters only occur), so JSON output stays JSON."""
    return _CONTROL.sub(lambda m: f"\\u{ord(m.group()):04x}", text)


def a_type(x: Any) -> str:
    """A value's type in a message, never its text (it may be anything): 'an int', 'a str'."""
    name = type(x).__name__
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"


class HwbcError(Exception):
    """Base class of every error hwbc reports to a user.

    Several problems at once (a scenario file with three bad fields) are its arguments, one
    message each: `problems` lists them and str() is them joined, one per line."""

    @property
    def problems(self) -> tuple[str, ...]:
        return tuple(str(a) for a in self.args)

    def __str__(self) -> str:
        return "\n".join(self.problems)


class ModelError(HwbcError):
    """A robot folder, robot file or frame name is missing or inconsistent."""


class ScenarioError(HwbcError):
    """A scenario file is malformed; each of its problems names file, line and field path."""


class QPError(HwbcError):
    """The wrench-distribution QP failed even with soft constraints."""


class SimulationError(HwbcError):
    """The plant was asked to do something it must refuse (e.g. apply a non-finite torque)."""


def interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt (Ctrl-C, or SIGTERM as the CLI raises it) behind exc, if any.

    A signal that arrives while a compiled kernel (kernels.py) runs does not surface as itself:
    CPython wraps it as SystemError("... returned a result with an exception set") with the
    KeyboardInterrupt as its cause. Whoever handles KeyboardInterrupt must look through that."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return e
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return None


def stop_signals() -> tuple[int, ...]:
    """The signals that stop hwbc like Ctrl-C: SIGINT, SIGTERM and SIGHUP (the terminal closed)."""
    import signal

    return (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupts:
    """The signal handler of the `hwbc` command (hwbc_cli/__main__.py) for SIGINT, SIGTERM and SIGHUP
    (the terminal closed): the first raises KeyboardInterrupt(signal name), so every phase (start-up,
    kernel compile, runs, summaries) stops the same way and exits 1; later ones only say that the
    files are being closed, so a second Ctrl-C cannot kill the clean-up half-way."""

    def __init__(self) -> None:
        self.received: list[str] = []

    @classmethod
    def installed(cls) -> "Interrupts":
        """The handler of this process's stop signals, installed now if another one is in place."""
        import signal

        handler = signal.getsignal(signal.SIGINT)
        if isinstance(handler, cls):
            return handler
        handler = cls()
        for sig in stop_signals():
            signal.signal(sig, handler)
        return handler

    def __call__(self, signum: int, frame: Any) -> None:
        import os
        import signal
        import sys
        import threading

        name = signal.Signals(signum).name
        if (
            not self.received
            and frame is not None
            and frame.f_code.co_filename.startswith("<frozen importlib")
        ):
            # Raised here, KeyboardInterrupt would land in the import machinery's weakref callback,
            # where Python prints it as "Exception ignored" and drops it: the same signal again in
            # 10 ms, by then outside the import (seen once in CI, in the summary phase's lazy imports).
            threading.Timer(0.01, os.kill, (os.getpid(), signum)).start()
            return
        self.received.append(name)
        if len(self.received) == 1:
            raise KeyboardInterrupt(name)
        sys.stderr.write(f"note: {name} again: already stopping, closing the files (SIGKILL forces it)\n")
