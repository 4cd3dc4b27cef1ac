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


@app.callback()
def _root() -> None:
    """hwbc: reproduce Henze, Dietrich & Ott (RA-L 2016) in MuJoCo."""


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


def _load(paths: list[Path], debug: bool):  # type: ignore[no-untyped-def]
    from .robot import robots_dir
    from .scenario import load_scenarios

    try:
        return load_scenarios(paths, robots_dir())
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None


@app.command()
def validate(
    scenarios: Annotated[list[Path], typer.Argument(help="scenario files or folders")],
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Check scenario files against the schema without running them."""
    for s in _load(scenarios, debug):
        console.print(f"{s.path}: ok ({s.name}, {s.robot}, {', '.join(s.variants)}, {s.duration:g} s)")


@app.command()
def run(
    scenarios: Annotated[list[Path], typer.Argument(help="scenario files or folders (a folder is a batch)")],
    variant: Annotated[list[str] | None, typer.Option(help="run only this variant (repeatable)")] = None,
    robot: Annotated[str | None, typer.Option(help="robot to use instead of the scenario's")] = None,
    out: Annotated[Path, typer.Option(help="results folder")] = Path("results"),
    jobs: Annotated[int, typer.Option(min=1, help="runs in parallel processes")] = 1,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Run scenarios in MuJoCo; write time series, run.json, summary.csv and figures."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from .hierarchy import get_variant
    from .robot import available_robots
    from .runner import run_batch

    loaded = _load(scenarios, debug)
    try:
        for v in variant or []:
            get_variant(v)
        if robot is not None and robot not in available_robots():
            raise HwbcError(f"--robot: unknown robot '{robot}' (robots: {', '.join(available_robots())})")
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    pairs = [(s, v) for s in loaded for v in (variant or s.variants)]
    columns = (TextColumn("{task.description:<32}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
               TimeElapsedColumn())  # fmt: skip
    with Progress(*columns, console=err_console, transient=False) as bar:
        tasks = {f"{s.name}/{v}": bar.add_task(f"{s.name}/{v}", total=1.0) for s, v in pairs}
        records = run_batch(pairs, out, robot, jobs, lambda key, f: bar.update(tasks[key], completed=f))
    table = Table(title=f"results in {out}")
    for col in ("scenario", "variant", "status", "reason", "folder"):
        table.add_column(col)
    for r in records:
        color = "green" if r.status == "ok" else "red"
        table.add_row(r.scenario, r.variant, f"[{color}]{r.status}[/]", r.reason, str(r.folder))
    console.print(table)
    if any(r.status != "ok" for r in records):
        raise typer.Exit(code=1)


@app.command()
def compare(
    folder: Annotated[Path, typer.Argument(help="results folder")] = Path("results"),
    format: Annotated[str, typer.Option("--format", help="table | md | csv")] = "table",
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Scenario × variant table of the key metrics, with the paper's claims checked."""
    from .compare import compare as build
    from .compare import to_markdown

    if format not in ("table", "md", "csv"):
        raise _bad_input(HwbcError(f"--format: '{format}' is not one of table, md, csv"), debug)
    try:
        metrics, claims, _ = build(folder)
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    if format == "csv":
        typer.echo(metrics.to_csv(index=False), nl=False)
        typer.echo(claims.to_csv(index=False), nl=False)
    elif format == "md":
        typer.echo(
            "### Metrics\n\n" + to_markdown(metrics) + "\n\n### Paper claims\n\n" + to_markdown(claims)
        )
    else:
        for title, df in (("metrics", metrics), ("paper claims", claims)):
            table = Table(title=title)
            for col in df.columns:
                table.add_column(str(col), overflow="fold")
            for row in df.itertuples(index=False):
                table.add_row(*(str(x) for x in row))
            console.print(table)


def main() -> None:
    try:
        app()
    except HwbcError as exc:  # last resort: library errors are bad input unless handled above
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False)
        raise SystemExit(2) from None
