"""The Python API of hwbc: load scenarios (a file, a folder or a dict) with overrides, run them, get
the time series and the summaries as pandas DataFrames, the status and the provenance of every run.
The command line (cli.py) is a thin layer over it. docs/api.md has a runnable example::

    from hwbc_cli import api as hwbc

    res = hwbc.run("scenarios/com_step.yaml", variants=["int_over_com"],
                   set={"controller.gains.K_c": [1000, 1000, 2000]})
    res.summary                           # one row per variant × quantity: peak, rms, steady_state
    res["int_over_com"].timeseries        # every logged signal, one row per 10 ms
    res["int_over_com"].provenance        # code revision, package versions, overrides, ...

Every run writes its files to a results folder (default: a new runs/<timestamp>/), exactly as
`hwbc run` does, so a result of the API can be compared, rendered or archived like any other; a
Results object reads them back lazily. `open_results(folder)` does the same for any earlier folder.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from hwbc_cli.control.variants import get_variant
from hwbc_cli.errors import HwbcError, a_type
from hwbc_cli.experiment.scenario import (
    Claim,
    Overrides,
    Scenario,
    load_scenario,
    load_scenarios,
    scenario_from_dict,
)
from hwbc_cli.results import compare as tables
from hwbc_cli.results.claims import Verdict, evaluate_all
from hwbc_cli.results.lock import check_usable
from hwbc_cli.results.store import RunRecord, run_status
from hwbc_cli.results.timeseries import read_timeseries
from hwbc_cli.run.base import run_batch
from hwbc_cli.yamlnodes import NAME_RE

__all__ = ["Results", "Run", "compare", "fresh_folder", "load", "load_all", "open_results", "run"]
RUNS_ROOT = Path("runs")  # where `hwbc run` and api.run write unless told otherwise
Source = str | Path | Mapping[str, Any] | Scenario
Progress = Callable[[str, float], None]  # (scenario/variant, fraction done)
PROVENANCE_KEYS = ("run_id", "started", "hwbc_version", "git_revision", "packages", "python", "threads",
                   "scenario_file", "scenario_hash", "overrides", "robot", "robot_digest", "writer")  # fmt: skip


def load(
    source: Source, *, set: Overrides = (), robot: str | None = None, robots: str | Path | None = None
) -> Scenario:
    """One scenario: a file, a mapping shaped like a file (see experiment/scenario.py for the schema)
    or a Scenario (then `set` and `robot` are applied to its resolved form). set: overrides, a
    {dotted.path: value} mapping or "path=value" strings (`loads[0].mass`, `controller.gains.K_c`),
    validated by the same schema as the file; robot: run it on this robot instead. Raises
    ScenarioError listing every problem."""
    if isinstance(source, Scenario):
        if not set and robot is None:
            return source
        return scenario_from_dict(source.to_dict(), robots, robot, set, source=str(source.path))
    if isinstance(source, Mapping):
        return scenario_from_dict(source, robots, robot, set)
    if not isinstance(source, str | Path):
        raise HwbcError(f"load: expected a file path, a mapping or a Scenario, got {a_type(source)}")
    if Path(source).is_dir():
        raise HwbcError(f"{source}: a folder holds several scenarios; use load_all")
    return load_scenario(source, robots, robot, set)


def load_all(
    sources: Source | Iterable[Source],
    *,
    set: Overrides = (),
    robot: str | None = None,
    robots: str | Path | None = None,
) -> list[Scenario]:
    """Scenarios from files, folders (every *.yaml in them), mappings or Scenarios; the overrides and
    the robot apply to each. Names must be unique (their results share a folder)."""
    if isinstance(sources, str | Path | Mapping | Scenario):
        items = [sources]
    elif isinstance(sources, Iterable) and not isinstance(sources, bytes):
        items = list(sources)
    else:
        raise HwbcError(f"expected scenario files, folders, mappings or Scenarios, got {a_type(sources)}")
    if not items:
        raise HwbcError("no scenarios given")
    if wrong := [x for x in items if not isinstance(x, str | Path | Mapping | Scenario)]:
        raise HwbcError(f"expected scenario files, folders, mappings or Scenarios, got {a_type(wrong[0])}")
    files = [x for x in items if isinstance(x, str | Path)]
    out = load_scenarios(files, robots, robot, set) if files else []
    out += [load(x, set=set, robot=robot, robots=robots) for x in items if not isinstance(x, str | Path)]
    seen: dict[str, Path] = {}
    for s in out:
        if s.name in seen:
            raise HwbcError(
                f"{s.path}: name: {s.name!r} is also the name of {seen[s.name]} (results collide)"
            )
        seen[s.name] = s.path
    return out


SCENARIOS_DIR = Path(__file__).resolve().parents[1] / "scenarios"  # the paper's scenarios


def new_scenario_text(name: str, template: str | Path = "com_step") -> str:
    """A commented scenario file named `name`, made from a scenario of scenarios/ (by name) or a file:
    the schema of experiment/scenario.py on top as comments, the template's text below with its name
    replaced and its claims (the paper's, about the template's experiment) commented out. Checked:
    it loads as a valid scenario."""
    from hwbc_cli.experiment import scenario as schema

    path = Path(template)
    if not path.suffix:
        path = SCENARIOS_DIR / f"{template}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in SCENARIOS_DIR.glob("*.yaml")))
        raise HwbcError(f"--from {template}: no such scenario (scenarios: {known}; or give a file)")
    if not NAME_RE.match(name):
        raise HwbcError(
            f"{name[:40]!r}: not a simple identifier (a letter or _, then letters, digits, _ or -)"
        )
    doc = schema.__doc__ or ""
    block = doc[doc.index("Schema") : doc.index("Why the bounds")].rstrip().splitlines()
    preamble = [
        f"# {name}: made by `hwbc new-scenario {name} --from {template}` from {path.name}.",
        f"# Check it: `hwbc validate {name}.yaml`; run it: `hwbc run {name}.yaml`; see `hwbc list --frames`",
        "# for the frames it can name. The schema (from hwbc_cli/experiment/scenario.py):",
        "#",
        *(f"# {line}".rstrip() for line in block),
        "",
    ]
    body, in_claims = [], False
    for line in path.read_text().splitlines():
        top = bool(line) and not line[0].isspace() and not line.startswith("#")
        if top:
            in_claims = line.startswith("claims:")
        if line.startswith("name:"):
            line = f"name: {name}"
        body.append(f"# {line}" if in_claims and not line.startswith("#") else line)
    if any(line.startswith("# claims:") for line in body):
        i = body.index("# claims:")
        body.insert(i, f"# The claims of {path.name} (the paper's, about that experiment); state your own:")
    text = "\n".join([*preamble, *body]) + "\n"
    scenario_from_dict(yaml.safe_load(text), source=f"new-scenario {name}")  # a template that loads
    return text


def fresh_folder(root: Path = RUNS_ROOT) -> Path:
    """A results folder nobody has used: root/<YYYYmmdd-HHMMSS>[-N] (not created)."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    folder, n = root / stamp, 1
    while folder.exists():
        n += 1
        folder = root / f"{stamp}-{n}"
    return folder


