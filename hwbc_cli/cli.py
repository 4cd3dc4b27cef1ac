"""hwbc command line. The only place that prints and turns errors into exit codes.

Exit codes: 0 all runs ok; 1 a run fell or failed; 2 bad input (nothing written).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from .errors import HwbcError

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)
console = Console()
err_console = Console(stderr=True)


def _bad_input(exc: Exception, debug: bool) -> typer.Exit:
    if debug:
        err_console.print_exception()
    err_console.print(f"[bold red]error:[/] {exc}", markup=True, highlight=False)
    return typer.Exit(code=2)


@app.command("list")
def list_robots(
    robots: Annotated[Path | None, typer.Option(help="robots folder (default: robots/ of hwbc)")] = None,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """List the robots with their actuated joints, mass and height."""
    from .robot import available_robots, load_robot, robots_dir, straight_height

    root = robots or robots_dir()
    names = available_robots(root)
    if not names:
        raise _bad_input(HwbcError(f"no robots in {root} (a robot is a folder with robot.yaml)"), debug)
    table = Table(title=f"robots in {root}")
    for col in ("robot", "actuated joints", "mass [kg]", "standing height [m]", "joints"):
        table.add_column(col)
    for name in names:
        try:
            robot = load_robot(name, root)
        except HwbcError as exc:
            raise _bad_input(exc, debug) from None
        top = straight_height(robot)
        table.add_row(name, str(robot.n), f"{robot.mass:.2f}", f"{top:.3f}", ", ".join(robot.joint_names))
    console.print(table)


def main() -> None:
    try:
        app()
    except HwbcError as exc:  # last resort: library errors are bad input unless handled above
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False)
        raise SystemExit(2) from None
