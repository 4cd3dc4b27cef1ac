"""hwbc command line. The only place that prints and turns errors into exit codes.

Exit codes: 0 all runs ok; 1 a run fell or failed; 2 bad input (nothing written).
"""

from __future__ import annotations

import contextlib
import json
import logging
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text
from rich.traceback import Traceback

from hwbc_cli.errors import HwbcError, Interrupts, interrupt_in, printable

if TYPE_CHECKING:  # the CLI imports the heavy modules only in the command that needs them
    from hwbc_cli.experiment.scenario import Scenario
    from hwbc_cli.results.store import RunRecord

app = typer.Typer(
    no_args_is_help=True,
    add_completion=True,  # --install-completion / --show-completion for bash, zsh, fish, PowerShell
    help="Reproduce Henze, Dietrich & Ott (RA-L 2016) in MuJoCo: run scenarios, compare the three variants.\n\n"
    "Exit codes: 0 all runs ok; 1 a run fell or failed; 2 bad input (nothing written).",
)
# Not a terminal (a log file, a pipe): no width to fit, so no table cell is ever cut short. rich
# honours NO_COLOR (https://no-color.org) and TERM=dumb itself.
console = Console() if sys.stdout.isatty() else Console(width=100_000)
err_console = Console(stderr=True)
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="PATH=VALUE",
        help="override a scenario field, VALUE in YAML (repeatable): --set controller.gains.K_c=[1000,1000,2000] "
        "--set duration=4 --set loads[0].mass=2.5",
    ),
]
JsonOption = Annotated[bool, typer.Option("--json", help="print JSON on stdout (keys: docs/cli.md)")]


def _handle_signals() -> None:
    """SIGINT, SIGTERM and SIGHUP (the terminal closed) stop a batch like Ctrl-C (errors.Interrupts):
    the runner records the running runs as interrupted, with the signal's name, and keeps their data.
    The `hwbc` command installs the handler first thing; this covers other ways in (CliRunner)."""
    Interrupts.installed()


def _print_version(value: bool) -> None:
    if value:
        from hwbc_cli import __version__
        from hwbc_cli.results.provenance import git_revision

        _echo(f"hwbc {__version__} (git {git_revision()})")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", is_eager=True, callback=_print_version, help="version and git revision"),
    ] = False,
) -> None:
    """hwbc: reproduce Henze, Dietrich & Ott (RA-L 2016) in MuJoCo."""


def _say(level: str, msg: str) -> None:
    """One unwrapped line on stderr; the message is shown literally (no rich markup in it)."""
    style = {"error": "bold red", "warning": "yellow"}.get(level, "bold")
    err_console.print(
        Text.assemble((f"{level}: ", style), printable(str(msg))), soft_wrap=True, highlight=False
    )


def _echo(text: str, nl: bool = True) -> None:
    """typer.echo with every control character but newline and tab escaped (`printable`)."""
    typer.echo(printable(text), nl=nl)


def _text(x: object, **kw: Any) -> Text:
    """A table cell: literal (no rich markup: "[m]" stays) and with control characters escaped."""
    return Text(printable(str(x)), **kw)


def _bad_input(exc: Exception, debug: bool) -> typer.Exit:
    """The message for bad input, one `error:` line per problem (a scenario file reports all of
    its problems); the traceback only with --debug; exit code 2."""
    if debug and exc.__traceback__ is not None:
        err_console.print(Traceback.from_exception(type(exc), exc, exc.__traceback__))
    for line in str(exc).splitlines() or [""]:
        _say("error", line)
    return typer.Exit(code=2)


class _StderrHandler(logging.Handler):
    """Library log records (warnings and errors; everything with --debug) as `level: message` lines."""

    def __init__(self, debug: bool) -> None:
        super().__init__(logging.DEBUG if debug else logging.WARNING)
        self.debug = debug

    def emit(self, record: logging.LogRecord) -> None:
        msg = record.getMessage()
        if self.debug and record.exc_info:
            msg += "\n" + logging.Formatter().formatException(record.exc_info)
        _say(record.levelname.lower(), msg)


def _logging(debug: bool) -> None:
    root = logging.getLogger("hwbc_cli")
    root.handlers = [_StderrHandler(debug)]
    root.setLevel(logging.DEBUG if debug else logging.WARNING)
    root.propagate = False