def _variant_names(variants: str | Sequence[str] | None) -> list[str]:
    """`variants` as a list of distinct names: None is every variant (an empty list is refused: it
    would run none, or silently all)."""
    if variants is None:
        return []
    if isinstance(variants, str):
        variants = [variants]
    if not isinstance(variants, Iterable) or isinstance(variants, bytes | Mapping):
        raise HwbcError(f"variants: expected variant names (e.g. ['hro']) or None, got {a_type(variants)}")
    names = list(variants)
    if not names:
        raise HwbcError("variants: an empty list runs nothing; give names, or None for every variant")
    if bad := [v for v in names if not isinstance(v, str)]:
        raise HwbcError(f"variants: expected names (strings), got {a_type(bad[0])}")
    return list(dict.fromkeys(names))


def check_variants(scenarios: Sequence[Scenario], variants: Sequence[str]) -> None:
    """Every variant asked for is known and listed by every scenario."""
    for v in variants:
        get_variant(v)
    for s in scenarios:
        missing = [v for v in variants if v not in s.variants]
        if missing:
            raise HwbcError(
                f"{s.path}: --variant {', '.join(missing)}: the scenario lists only {', '.join(s.variants)} "
                "(add it to the scenario's `variants` to run it)"
            )


def run(
    scenarios: Source | Iterable[Source],
    *,
    variants: Sequence[str] | None = None,
    out: str | Path | None = None,
    jobs: int = 1,
    set: Overrides = (),
    robot: str | None = None,
    progress: Progress | None = None,
) -> Results:
    """Run scenarios (anything load_all takes), every variant each lists or only `variants`, in
    MuJoCo; write the results folder `out` (default: fresh_folder()) as `hwbc run` does; return
    its Results. jobs > 1 runs in parallel processes. Bad input raises HwbcError before anything is
    written; a run that falls or fails is a Run with that status, not an exception; Ctrl-C stops the
    batch (KeyboardInterrupt, the runs done so far are on disk). variants: names (one name as a
    string), None for every variant each scenario lists; jobs: an int >= 1; out: a path or None."""
    wanted = _variant_names(variants)
    if isinstance(jobs, bool) or not isinstance(jobs, int | np.integer) or jobs < 1:
        raise HwbcError(f"jobs: expected a whole number >= 1, got {jobs!r}" if isinstance(jobs, int | float)
                        else f"jobs: expected a whole number >= 1, got {a_type(jobs)}")  # fmt: skip
    if out is not None and not isinstance(out, str | Path):
        raise HwbcError(f"out: expected a folder path or None, got {a_type(out)}")
    if progress is not None and not callable(progress):
        raise HwbcError(f"progress: expected a function (key, fraction) or None, got {a_type(progress)}")
    loaded = load_all(scenarios, set=set, robot=robot)
    check_variants(loaded, wanted)
    folder = Path(out) if out is not None else fresh_folder()
    check_usable(folder)
    pairs = [(s, v) for s in loaded for v in (wanted or s.variants)]
    records = run_batch(pairs, folder, int(jobs), progress)
    return Results(folder, loaded, [Run.from_record(r) for r in records])


