"""The `hwbc` command (and `python -m hwbc_cli`). The signal handlers come first, before the CLI's
imports: a Ctrl-C at any instant after start-up exits 1 like any interruption, never 130."""

from __future__ import annotations

import signal
import sys

from hwbc_cli.errors import Interrupts


def main() -> None:
    handler = Interrupts()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, handler)
    try:
        from hwbc_cli.cli import main as cli
    except KeyboardInterrupt:
        sys.stderr.write("Aborted!\n")
        raise SystemExit(1) from None
    cli()


if __name__ == "__main__":
    main()