def _compile_kernels_once(robot: str) -> None:
    """On a machine whose numba cache is empty, compile the kernels here, with a note, instead of
    stalling every run's progress bar (and, with --jobs, compiling once per process).

    The compile runs in a child process of its own session (it fills numba's disk cache, which this
    process then loads): inside LLVM a Ctrl-C can be swallowed by a finaliser, so here it only
    stops the child, at once, and surfaces as the interruption it is."""
    import subprocess

    from hwbc_cli.control import kernels

    if kernels.cached() is not False:
        return
    _say("note", "first run on this machine: compiling the controller's kernels (30-40 s, cached afterwards)")
    code = "import sys; from hwbc_cli.control.controller import compile_kernels; compile_kernels(sys.argv[1])"
    child = subprocess.Popen(
        [sys.executable, "-c", code, robot],
        start_new_session=True,  # a Ctrl-C at the terminal reaches this process only
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        _, err = child.communicate()
    except BaseException:
        child.kill()
        child.wait()
        raise
    if child.returncode != 0:  # a broken robot is reported by its runs, with their status
        logging.getLogger("hwbc_cli").debug("kernel compile failed: %s", err.decode(errors="replace"))


def _interrupted_before() -> str:
    """A signal this process received that a library swallowed (errors.Interrupts), or ''."""
    received = Interrupts.installed().received
    return received[0] if received else ""


@app.command("list")
def list_robots(
    robots: Annotated[Path | None, typer.Option(help="robots folder (default: robots/ of hwbc)")] = None,
    frames: Annotated[
        bool, typer.Option("--frames", help="the frames a scenario can name, per robot (references, loads)")
    ] = False,
    json_out: JsonOption = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """List the robots with their actuated joints, mass and height (--frames: what a scenario's
    references and loads can name)."""
    _logging(debug)
    from hwbc_cli.control.params import for_robot
    from hwbc_cli.model.robot import load_robot, robots_dir, straight_height
    from hwbc_cli.model.spec import robot_folders

    root = robots or robots_dir()
    names = robot_folders(root)  # every folder, so that one without robot.yaml is reported, not skipped
    if not names:
        raise _bad_input(HwbcError(f"no robots in {root} (a robot is a folder with robot.yaml)"), debug)
    rows: list[dict[str, Any]] = []
    for name in names:
        try:
            robot = load_robot(name, root)
            for_robot(robot.spec)  # the robot's gains are checked where they are defined
        except HwbcError as exc:
            raise _bad_input(exc, debug) from None
        if frames:
            rows += _frames_of(robot)
            continue
        rows.append({"robot": name, "actuated_joints": robot.n, "mass_kg": round(robot.mass, 4),
                     "height_m": round(straight_height(robot), 4), "joints": list(robot.joint_names)})  # fmt: skip
    if json_out:
        _echo(json.dumps(rows, indent=2))
        return
    title = f"frames a scenario can name, robots in {root}" if frames else f"robots in {root}"
    heads = ("robot", "name", "kind", "MJCF", "a scenario can use it in") if frames else (
        "robot", "actuated joints", "mass [kg]", "height, joints straight [m]", "joints")  # fmt: skip
    table = Table(title=title)
    for col in heads:
        table.add_column(_text(col))  # Text: "[kg]" is not rich markup
    for row in rows:
        if frames:
            table.add_row(row["robot"], row["name"], row["kind"], row["mjcf"], row["use"])
        else:
            table.add_row(row["robot"], str(row["actuated_joints"]), f"{row['mass_kg']:.2f}",
                          f"{row['height_m']:.3f}", ", ".join(row["joints"]))  # fmt: skip
    console.print(table)


def _frames_of(robot: Any) -> list[dict[str, str]]:
    """What a scenario can name on this robot: `com` and the roles (references: and the evaluated
    quantities), the contacts, then every site and body of the robot file (loads' frame)."""
    spec = robot.spec
    rows = [{"robot": spec.name, "name": "com", "kind": "com", "mjcf": "(whole body)",
             "use": "references.com, com_pos_err, com_rot_err"}]  # fmt: skip
    for role, site in spec.frames.items():
        uses = f"references.{role}, loads[].frame, {role}_pos_err, {role}_rot_err"
        rows.append({"robot": spec.name, "name": role, "kind": "role", "mjcf": f"site {site}", "use": uses})
    for c in spec.contacts:
        rows.append({"robot": spec.name, "name": c.name, "kind": "contact", "mjcf": f"site {c.frame}",
                     "use": "loads[].frame"})  # fmt: skip
    names = spec.mjcf_names
    for kind in ("site", "body"):
        for n in names[kind]:
            rows.append({"robot": spec.name, "name": n, "kind": kind, "mjcf": kind, "use": "loads[].frame"})
    return rows


def _load(
    paths: list[Path],
    debug: bool,
    robot: str | None = None,
    overrides: list[str] | None = None,
    json_problems: bool = False,
) -> list[Scenario]:
    """The scenarios with the --set overrides, and each distinct robot of theirs loaded once (engines
    included), so that a broken robot is bad input here rather than a failed run later.
    json_problems: the problems also as JSON on stdout ({"ok": false, "problems": [...]})."""
    from hwbc_cli.api import load_all
    from hwbc_cli.model.robot import load_robot, robots_dir

    try:
        loaded = load_all(paths, set=overrides or [], robot=robot)
        for name in dict.fromkeys(s.robot for s in loaded):
            load_robot(name, robots_dir())
    except HwbcError as exc:
        if json_problems:
            _echo(json.dumps({"ok": False, "scenarios": [], "problems": list(exc.problems)}, indent=2))
        raise _bad_input(exc, debug) from None
    return loaded


@app.command()
def validate(
    scenarios: Annotated[list[Path], typer.Argument(help="scenario files or folders")],
    robot: Annotated[
        str | None, typer.Option(help="robot to check them with instead of the scenario's")
    ] = None,
    overrides: SetOption = None,
    print_: Annotated[
        bool,
        typer.Option("--print", help="print the resolved scenarios as YAML (a valid scenario file each)"),
    ] = False,
    json_out: JsonOption = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Check scenario files (and their robots) without running them. Exit 2 lists every problem."""
    import yaml

    from hwbc_cli.results.store import scenario_hash

    _logging(debug)
    loaded = _load(scenarios, debug, robot, overrides, json_problems=json_out)
    if print_:
        docs = [yaml.safe_dump(s.to_dict(), sort_keys=False, allow_unicode=True) for s in loaded]
        _echo("---\n".join(docs), nl=False)
    elif json_out:
        rows = [{"file": str(s.path), "ok": True, "name": s.name, "robot": s.robot, "variants": list(s.variants),
                 "duration": s.duration, "overrides": list(s.overrides), "scenario_hash": scenario_hash(s)}
                for s in loaded]  # fmt: skip
        _echo(json.dumps({"ok": True, "scenarios": rows, "problems": []}, indent=2))
    else:
        for s in loaded:
            sets = f", {len(s.overrides)} override{'s' * (len(s.overrides) != 1)}" if s.overrides else ""
            console.print(
                f"{s.path}: ok ({s.name}, {s.robot}, {', '.join(s.variants)}, {s.duration:g} s{sets})",
                highlight=False,
            )


@app.command()
def run(
    scenarios: Annotated[list[Path], typer.Argument(help="scenario files or folders (a folder is a batch)")],
    variant: Annotated[list[str] | None, typer.Option(help="run only this variant (repeatable)")] = None,
    robot: Annotated[str | None, typer.Option(help="robot to use instead of the scenario's")] = None,
    overrides: SetOption = None,
    out_arg: Annotated[
        str | None,
        typer.Option(
            "--out",
            help="results folder (default: a new runs/<date-time>/; make reproduce-figures: results/)",
        ),
    ] = None,
    jobs: Annotated[int, typer.Option(min=1, help="runs in parallel processes")] = 1,
    json_out: JsonOption = False,
    quiet: Annotated[
        bool,
        typer.Option(
            "--quiet", "-q", help="no progress bars and no results table (warnings and errors only)"
        ),
    ] = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Run scenarios in MuJoCo; write time series, run.json, summary.csv and figures.

    Writes to a new folder runs/<date-time>/ unless --out names one, and says where it wrote."""
    from hwbc_cli.api import check_variants, fresh_folder
    from hwbc_cli.api import run as run_all
    from hwbc_cli.results.confine import LinkRefused
    from hwbc_cli.results.lock import check_usable, folder_lock
    from hwbc_cli.results.store import ResultsStore
    from hwbc_cli.run.base import BatchInterrupted, SummariesFailed

    _logging(debug)
    _handle_signals()
    if out_arg is not None and not out_arg.strip():
        raise _bad_input(HwbcError("--out: an empty folder name (give a folder, e.g. --out results)"), debug)
    out = Path(out_arg) if out_arg is not None else fresh_folder()
    loaded = _load(scenarios, debug, robot, overrides)
    variant = list(dict.fromkeys(variant or []))  # a variant given twice runs once
    pairs = [(s, v) for s in loaded for v in (variant or s.variants)]
    try:  # every check before anything is written: bad input leaves no folder behind
        check_variants(loaded, variant)
        check_usable(out)
        for s, v in pairs:  # a link planted in the folder (results/confine.py)
            ResultsStore(out).check_run_dir(s.name, v)
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    _compile_kernels_once(pairs[0][0].robot)
    if why := _interrupted_before():  # a Ctrl-C that a library swallowed is still one
        raise KeyboardInterrupt(why)
    interrupted, summaries_failed = "", False
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(folder_lock(out))  # one writer per folder (creates it)
        except HwbcError as exc:
            raise _bad_input(exc, debug) from None
        try:
            with _progress_bar(pairs, quiet) as update:
                records = run_all(
                    loaded, variants=variant or None, out=out, jobs=jobs, progress=update
                ).records()
        except BatchInterrupted as exc:
            records, interrupted = exc.records, str(exc)
        except LinkRefused as exc:  # a link planted in the folder: refused before any run started
            raise _bad_input(exc, debug) from None
        except SummariesFailed as exc:  # each problem was logged as one line; the runs are on disk
            records, summaries_failed = exc.records, True
        except OSError as exc:  # the results folder went away or filled up between two runs
            _say("error", f"--out {out}: {exc.filename or out}: {exc.strerror}")
            raise typer.Exit(code=1) from None
        if json_out:
            _echo(json.dumps(_results_json(records, out, len(pairs), interrupted), indent=2))
        elif not quiet:
            _results_table(records, out)
        _stale_notes(loaded, records, out)
    if not quiet:
        _say("note", f"results in {out}/ (`hwbc compare {out}`)")
    if interrupted:
        _say("warning", f"interrupted ({interrupted}) while writing the summaries: rerun to rebuild them")
    if len(records) < len(pairs):
        _say("warning", f"interrupted: {len(pairs) - len(records)} of {len(pairs)} runs were not started")
    failed = (
        interrupted or summaries_failed or _interrupted_before() or any(r.status != "ok" for r in records)
    )
    if failed or len(records) < len(pairs):
        raise typer.Exit(code=1)


def _results_json(records: list[RunRecord], out: Path, planned: int, interrupted: str) -> dict[str, Any]:
    """`hwbc run --json`: the results table, and what did not run."""
    runs = [{"scenario": r.scenario, "variant": r.variant, "status": r.status, "reason": r.reason,
             "joint_limits": list(r.joint_limits), "folder": str(r.folder)} for r in records]  # fmt: skip
    return {"folder": str(out), "ok": all(r.status == "ok" for r in records) and len(records) == planned
            and not interrupted, "runs": runs, "not_started": planned - len(records),
            "interrupted": interrupted or None}  # fmt: skip


@contextlib.contextmanager
def _progress_bar(
    pairs: list[tuple[Scenario, str]], quiet: bool = False
) -> Iterator[Callable[[str, float], None]]:
    """A bar per run on stderr, with the time left; yields update(run key, fraction)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    if quiet:
        yield lambda key, f: None
        return
    columns = (TextColumn("{task.description:<32}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
               TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn())  # fmt: skip
    with Progress(*columns, console=err_console, transient=False) as bar:
        tasks = {f"{s.name}/{v}": bar.add_task(f"{s.name}/{v}", total=1.0) for s, v in pairs}
        yield lambda key, f: bar.update(tasks[key], completed=f)


def _results_table(records: list[RunRecord], out: Path) -> None:
    table = Table(title=f"results in {out}")
    for col in ("scenario", "variant", "status", "reason", "joint limits", "folder"):
        table.add_column(col)
    for r in records:
        color = "red" if r.status != "ok" else "yellow" if r.joint_limits else "green"
        limits = Text("+".join(r.joint_limits), style="yellow")
        table.add_row(
            r.scenario, r.variant, Text(r.status, style=color), _text(r.reason), limits, str(r.folder)
        )
    console.print(table)


def _stale_notes(loaded: list[Scenario], records: list[RunRecord], out: Path) -> None:
    """Say which variant results in each summary.csv did not come from this invocation (folders of
    another configuration are left out, with a warning, by finish_scenario): a rerun never mixes
    old and new results silently."""
    from hwbc_cli.results.provenance import git_revision
    from hwbc_cli.results.store import ResultsStore

    ran = {(r.scenario, r.variant) for r in records}
    rev = None
    store = ResultsStore(out)
    for s in loaded:
        included, _ = store.sources(s)
        for v, info in included.items():
            if (s.name, v) in ran:
                continue
            rev = rev or git_revision()
            other = info.get("git_revision")
            what = f"git {other}" + (" — another code revision than now" if other != rev else "")
            _say(
                "warning",
                f"{out / s.name / 'summary.csv'} includes {v} from an earlier run "
                f"({info.get('started', '?')}, status {info.get('status', '?')}, {what})",
            )


@app.command("new-scenario")
def new_scenario(
    name: Annotated[
        str, typer.Argument(help="the scenario's name (results/<name>/; letters, digits, _ or -)")
    ],
    template: Annotated[
        str, typer.Option("--from", help="a scenario of scenarios/ (com_step, hand_loads, ...) or a file")
    ] = "com_step",
    out: Annotated[Path | None, typer.Option("--out", help="file to write (default: ./NAME.yaml)")] = None,
    force: Annotated[bool, typer.Option(help="overwrite an existing file")] = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Write a commented scenario file to start from: a copy of a paper scenario with the schema
    (every key, its range and default) on top and the paper's claims commented out."""
    from hwbc_cli.api import new_scenario_text
    from hwbc_cli.experiment.scenario import load_scenario
    from hwbc_cli.results.store import write_atomic

    _logging(debug)
    target = out or Path(f"{name}.yaml")
    try:
        text = new_scenario_text(name, template)
        if target.exists() and not force:
            raise HwbcError(f"{target}: exists (--force to overwrite it, or --out another file)")
        if target.parent != Path() and not target.parent.is_dir():
            raise HwbcError(f"{target.parent}: no such folder")
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    write_atomic(target, text)
    s = load_scenario(target)  # what it wrote is a valid scenario (new_scenario_text checked it too)
    console.print(
        f"wrote {target} ({s.name}, from {template}): `hwbc validate {target}`, `hwbc run {target}`"
    )


@app.command()
def compare(
    folders: Annotated[
        list[Path] | None,
        typer.Argument(
            help="a results folder (default: results), or two, OLD NEW: a before/after", show_default=False
        ),
    ] = None,
    format: Annotated[
        str | None,
        typer.Option(
            "--format",
            help="table | md | csv | json (default: table); csv is one tidy table (columns below)",
            show_default=False,
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="the same as --format json")] = False,
    check: Annotated[
        bool,
        typer.Option(
            "--check",
            help="exit 1 unless every claim is held (for CI pipelines); with OLD NEW: exit 1 if a value "
            "changed beyond the tolerance or a claim is newly not held",
        ),
    ] = False,
    tolerance: Annotated[
        float | None,
        typer.Option(help="OLD NEW: the relative change that counts, |new-old|/|old| (default 0.01)"),
    ] = None,
    floor: Annotated[
        float | None,
        typer.Option(help="OLD NEW: the absolute change (m or rad) below which none counts (default 1e-6)"),
    ] = None,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Scenario × variant table of the key metrics, with the paper's claims checked; with two
    folders, OLD NEW side by side (docs/compare.md).

    With --check the exit code is the verdict: 0 if every claim is held, 1 if one is NOT held,
    invalid (a run fell, failed, was interrupted or touched a joint limit) or not run. With OLD NEW
    it gates on the changes: 1 if a value changed by more than both --tolerance (relative) and
    --floor (absolute), a run's status or joint limits changed, a row is in one folder only, or a
    claim held in OLD is not held in NEW. A damaged folder is exit 2.

    --format csv, one folder: one row per scenario × variant × quantity × statistic, then one per
    claim: kind (metric | claim), scenario, robot, variant, quantity, unit, statistic, value (full
    precision; a claim's ratio), status, joint_limits, claim, subject, others, low, high, verdict,
    why. Two folders: kind (scenario | metric | claim), scenario, variant, quantity, unit,
    statistic, old, new, change, rel_change, flagged, present, status_old, status_new,
    joint_limits_old, joint_limits_new, claim, verdict_old, verdict_new, note. --json: the same rows
    as objects, {folder, metrics, claims} or {old, new, tolerance, flagged, scenarios, metrics,
    claims}; NaN as null."""
    import math

    from hwbc_cli.results import compare as cmp

    _logging(debug)
    paths = folders or [Path("results")]
    fmt = format or ("json" if json_out else "table")
    sweep_files = ("sweep.json", "sweep.parquet")  # either: a sweep folder (hwbc sweep), even a damaged one
    if len(paths) == 1 and any((paths[0] / f).exists() or (paths[0] / f).is_symlink() for f in sweep_files):
        return _sweep_report(paths[0], fmt, check, debug)
    wrong = []
    if len(paths) > 2:
        wrong.append(f"compare takes one results folder or two (OLD NEW), not {len(paths)}")
    if fmt not in ("table", "md", "csv", "json"):
        wrong.append(f"--format: '{fmt}' is not one of table, md, csv, json")
    elif json_out and fmt != "json":
        wrong.append(f"--json and --format {fmt}: give one of them")
    for name, x in (("--tolerance", tolerance), ("--floor", floor)):
        if x is not None and len(paths) != 2:
            wrong.append(f"{name}: applies to a before/after of two folders (OLD NEW)")
        elif x is not None and not (math.isfinite(x) and x >= 0):
            wrong.append(f"{name}: {x:g} must be a finite number >= 0")
    if wrong:
        raise _bad_input(HwbcError(*wrong), debug)
    loaded: list[cmp.Results] = []
    problems: list[str] = []
    for folder in paths:
        try:
            if not folder.is_dir():
                raise HwbcError(f"{folder}: no such folder (run `hwbc run --out {folder}` first)")
            loaded.append(cmp.read_results(folder))
        except HwbcError as exc:
            problems += exc.problems
        except (OSError, ValueError, KeyError) as exc:  # a damaged summary.csv or run.json
            problems.append(f"{folder}: cannot read the results: {type(exc).__name__}: {exc}")
    if problems:
        raise _bad_input(HwbcError(*problems), debug)

    def show(tables: list[tuple[str, Any]]) -> None:
        for title, df in tables:
            table = Table(title=title)
            for col in df.columns:
                table.add_column(_text(col), overflow="fold")
            for row in df.itertuples(index=False):
                table.add_row(*(_text(x) for x in row))  # Text: "[m]" is not rich markup
            console.print(table)

    if len(loaded) == 2:
        default = cmp.Tolerance()
        tol = cmp.Tolerance(
            default.relative if tolerance is None else tolerance, default.absolute if floor is None else floor
        )
        ba = cmp.before_after(loaded[0], loaded[1], tol)
        title = f"OLD {paths[0]}, NEW {paths[1]}; tolerance {tol.describe()}: {cmp.diff_summary(ba)}"
        scenarios, metrics, claims = cmp.diff_tables(ba)
        if fmt == "csv":
            _echo(cmp.diff_tidy(ba).to_csv(index=False), nl=False)
        elif fmt == "json":
            _echo(cmp.dumps(cmp.diff_json(ba)))
        elif fmt == "md":
            parts = [("Scenarios", scenarios), ("Metrics", metrics), ("Paper claims", claims)]
            _echo(f"{title}\n\n" + "\n\n".join(f"### {t}\n\n{cmp.to_markdown(df)}" for t, df in parts))
        else:
            _echo(title)
            show([("scenarios", scenarios), ("metrics", metrics), ("paper claims", claims)])
        if check and ba.flagged:
            for line in cmp.diff_problems(ba):
                _say("error", line)
            raise typer.Exit(code=1)
        return
    res = loaded[0]
    if fmt == "csv":
        _echo(cmp.tidy(res).to_csv(index=False), nl=False)
    elif fmt == "json":
        _echo(cmp.dumps(cmp.to_json(res)))
    else:
        metrics, claims = cmp.metrics_table(res.summary), cmp.claims_table(res.verdicts)
        if fmt == "md":
            _echo(
                "### Metrics\n\n"
                + cmp.to_markdown(metrics)
                + "\n\n### Paper claims\n\n"
                + cmp.to_markdown(claims)
            )
        else:
            show([("metrics", metrics), ("paper claims", claims)])
    failing = [vd for vd in res.verdicts if vd.label != "held"]
    if check and failing:
        for vd in failing:
            _say("error", f"{vd.scenario}: {vd.claim.text}: {vd.label} (ratio {vd.ratio:.3g})")
        raise typer.Exit(code=1)
    if check and not res.verdicts:
        _say("error", f"{res.folder}: no claim to check (the scenarios state none)")
        raise typer.Exit(code=1)


# --- hwbc sweep (issue 18): many variations of a scenario on dask; the work is in hwbc_cli/sweep/ ---


@app.command()
def sweep(
    sweep_file: Annotated[
        Path, typer.Argument(help="a sweep file (sweeps/*.yaml; schema: hwbc_cli/sweep/spec.py)")
    ],
    out_arg: Annotated[
        str | None,
        typer.Option("--out", help="the sweep folder (default: runs/sweeps/<name>/; rerun it to resume)"),
    ] = None,
    workers: Annotated[
        int | None, typer.Option(min=1, help="local worker processes (default: the cores)")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="an existing dask cluster, tls://HOST:PORT (with --tls-*) or tcp://HOST:PORT on a "
            "trusted network only (README: multi-machine sweeps); then --workers is theirs"
        ),
    ] = None,
    tls_ca_file: Annotated[
        Path | None, typer.Option("--tls-ca-file", help="tls:// scheduler: the CA certificate(s) (PEM)")
    ] = None,
    tls_cert: Annotated[
        Path | None, typer.Option("--tls-cert", help="tls:// scheduler: this client's certificate (PEM)")
    ] = None,
    tls_key: Annotated[
        Path | None, typer.Option("--tls-key", help="tls:// scheduler: this client's private key (PEM)")
    ] = None,
    dashboard: Annotated[
        bool,
        typer.Option("--dashboard", help="the local cluster's dask dashboard, on 127.0.0.1 (default: none)"),
    ] = False,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="resolve and list the points; run nothing")
    ] = False,
    json_out: JsonOption = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="no progress bar and no claims table")] = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Run a sweep: base scenarios × robots × axis values (grid, random or bisect) on a dask cluster;
    write DIR/sweep.parquet, the per-point records, claims.csv, report.md and figures.

    Every point is resolved first (a bad axis path or value: exit 2, nothing written); workers must
    run the same git revision and packages (else exit 2); finished points are skipped, so a rerun
    resumes. Exit 0: every point has a record (a fallen run is data); 1: interrupted or runs lost to
    the cluster (rerun to complete them); 2: bad input, or a cluster that cannot be used."""
    from hwbc_cli.model.robot import load_robot, robots_dir
    from hwbc_cli.results.lock import check_usable
    from hwbc_cli.sweep.cluster import WorkerMismatch, scheduler_address, security
    from hwbc_cli.sweep.runner import SweepInterrupted, plan, run_sweep
    from hwbc_cli.sweep.spec import describe, load_sweep

    _logging(debug)
    _handle_signals()
    try:
        if scheduler is not None:
            scheduler = scheduler_address(scheduler)
            if dashboard:
                raise HwbcError("--dashboard: only for the local cluster (an external scheduler has its own)")
        sec = security(scheduler, tls_ca_file, tls_cert, tls_key)
        spec = load_sweep(sweep_file)
        points = plan(spec)
        for name in dict.fromkeys(p.robot for p in points):
            load_robot(name, robots_dir())
        out = Path(out_arg) if out_arg else Path("runs") / "sweeps" / spec.name
        check_usable(out)
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    if dry_run:
        _echo(describe(spec, points))
        for p in points:
            _echo(f"  {p.point_id}  {p.base} ({p.robot})  {json.dumps(p.values)}")
        return
    if not quiet:
        _say("note", describe(spec, points))
    _compile_kernels_once(points[0].robot)  # fills numba's cache before the local workers start
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = (TextColumn(f"{spec.name[:24]:<24}"), BarColumn(), TextColumn("{task.completed:>4.0f}/{task.total:<4.0f}"),
               TextColumn("failed {task.fields[failed]} fell {task.fields[fell]} workers {task.fields[workers]}"),
               TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn())  # fmt: skip
    interrupted, shown = "", list[str]()  # shown: the dashboard address, once printed
    with Progress(*columns, console=err_console, disable=quiet or json_out) as bar:
        task = bar.add_task(spec.name, total=len(points), failed=0, fell=0, workers=0)

        def update(c: Any) -> None:
            bar.update(task, total=c.total, completed=c.done, failed=c.failed + c.lost, fell=c.fell,
                       workers=c.workers)  # fmt: skip
            if c.dashboard and not shown:
                shown.append(c.dashboard)
                _say("note", f"dashboard: {c.dashboard} (this machine only; anyone on it can read it)")

        try:
            result = run_sweep(spec, out, workers=workers, scheduler=scheduler, security=sec, dashboard=dashboard,
                               notify=update, planned=points)  # fmt: skip
        except (WorkerMismatch, HwbcError) as exc:
            raise _bad_input(exc, debug) from None
        except SweepInterrupted as exc:
            result, interrupted = exc.result, str(exc)
    c = result.counts
    if json_out:
        _echo(json.dumps({"folder": str(out), "parquet": str(out / "sweep.parquet"), "runs": c.total,
                               "done": c.done, "skipped": c.skipped, "failed": c.failed, "fell": c.fell,
                               "lost": result.lost, "lost_to_cluster": c.lost, "other_code": c.other_code,
                               "interrupted": interrupted or None}, indent=2))  # fmt: skip
    else:
        lost = f", {c.lost} lost to the cluster" if c.lost else ""
        lost += f", {c.other_code} from workers of other code" if c.other_code else ""
        _say("note", f"{c.done} of {c.total} runs recorded ({c.skipped} found finished, {c.fell} fell, "
                     f"{c.failed} failed{lost}); {out / 'sweep.parquet'}, report: {out / 'report.md'}")  # fmt: skip
        if not quiet and not interrupted:
            _sweep_report(out, "table", False, debug)
    if interrupted or result.lost or c.done < c.total:
        why = f"interrupted ({interrupted}): " if interrupted else ""
        if c.lost:
            why += f"{c.lost} lost to the cluster (a worker or the scheduler went away): "
        if c.other_code:
            why += f"{c.other_code} ran on workers of other code (not recorded; rerun with workers of the same code): "
        _say(
            "warning", f"{why}{c.total - c.done} runs have no result: rerun the same command to complete them"
        )
        raise typer.Exit(code=1)


def _sweep_report(folder: Path, fmt: str, check: bool, debug: bool) -> None:
    """`hwbc compare SWEEP_DIR` (and the end of `hwbc sweep`): per claim, the fraction of points where
    it holds, the worst point and the boundary; rebuilds DIR/claims.csv, report.md and figures."""
    from hwbc_cli.sweep.report import load_report

    try:
        rep = load_report(folder)
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    if fmt == "json":
        _echo(json.dumps(rep, indent=2))
    elif fmt == "md":
        _echo((folder / "report.md").read_text(), nl=False)
    elif fmt == "csv":
        path = folder / "claims.csv"
        _echo(path.read_text() if path.is_file() else "", nl=False)
    else:
        table = Table(title=f"claims over the points of {folder}")
        for col in ("scenario", "robot", "claim", "bounds", "held", "worst point (ratio)", "boundary"):
            table.add_column(_text(col))
        for s in rep["claims"]:
            held = f"{s['held']}/{s['judged']}" + (f" ({s['invalid']} invalid)" if s["invalid"] else "")
            worst = ", ".join(
                f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in s["worst"].items()
            )
            table.add_row(_text(s["scenario"]), _text(s["robot"]), _text(s["text"]), f"{s['low']:g} – {s['high']:g}", held,
                          _text(f"{worst} ({s['worst_ratio']:.3g})"), _text("; ".join(s["boundary"][:3]) or "—"))  # fmt: skip
        console.print(table)
    if check and any(s["held"] < s["points"] for s in rep["claims"]):
        raise typer.Exit(code=1)


@app.command()
def bench(
    variant: Annotated[
        list[str] | None, typer.Option(help="benchmark only this variant (repeatable)")
    ] = None,
    robot: Annotated[
        list[str] | None, typer.Option(help="benchmark only this robot (repeatable; default: every robot)")
    ] = None,
    ticks: Annotated[int, typer.Option(min=100, help="ticks per phase (standing, after a CoM step)")] = 5000,
    backend: Annotated[str | None, typer.Option(help="QP backend (default: the controller's)")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Controller tick per part (median, p99) and the closed-loop real-time factor, per robot and
    variant, all advanced in lockstep (robots and variants compared under the same host phases)."""
    from hwbc_cli.control.params import QP_BACKENDS
    from hwbc_cli.control.variants import VARIANTS, get_variant
    from hwbc_cli.experiment.bench import format_table, run_bench
    from hwbc_cli.model.robot import load_robot

    _logging(debug)
    try:
        for v in variant or []:
            get_variant(v)
        if backend is not None and backend not in QP_BACKENDS:
            raise HwbcError(f"--backend: '{backend}' is not one of {', '.join(QP_BACKENDS)}")
        robots = [load_robot(r) for r in dict.fromkeys(robot or [])] or None
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    result = run_bench(
        variants=tuple(dict.fromkeys(variant)) if variant else VARIANTS,
        ticks=ticks,
        robots=robots,
        backend=backend,
    )
    _echo(json.dumps(result, indent=2) if json_out else format_table(result))


# --- hwbc render, contacts, view (issue 15): see the robot; the work is in hwbc_cli/render/ ---

if TYPE_CHECKING:
    from hwbc_cli.render.replay import Run


@contextlib.contextmanager
def _render_bar(description: str) -> Iterator[Callable[[float], None]]:
    """One bar on stderr for a render; yields update(fraction)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = (TextColumn("{task.description:<32}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
               TimeElapsedColumn(), TimeRemainingColumn())  # fmt: skip
    with Progress(*columns, console=err_console, transient=False) as bar:
        task = bar.add_task(description, total=1.0)
        yield lambda f: bar.update(task, completed=f)


def _runs_of(path: Path, debug: bool) -> list[Run]:
    """The runs `path` names (a run folder, or a scenario folder's variant folders), or bad input."""
    from hwbc_cli.render.replay import load_run, resolve

    try:
        return [load_run(p) for p in resolve(path)]
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None


@app.command()
def render(
    path: Annotated[
        Path, typer.Argument(help="a run folder (DIR/<scenario>/<variant>) or a scenario folder")
    ],
    out: Annotated[
        Path | None, typer.Option("--out", help="video file, .mp4 or .gif (default PATH/video.mp4)")
    ] = None,
    fps: Annotated[float, typer.Option(help="frames per second of the video")] = 30.0,
    size: Annotated[str, typer.Option(help="WIDTHxHEIGHT of each run's view, pixels (even)")] = "640x480",
    camera: Annotated[str, typer.Option(help="track (follows the CoM) | fixed")] = "track",
    speed: Annotated[float, typer.Option(help="simulated seconds per second of video")] = 1.0,
    contacts: Annotated[
        bool, typer.Option("--contacts/--no-contacts", help="also write each run's contacts.png")
    ] = True,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Replay runs from their time series as a video (MuJoCo offscreen, H.264 mp4 or GIF). A scenario
    folder shows its variants side by side, in the paper's legend order, on one clock."""
    _logging(debug)
    from hwbc_cli.render import gl

    gl.select_backend()  # before anything imports mujoco: EGL renders without a display
    try:
        gl.check_import()
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    from hwbc_cli.render import video
    from hwbc_cli.render.contacts import write_contacts
    from hwbc_cli.render.replay import robot_of

    try:
        settings = video.Settings(*video.parse_size(size), fps=fps, speed=speed, camera=camera)
        settings.check()
        runs = _runs_of(path, debug)
        target = out or path / "video.mp4"
        video.check_output(target)
        robots = {r.robot: robot_of(r) for r in runs}
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    try:
        with video.Video(runs, target, settings, robots) as job:  # the GL context starts here
            with _render_bar(f"{path.name} ({len(runs)} run{'s' if len(runs) > 1 else ''})") as update:
                info = job.write(update)
        console.print(
            f"{info.path}: {info.frames} frames, {info.width}x{info.height}, {info.duration:.2f} s simulated "
            f"at {fps:g} fps, speed {speed:g} (rendered in {info.wall_s:.1f} s, {info.ms_per_frame:.0f} ms per frame)"
        )
        if contacts:
            for run in runs:
                console.print(f"{write_contacts(run, robots[run.robot].contacts)}: contact view")
    except HwbcError as exc:  # no GL backend: nothing was written
        raise _bad_input(exc, debug) from None
    except OSError as exc:
        _say("error", f"{exc.filename or target}: {exc.strerror or exc}")
        raise typer.Exit(code=1) from None


@app.command("contacts")
def contacts_cmd(
    path: Annotated[Path, typer.Argument(help="a run folder, or a scenario folder (each of its runs)")],
    out: Annotated[
        Path | None, typer.Option("--out", help="PNG file (one run only; default RUN/contacts.png)")
    ] = None,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Per sole: measured and commanded centre of pressure in the sole rectangle, and the normal force."""
    _logging(debug)
    from hwbc_cli.render.contacts import write_contacts
    from hwbc_cli.render.replay import robot_of

    runs = _runs_of(path, debug)
    try:
        if out is not None and (len(runs) > 1 or out.suffix.lower() != ".png"):
            raise HwbcError(
                f"--out {out}: one .png file, for a run folder (a scenario folder has {len(runs)})"
            )
        for run in runs:
            console.print(f"{write_contacts(run, robot_of(run).contacts, out)}: contact view")
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    except OSError as exc:
        _say("error", f"{exc.filename or out}: {exc.strerror or exc}")
        raise typer.Exit(code=1) from None


@app.command()
def view(
    path: Annotated[Path, typer.Argument(help="a run folder (DIR/<scenario>/<variant>)")],
    speed: Annotated[float, typer.Option(help="simulated seconds per second")] = 1.0,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """Replay a run in MuJoCo's interactive viewer: space plays/pauses, arrows step, Home restarts."""
    _logging(debug)
    from hwbc_cli.render import gl

    if not gl.has_display():
        raise _bad_input(
            HwbcError("hwbc view needs a desktop (DISPLAY and WAYLAND_DISPLAY are unset): "
                      f"make a video instead, `hwbc render {path}`"), debug,
        )  # fmt: skip
    runs = _runs_of(path, debug)
    if len(runs) != 1:
        raise _bad_input(
            HwbcError(f"{path}: a scenario folder; view one of its runs, e.g. {runs[0].folder}"), debug
        )
    if not 0.01 <= speed <= 100:
        raise _bad_input(HwbcError(f"--speed: {speed:g} must be in 0.01 .. 100 (1: real time)"), debug)
    from hwbc_cli.render.view import view as replay_in_viewer

    replay_in_viewer(runs[0], speed)


@app.command("push-limit")
def push_limit(
    scenario: Annotated[
        Path | None,
        typer.Argument(
            help="the scenario file to push (its pushes and timing are replaced; default: the "
            "checkout's scenarios/push_recovery.yaml, from any folder)"
        ),
    ] = None,
    robot: Annotated[list[str] | None, typer.Option(help="robot (repeatable; default: the file's)")] = None,
    variant: Annotated[
        list[str] | None, typer.Option(help="variant (repeatable; default: the file's)")
    ] = None,
    direction: Annotated[
        list[str] | None, typer.Option(help="forward | backward | sideways (repeatable; default: all)")
    ] = None,
    out: Annotated[Path, typer.Option(help="folder for the runs and push_limit.json / .md")] = Path(
        "runs/push-limit"
    ),
    first: Annotated[float, typer.Option(help="first impulse tried [N·s]; doubled while it survives")] = 16.0,
    tol: Annotated[float, typer.Option(help="absolute tolerance [N·s]")] = 0.5,
    rel_tol: Annotated[float, typer.Option(help="relative tolerance (of the impulse survived)")] = 0.02,
    duration: Annotated[float, typer.Option(help="push duration [s], whole milliseconds")] = 0.1,
    jobs: Annotated[int, typer.Option(min=1, help="bisections in parallel processes")] = 1,
    keep_series: Annotated[bool, typer.Option(help="keep every run's timeseries.csv")] = False,
    debug: Annotated[bool, typer.Option(help="show tracebacks")] = False,
) -> None:
    """The largest push on the pelvis each variant survives, per direction: a bisection over the
    impulse (hwbc_cli/pushlimit.py; short runs: settle 1 s, push at 0.5 s, 3 s). Prints the table."""
    from hwbc_cli import pushlimit
    from hwbc_cli.api import SCENARIOS_DIR
    from hwbc_cli.control.variants import get_variant
    from hwbc_cli.experiment.scenario import load_scenario

    _logging(debug)
    scenario = scenario if scenario is not None else SCENARIOS_DIR / "push_recovery.yaml"
    try:
        pushlimit.check_options(first, tol, rel_tol)
        for v in variant or []:
            get_variant(v)
        for d in direction or []:
            if d not in pushlimit.DIRECTIONS:
                raise HwbcError(f"--direction: {d!r} is not one of {', '.join(pushlimit.DIRECTIONS)}")
        cells = []
        for r in dict.fromkeys(robot or [load_scenario(scenario).robot]):  # each checked with a push
            s = load_scenario(scenario, robot=r, overrides=pushlimit.overrides("forward", first, duration))
            for v in dict.fromkeys(variant or s.variants):
                for d in dict.fromkeys(direction or pushlimit.DIRECTIONS):
                    cell = pushlimit.Cell(str(scenario), r, v, d, first, tol, rel_tol, duration, keep_series)
                    cells.append(cell)
    except HwbcError as exc:
        raise _bad_input(exc, debug) from None
    records = pushlimit.push_limits(cells, out, jobs)
    _echo(pushlimit.table(records), nl=False)
    _say("note", f"wrote {out / 'push_limit.json'} and {out / 'push_limit.md'}")


def main() -> None:
    """Run the CLI: every error is one `error:` line (typer's usage errors too), Ctrl-C exits 1."""
    try:
        code = app(standalone_mode=False, prog_name="hwbc")
    except typer.TyperException as exc:  # typer's own errors (a bad option): one line, not a box
        ctx = getattr(exc, "ctx", None)
        if type(exc).__name__ == "NoArgsIsHelpError":  # plain `hwbc`: the help
            exc.show()  # type: ignore[attr-defined]
            raise SystemExit(0) from None
        where = ctx.command_path if ctx is not None else "hwbc"
        msg = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        _say("error", f"{where}: {msg} (see `{where} --help`)")
        raise SystemExit(getattr(exc, "exit_code", 2)) from None
    except HwbcError as exc:  # last resort: library errors are bad input unless handled above
        _say("error", str(exc))
        raise SystemExit(2) from None
    except (KeyboardInterrupt, typer.Abort):
        err_console.print("Aborted!")
        raise SystemExit(1) from None
    except Exception as exc:  # Ctrl-C during a compiled kernel arrives wrapped (errors.interrupt_in)
        if interrupt_in(exc) is None:
            raise
        err_console.print("Aborted!")  # what click says for a plain KeyboardInterrupt
        raise SystemExit(1) from None
    if code == 130:  # typer's answer to a KeyboardInterrupt in a command: an interruption exits 1
        err_console.print("Aborted!")
        code = 1
    raise SystemExit(code if isinstance(code, int) else 0)