def open_results(folder: str | Path) -> Results:
    """The Results of an existing results folder (`hwbc run --out`, `make reproduce-figures`)."""
    if not isinstance(folder, str | Path):
        raise HwbcError(f"open_results: expected a folder path, got {a_type(folder)}")
    folder = Path(folder)
    if not folder.is_dir():
        raise HwbcError(f"{folder}: no such folder")
    runs, problems = [], []
    for info_file in sorted(folder.glob("*/*/run.json")):
        vdir = info_file.parent
        if vdir.is_symlink() or vdir.parent.is_symlink():  # an alias would read runs twice or from elsewhere
            link = vdir if vdir.is_symlink() else vdir.parent
            problems.append(f"{link}: a symbolic link; open_results reads no run through a link (remove it)")
            continue
        try:
            info = json.loads(info_file.read_text())
            if not isinstance(info, dict):
                raise ValueError(f"a JSON {type(info).__name__}, not the object hwbc writes")
            touched = tuple(info.get("joint_limits", {}).get("touched", {}))
        except (OSError, ValueError, AttributeError) as exc:
            problems.append(f"{info_file}: unreadable ({exc})")
            continue
        runs.append(Run(vdir.parent.name, vdir.name, *run_status(info), vdir, touched))
    for name in dict.fromkeys(r.scenario for r in runs):  # the summaries, checked as compare checks them
        if (path := folder / name / "summary.csv").is_file():
            problems += tables.check_summary(path, name, None)[1]
    if problems:
        raise HwbcError(*problems)
    if not runs:
        raise HwbcError(f"{folder}: no runs (no <scenario>/<variant>/run.json)")
    return Results(folder, [], runs)


def compare(
    a: Results | str | Path,
    b: Results | str | Path | None = None,
    *,
    tolerance: float = tables.RELATIVE_TOLERANCE,
    floor: float = tables.ABSOLUTE_FLOOR,
) -> pd.DataFrame:
    """One results folder (a Results or its path): the tidy table of `hwbc compare --format csv`
    (kind metric or claim; docs/compare.md). Two: the before/after table of `hwbc compare OLD NEW`,
    a = old, b = new (kind scenario, metric or claim; old, new, change, rel_change, flagged, note),
    a metric flagged when it moved by more than max(tolerance·|old|, floor). Damaged folders raise
    HwbcError with every problem."""
    for x in (a, b):
        if x is not None and not isinstance(x, Results | str | Path):
            raise HwbcError(f"compare: expected a Results or a results folder's path, got {a_type(x)}")
    old = tables.read_results(a.folder if isinstance(a, Results) else Path(a))
    if b is None:
        return tables.tidy(old)
    new = tables.read_results(b.folder if isinstance(b, Results) else Path(b))
    return tables.diff_tidy(tables.before_after(old, new, tables.Tolerance(tolerance, floor)))


