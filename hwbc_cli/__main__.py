"""The `hwbc` command (and `python -m hwbc_cli`). The signal handlers come first, before the CLI's
imports: a Ctrl-C at any instant after start-up exits 1 like any interruption, never 130."""

from __future__ import annotations

import os
import sys

from hwbc_cli.errors import Interrupts


def main() -> None:
    handler = Interrupts.installed()
    code: int | str | None = 0
    try:
        from hwbc_cli.cli import main as cli

        cli()
    except KeyboardInterrupt:  # during the CLI's own imports
        sys.stderr.write("Aborted!\n")
        code = 1
    except SystemExit as exc:
        code = exc.code
    if not handler.received:
        raise SystemExit(code)
    # Interrupted: exit with the code the CLI chose. CPython remembers a KeyboardInterrupt that passed
    # through code an extension ran with PyRun_* (pinocchio's import does) as "unhandled", even when
    # it was handled, and would end the process with SIGINT (status 130) at exit: leave directly.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code if isinstance(code, int) else 1)


if __name__ == "__main__":
    main()