@dataclass(frozen=True)
class Run(RunRecord):
    """One scenario × variant run: the runner's record of it (scenario, variant, status, reason,
    folder, joint_limits: what `hwbc run` prints), and its files, read on demand."""

    @classmethod
    def from_record(cls, r: RunRecord) -> Run:
        return cls(r.scenario, r.variant, r.status, r.reason, r.folder, r.joint_limits)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @cached_property
    def info(self) -> dict[str, Any]:
        """run.json: the resolved scenario, the outcome, the plant, tick statistics, provenance."""
        return json.loads((self.folder / "run.json").read_text())

    @property
    def provenance(self) -> dict[str, Any]:
        """Which code, packages, machine and overrides made this run."""
        return {k: self.info[k] for k in PROVENANCE_KEYS if k in self.info}

    @cached_property
    def timeseries(self) -> pd.DataFrame:
        """timeseries.csv: t (s; < 0 while settling), the references, the errors, the full state,
        the measured and commanded wrenches, tick_us, qp_status (columns: README "Outputs")."""
        path = self.folder / "timeseries.csv"
        if not path.is_file():
            raise HwbcError(f"{path}: no time series (a committed reference folder keeps only run.json)")
        return read_timeseries(path)


@dataclass
class Results:
    """The runs of one results folder, with their summaries and the paper's claims."""

    folder: Path
    scenarios: list[Scenario]
    runs: list[Run] = field(default_factory=list)

    def __getitem__(self, key: str | tuple[str, str]) -> Run:
        """results["int_over_com"] (one scenario ran) or results["com_step", "int_over_com"]."""
        if isinstance(key, tuple):
            found = [r for r in self.runs if (r.scenario, r.variant) == key]
        else:
            found = [r for r in self.runs if r.variant == key]
            if len({r.scenario for r in found}) > 1:
                raise KeyError(f"{key}: several scenarios ran it; use results[scenario, {key!r}]")
        if not found:
            raise KeyError(f"{key}: no such run in {self.folder} (runs: {', '.join(self.keys())})")
        return found[0]

    def __iter__(self) -> Iterator[Run]:
        return iter(self.runs)

    def __len__(self) -> int:
        return len(self.runs)

    def records(self) -> list[RunRecord]:
        """The runs as the runner's records (what `hwbc run` prints)."""
        return list(self.runs)

    def keys(self) -> list[str]:
        return [f"{r.scenario}/{r.variant}" for r in self.runs]

    @property
    def ok(self) -> bool:
        """Every run ended ok."""
        return bool(self.runs) and all(r.ok for r in self.runs)

    @property
    def summary(self) -> pd.DataFrame:
        """Every scenario's summary.csv, one row per variant × quantity (peak, rms, steady_state,
        status, joint_limits), for the scenarios these runs belong to."""
        names = dict.fromkeys(r.scenario for r in self.runs)
        frames = [
            pd.read_csv(p, dtype={"joint_limits": str}).fillna({"joint_limits": ""})
            for n in names
            if (p := self.folder / n / "summary.csv").is_file()
        ]
        frames = [f for f in frames if not f.empty]
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def verdicts(self) -> list[Verdict]:
        """The paper's claims of these scenarios, judged on the summary (results/claims.py)."""
        claims = {s.name: s.claims for s in self.scenarios}
        if not self.scenarios:  # opened from a folder: the claims run.json recorded
            claims = {r.scenario: _recorded_claims(r) for r in self.runs}
        summary = self.summary
        return evaluate_all(summary, claims) if not summary.empty else []

    @property
    def claims(self) -> pd.DataFrame:
        """One row per claim: scenario, claim, quantity, statistic, ratio, low, high, verdict."""
        rows = [
            {"scenario": vd.scenario, "claim": vd.claim.text, "quantity": vd.claim.quantity,
             "statistic": vd.claim.statistic, "subject": "/".join(vd.claim.subject),
             "others": "/".join(vd.claim.others), "ratio": vd.ratio, "low": vd.claim.low,
             "high": vd.claim.high, "verdict": vd.label}
            for vd in self.verdicts()
        ]  # fmt: skip
        return pd.DataFrame(rows)

    def __repr__(self) -> str:
        runs = ", ".join(f"{k}: {r.status}" for k, r in zip(self.keys(), self.runs, strict=True))
        return f"Results({str(self.folder)!r}, {runs})"


def _recorded_claims(r: Run) -> tuple[Claim, ...]:
    return tuple(Claim.from_dict(c) for c in r.info.get("scenario", {}).get("claims", []))
