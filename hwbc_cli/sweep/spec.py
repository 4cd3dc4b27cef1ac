"""Sweep files: YAML -> a SweepSpec, then its points, each resolved to a Scenario before anything runs.

Schema (keys marked * are required; unknown keys are errors)::

    name*: com_step_stiffness       # DIR default: runs/sweeps/<name>/; a letter or _, then letters, digits, _ or -
    description: ...                # free text
    scenarios*: [scenarios/com_step.yaml]   # base scenarios: relative to this file's folder, else to the repository
    robots: [toro, talos]           # run every base on each (default: each scenario's own robot)
    variants: [int_over_com, hro]   # default: each scenario's; each must be listed by every scenario
    set: {duration: 2.5, settle_time: 0.5}  # fixed overrides of every point, as `hwbc run --set` takes them
    sampling: grid                  # grid (default): every combination of the axes' values | random
    samples: 16                     # random: how many points, 1 .. 10000
    seed: 0                         # random: the sampler's seed (whole number 0 .. 2**32 - 1)
    timeseries: false               # also keep each run's timeseries.csv under DIR/points/ (default false)
    axes*:                          # one or more; each is a dotted scenario path, exactly as --set takes it
      - path*: controller.gains.K_c # [*] stands for every item of a list: loads[*].mass (one axis, all items)
        name: K_c_scale             # the parquet column (default: the path); unique
        scale: true                 # the numbers are factors of the base value at path (vectors elementwise)
        # exactly one of:
        values: [0.5, 1, 2]         # any values the path takes (numbers, vectors, strings)
        linspace: [0.5, 2.0, 4]     # start, stop, count (count >= 1; numpy.linspace)
        logspace: [0.1, 10, 3]      # start, stop (> 0), count: evenly spaced on a log scale (numpy.geomspace)
        uniform: [0.8, 1.2]         # random only: drawn uniformly in [low, high]
        loguniform: [0.1, 10]       # random only: drawn log-uniformly, 0 < low < high
        bisect: [0, 400]            # bisect mode: per variant and per grid point of the other axes, the
        tolerance: 5                # largest value in [low, high] at which the runs end `ok`, to tolerance

A scale axis reads its base from the resolved scenario (Scenario.to_dict(), after `set` and the
plain axes: a `values` axis of directions and a scale axis of magnitudes may share a path) and multiplies; a base the scenario leaves unset (e.g. plant.model_error.bodies.torso) is an error
(sweep the factor itself with `values` then). Generated and scaled numbers are rounded to 12
significant digits, so the overrides run.json records read as written.

Every problem is a SweepError ``file:line: field.path: what is wrong``, collected over the whole
file; then every point's scenario is resolved with its overrides (`load_scenario(file, robot,
overrides)`, the schema of scenario files), and a bad value names the axis that made it:
``sw.yaml:14: axes[1].values[2]: com_step (toro): controller.gains.K_c: 0 must be > 0 (...)``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import HwbcError, ScenarioError
from hwbc_cli.experiment.scenario import Scenario, load_scenario
from hwbc_cli.results.store import scenario_hash
from hwbc_cli.yamlnodes import NAME_RE, Limits, NodeReader, compose_file, join, override_path, yaml12_numbers

MAX_BYTES = 1_000_000
MAX_TASKS = 10_000  # points × variants: more is a cluster job of days, or a typo in a count
MAX_COUNT = 1000  # values of one linspace / logspace axis
REPO = Path(__file__).resolve().parents[2]
GENERATORS = ("values", "linspace", "logspace", "uniform", "loguniform", "bisect")
_TOP_KEYS = ("name", "description", "scenarios", "robots", "variants", "set", "sampling", "samples", "seed",
             "timeseries", "axes")  # fmt: skip
_AXIS_KEYS = ("path", "name", "scale", "tolerance", *GENERATORS)
_AXIS_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_.\[\]*-]{0,99}\Z")
# parquet columns an axis name may not take (records.COLUMNS)
RESERVED = ("sweep", "point_id", "scenario", "robot", "variant", "overrides", "quantity", "unit", "statistic",
            "value", "status", "reason", "joint_limits", "at_joint_limit", "wall_time_s", "t_end", "worker",
            "git_revision", "bisect_group")  # fmt: skip
_SEED = Limits(0, 2**32 - 1, why="a 32-bit seed")
_SAMPLES = Limits(1, MAX_TASKS, why="points; more is a typo")
_COUNT = Limits(1, MAX_COUNT, why="values of one axis")
_PLAIN_TAGS = frozenset(
    "tag:yaml.org,2002:" + t for t in ("null", "bool", "int", "float", "str", "seq", "map")
)
_BAD = object()  # a `set` value that was refused (noted)


class SweepError(ScenarioError):
    """A sweep file is malformed, or one of its points is not a valid scenario; each problem names
    file, line and field path."""


@dataclass(frozen=True)
class Axis:
    name: str
    path: str  # a --set path, possibly with one [*]
    kind: str  # one of GENERATORS
    values: tuple[Any, ...] = ()  # values, linspace, logspace: the grid values (factors if scale)
    low: float = math.nan  # uniform, loguniform, bisect
    high: float = math.nan
    scale: bool = False
    tolerance: float = math.nan  # bisect
    line: int = 0  # of the axis in the sweep file
    value_lines: tuple[int, ...] = ()  # of each grid value (a generated one: its generator's)


@dataclass(frozen=True)
class SweepSpec:
    file: Path
    name: str
    description: str
    scenarios: tuple[Path, ...]
    robots: tuple[str, ...] | None
    variants: tuple[str, ...] | None
    fixed: dict[str, Any]  # the `set` overrides: path -> Python value
    sampling: str  # grid | random
    samples: int
    seed: int
    timeseries: bool
    axes: tuple[Axis, ...]
    text: str = ""  # the file as read (sweep.json keeps it)
    lines: dict[str, int] = field(default_factory=dict)  # field path -> line, for later messages

    @property
    def bisect_axis(self) -> Axis | None:
        return next((a for a in self.axes if a.kind == "bisect"), None)

    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.kind != "bisect")

    @property
    def mode(self) -> str:
        return "bisect" if self.bisect_axis is not None else self.sampling

    def to_dict(self) -> dict[str, Any]:
        axes = [{"name": a.name, "path": a.path, "kind": a.kind, "values": list(a.values), "low": _nan(a.low),
                 "high": _nan(a.high), "scale": a.scale, "tolerance": _nan(a.tolerance)} for a in self.axes]  # fmt: skip
        return {"name": self.name, "description": self.description, "file": str(self.file),
                "scenarios": [str(p) for p in self.scenarios], "robots": self.robots, "variants": self.variants,
                "set": self.fixed, "sampling": self.sampling, "mode": self.mode, "samples": self.samples,
                "seed": self.seed, "timeseries": self.timeseries, "axes": axes}  # fmt: skip


def _nan(x: float) -> float | None:
    return None if math.isnan(x) else x


@dataclass(frozen=True)
class Point:
    """One combination of axis values on one base scenario and robot, resolved."""

    base: str  # the base scenario's name
    robot: str
    values: dict[str, Any]  # axis name -> the sampled value (the factor, for a scale axis)
    overrides: dict[str, Any]  # path -> value: the sweep's `set`, then the axes ([*] expanded)
    scenario: Scenario
    point_id: str  # hash of the resolved scenario (robot and overrides included) and the code revision
    group: str = ""  # bisect: the grid point of the other axes this point belongs to

    def variants(self, wanted: tuple[str, ...] | None) -> tuple[str, ...]:
        return wanted or self.scenario.variants


def point_id(scenario: Scenario, revision: str) -> str:
    """Stable over reruns of the same code: the resolved scenario (scenario_hash covers every field,
    the robot's files and the overrides) and the code revision (provenance.revision_identity: the git
    revision and the digest of uncommitted sources)."""
    return hashlib.sha256(f"{scenario_hash(scenario)} {revision}".encode()).hexdigest()[:16]


def _round(x: float) -> float:
    return float(f"{x:.12g}")


# -- reading the file ----------------------------------------------------------------------------------


class _Reader(NodeReader):
    error = SweepError
    collect = True

    def spec(self, root: Node, path: Path, text: str) -> SweepSpec:
        top = self.mapping(root, "", _TOP_KEYS, required=("name", "scenarios", "axes"))
        name = self.attempt("", self.sweep_name, top["name"]) if "name" in top else ""
        desc = (
            self.attempt("", self.string, top["description"], "description") if "description" in top else ""
        )
        files = self.attempt((), self.scenario_files, top["scenarios"], path) if "scenarios" in top else ()
        robots = self.attempt(None, self.string_list, top["robots"], "robots") if "robots" in top else None
        variants = (
            self.attempt(None, self.names, top["variants"], "variants", VARIANTS)
            if "variants" in top
            else None
        )
        fixed: dict[str, Any] = {}
        lines: dict[str, int] = {}
        if "set" in top:
            fixed, lines = self.attempt(({}, {}), self.fixed, top["set"])
        sampling = self.attempt("grid", self.string, top["sampling"], "sampling", ("grid", "random")) if (
            "sampling" in top) else "grid"  # fmt: skip
        samples = (
            int(self.attempt(1, self.whole, top["samples"], "samples", _SAMPLES)) if "samples" in top else 0
        )
        seed = int(self.attempt(0, self.whole, top["seed"], "seed", _SEED)) if "seed" in top else 0
        keep = (
            self.attempt(False, self.boolean, top["timeseries"], "timeseries")
            if "timeseries" in top
            else False
        )
        if sampling == "random" and "samples" not in top:
            self.note(root, "samples", "required with sampling: random (how many points)", last_on_line=True)
        if sampling == "grid" and "samples" in top:
            self.note(top["samples"], "samples", "only with sampling: random")
        axes = self.attempt((), self.axes, top["axes"], sampling) if "axes" in top else ()
        for a in axes:
            if a.path in fixed or (a.path.replace("[*]", "[0]") in fixed):
                self.note(
                    top["set"], join("set", a.path), f"also swept by axis {a.name!r}: set it in one place"
                )
        lines.update(
            {k: top[k].start_mark.line + 1 for k in ("variants", "scenarios", "robots", "axes") if k in top}
        )
        self.raise_problems()
        return SweepSpec(path, name, desc, tuple(files), tuple(robots) if robots else None, variants, fixed,
                         sampling, samples, seed, bool(keep), tuple(axes), text, lines)  # fmt: skip

    def sweep_name(self, node: Node) -> str:
        name = self.string(node, "name")
        if not NAME_RE.match(name):
            self.fail(node, "name", f"{name[:40]!r} is not a simple identifier (a letter or _, then letters, "
                      "digits, _ or -; at most 64 characters)")  # fmt: skip
        return name

    def scenario_files(self, node: Node, path: Path) -> tuple[Path, ...]:
        out = []
        items = self.sequence(node, "scenarios", "scenario files")
        if not items:
            self.fail(node, "scenarios", "must not be empty")
        for i, item in enumerate(items):
            rel = self.attempt(None, self.string, item, join("scenarios", i))
            if rel is None:
                continue
            here = (path.parent / rel, REPO / rel)
            found = next((p for p in here if p.is_file()), None)
            if found is None:
                self.note(item, join("scenarios", i), f"no such file: {rel} (looked in {path.parent or '.'}/ and "
                          f"in the repository {REPO}/)")  # fmt: skip
            elif found in out:
                self.note(item, join("scenarios", i), f"{rel} is listed twice")
            else:
                out.append(found)
        return tuple(out)

    def string_list(self, node: Node, path: str) -> tuple[str, ...]:
        items = self.sequence(node, path, "names")
        if not items:
            self.fail(node, path, "must not be empty")
        out = [self.string(x, join(path, i)) for i, x in enumerate(items)]
        if len(set(out)) != len(out):
            self.fail(node, path, "a name is listed twice")
        return tuple(out)

    def whole(self, node: Node, path: str, limits: Limits) -> int:
        v = self.within(node, path, limits)
        if v != int(v):
            self.fail(node, path, f"{v:g} must be a whole number")
        return int(v)

    def boolean(self, node: Node, path: str) -> bool:
        if not (isinstance(node, ScalarNode) and node.tag == "tag:yaml.org,2002:bool"):
            self.fail(
                node,
                path,
                f"expected true or false, got {node.value if isinstance(node, ScalarNode) else node}",
            )
        return bool(_construct(node))

    def fixed(self, node: Node) -> tuple[dict[str, Any], dict[str, int]]:
        """`set`: {PATH: VALUE} as `--set PATH=VALUE` takes them (checked with the scenario later)."""
        if not isinstance(node, MappingNode):
            self.fail(node, "set", "expected a mapping PATH: VALUE (e.g. duration: 2.5)")
        out, lines = {}, {}
        for k, v in node.value:
            key = k.value if isinstance(k, ScalarNode) else ""
            try:
                override_path(key)
            except ScenarioError as e:
                self.note(k, join("set", key), str(e).removeprefix("--set ").split(": ", 1)[-1])
                continue
            if key in out:
                self.note(k, join("set", key), "duplicate key")
            value = self.attempt(_BAD, self.value, v, join("set", key))
            if value is not _BAD:
                out[key] = value
            lines[f"set.{key}"] = v.start_mark.line + 1
        return out, lines

    def axes(self, node: Node, sampling: str) -> tuple[Axis, ...]:
        items = self.sequence(node, "axes", "axes (mappings with a path)")
        if not items:
            self.fail(node, "axes", "must not be empty")
        out: list[Axis] = []
        for i, item in enumerate(items):
            a = self.attempt(None, self.axis, item, join("axes", i), sampling)
            if a is None:
                continue
            if any(b.name == a.name for b in out):
                self.note(item, join(join("axes", i), "name"), f"{a.name!r} is also the name of another axis")
            elif any(b.path == a.path and b.scale == a.scale for b in out):
                self.note(item, join(join("axes", i), "path"), f"{a.path!r} is also the path of another axis")
            else:
                out.append(a)
        bisects = [a for a in out if a.kind == "bisect"]
        if len(bisects) > 1:
            self.note(node, "axes", "at most one axis can be bisected")
        if bisects and sampling == "random":
            self.note(node, "axes", "bisect needs sampling: grid (the other axes form the grid)")
        return tuple(out)

    def axis(self, node: Node, p: str, sampling: str) -> Axis:
        e = self.mapping(node, p, _AXIS_KEYS, required=("path",))
        gens = [k for k in GENERATORS if k in e]
        if len(gens) != 1:
            self.fail(node, p, f"give exactly one of {', '.join(GENERATORS)}" + (f" (got {', '.join(gens)})"
                                                                                 if gens else ""))  # fmt: skip
        kind = gens[0]
        if "path" not in e:
            self.raise_problems()
        path = self.string(e["path"], join(p, "path"))
        self.axis_path(e["path"], join(p, "path"), path)
        name = self.string(e["name"], join(p, "name")) if "name" in e else path
        if not _AXIS_NAME_RE.match(name) or name in RESERVED:
            self.fail(e.get("name", e["path"]), join(p, "name"), f"{name[:40]!r} cannot name a column (letters, "
                      f"digits, _ . - [ ] *; not one of {', '.join(RESERVED)})")  # fmt: skip
        scale = self.boolean(e["scale"], join(p, "scale")) if "scale" in e else False
        g, gp = e[kind], join(p, kind)
        line = node.start_mark.line + 1
        if kind in ("uniform", "loguniform") and sampling != "random":
            self.fail(g, gp, "only with sampling: random (a grid needs values, linspace or logspace)")
        if "tolerance" in e and kind != "bisect":
            self.fail(e["tolerance"], join(p, "tolerance"), "only with bisect")
        if kind == "values":
            items = self.sequence(g, gp, "values")
            if not items:
                self.fail(g, gp, "must not be empty")
            vals = tuple(self.value(x, join(gp, i)) for i, x in enumerate(items))
            for i, v in enumerate(vals):  # 2 and 2.0 are one point: listed twice, it would be counted twice
                if any(v == w and isinstance(v, bool) == isinstance(w, bool) for w in vals[:i]):
                    self.note(items[i], join(gp, i), "is listed before (2 and 2.0 are the same value)")
            if scale and not all(_is_number(v) for v in vals):
                self.fail(g, gp, "scale: true needs numbers (the factors)")
            return Axis(name, path, kind, vals, scale=scale, line=line,
                        value_lines=tuple(x.start_mark.line + 1 for x in items))  # fmt: skip
        if kind in ("linspace", "logspace"):
            lo, hi, n = self.triple(g, gp, kind)
            grid = np.linspace(lo, hi, n) if kind == "linspace" else np.geomspace(lo, hi, n)
            vals_t = tuple(_round(float(v)) for v in grid)
            return Axis(
                name, path, kind, vals_t, scale=scale, line=line, value_lines=(g.start_mark.line + 1,) * n
            )
        lo, hi = self.vector(g, gp, 2)
        if not lo < hi:
            self.fail(g, gp, f"low {lo:g} must be below high {hi:g}")
        if kind == "loguniform" and lo <= 0:
            self.fail(g, gp, f"low {lo:g} must be > 0 (log scale)")
        if kind != "bisect":
            return Axis(name, path, kind, (), lo, hi, scale, line=line, value_lines=(g.start_mark.line + 1,))
        if "tolerance" not in e:
            self.fail(node, join(p, "tolerance"), "required with bisect (the width of the final bracket)")
        tol = self.within(e["tolerance"], join(p, "tolerance"), Limits(0.0, hi - lo, strict=True,
                                                                        why="at most the bracket's width"))  # fmt: skip
        return Axis(name, path, kind, (), lo, hi, scale, tol, line, (g.start_mark.line + 1,))

    def triple(self, node: Node, path: str, kind: str) -> tuple[float, float, int]:
        if not isinstance(node, SequenceNode) or len(node.value) != 3:
            self.fail(node, path, "expected [start, stop, count]")
        lo = self.number(node.value[0], join(path, 0))
        hi = self.number(node.value[1], join(path, 1))
        n = self.whole(node.value[2], join(path, 2), _COUNT)
        if kind == "logspace" and (lo <= 0 or hi <= 0):
            self.fail(node, path, "start and stop must be > 0 (a log scale)")
        return lo, hi, n

    def value(self, node: Node, path: str) -> Any:
        """A plain YAML value (null, booleans, numbers, strings, lists and mappings of them); any other
        tag (`!!python/object/apply:...`, `!!binary`, a timestamp) is refused at its line, never made."""
        todo = [(node, path)]
        while todo:
            n, p = todo.pop()
            if n.tag not in _PLAIN_TAGS:
                tag = n.tag.replace("tag:yaml.org,2002:", "!!")
                self.fail(n, p, f"the YAML tag {tag[:60]} is not allowed here (plain values only: numbers, strings, "
                          "true/false, null, lists and mappings)")  # fmt: skip
            if isinstance(n, SequenceNode):
                todo += [(x, join(p, i)) for i, x in enumerate(n.value)]
            elif isinstance(n, MappingNode):
                todo += [(x, join(p, str(k.value) if isinstance(k, ScalarNode) else "?")) for k, v in n.value
                         for x in (k, v)]  # fmt: skip
        return _construct(yaml12_numbers(node))

    def axis_path(self, node: Node, where: str, path: str) -> None:
        if path.count("[*]") > 1:
            self.fail(node, where, "at most one [*] in a path")
        try:
            override_path(path.replace("[*]", "[0]"))
        except ScenarioError as e:
            self.fail(node, where, str(e).removeprefix("--set ").split(": ", 1)[-1])


def _construct(node: Node) -> Any:
    return yaml.constructor.SafeConstructor().construct_object(node, deep=True)


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file (its points are resolved by `points`)."""
    path = Path(path)
    root = compose_file(path, str(path), MAX_BYTES, error=SweepError)
    if root is None:
        raise SweepError(f"{path}:1: (top level): the file is empty; expected keys {', '.join(_TOP_KEYS)}")
    return _Reader(str(path)).spec(root, path, path.read_text())


# -- points ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Base:
    """A base scenario on one robot, with the sweep's `set` applied: where the points start from."""

    file: Path
    robot: str | None  # None: the file's own
    scenario: Scenario


def bases(spec: SweepSpec) -> list[Base]:
    """Each scenario file on each robot, with `set`; problems mapped to the sweep file's lines."""
    out, problems = [], []
    for f in spec.scenarios:
        for robot in spec.robots or (None,):
            try:
                s = load_scenario(f, robot=robot, overrides=spec.fixed)
            except ScenarioError as e:
                problems += [
                    _where(spec, p, "set", f"{f.name}" + (f" ({robot})" if robot else "")) for p in e.problems
                ]
                continue
            for v in spec.variants or ():
                if v not in s.variants:
                    problems.append(f"{spec.file}:{spec.lines.get('variants', 1)}: variants: {v} is not listed by "
                                    f"{f} (variants: {', '.join(s.variants)})")  # fmt: skip
            out.append(Base(f, robot, s))
    names = [(b.scenario.name, b.scenario.robot) for b in out]
    if len(set(names)) != len(names):
        problems.append(
            f"{spec.file}: scenarios: two base scenarios share a name and robot (their points collide)"
        )
    if problems:
        raise SweepError(*dict.fromkeys(problems))
    return out


def _where(
    spec: SweepSpec, problem: str, default: str, what: str, axis_lines: dict[str, str] | None = None
) -> str:
    """A scenario's problem (`--set PATH: msg` for an override) as a line of the sweep file."""
    if not problem.startswith("--set "):
        return problem  # the scenario file itself: its own file:line
    rest = problem.removeprefix("--set ")
    path = rest.split(":", 1)[0]

    def under(p: str) -> bool:  # the problem's field is p or inside it (K_c[0] of K_c)
        return path == p or path.startswith((p + "[", p + "."))

    made_by = [p for p in (axis_lines or {}) if under(p)]
    if made_by:  # "LINE: axes[i].kind"
        return f"{spec.file}:{axis_lines[max(made_by, key=len)]}: {what}: {rest}"  # type: ignore[index]
    fixed = [p for p in spec.fixed if under(p)]
    if fixed:
        key = max(fixed, key=len)
        return f"{spec.file}:{spec.lines.get(f'set.{key}', 1)}: set.{key}: {what}: {rest}"
    return f"{spec.file}:1: {what}: {rest}"


def axis_overrides(axis: Axis, value: Any, base: dict[str, Any]) -> dict[str, Any]:
    """{path: value} of one axis value on one base (to_dict()): [*] expanded over the base's list,
    scale factors multiplied into the base's value."""
    if "[*]" in axis.path:
        prefix, tail = axis.path.split("[*]", 1)
        items = _at(base, prefix)
        if not isinstance(items, list) or not items:
            raise HwbcError(
                f"{axis.path}: the scenario has no items at {prefix} (nothing for [*] to stand for)"
            )
        paths = [f"{prefix}[{i}]{tail}" for i in range(len(items))]
    else:
        paths = [axis.path]
    out = {}
    for p in paths:
        if not axis.scale:
            out[p] = value
            continue
        try:
            b = _at(base, p)
        except (KeyError, IndexError, TypeError):
            raise HwbcError(f"scale: the scenario leaves {p} unset (no base value to scale; sweep the value "
                            "itself)") from None  # fmt: skip
        if _is_number(b):
            out[p] = _round(value * b)
        elif isinstance(b, list) and all(_is_number(x) for x in b):
            out[p] = [_round(value * x) for x in b]
        else:
            raise HwbcError(f"scale: the base value at {p} is {b!r}, not a number or a vector")
    return out


def _at(tree: Any, path: str) -> Any:
    node = tree
    for step in override_path(path):
        node = node[step]
    return node


def grid_values(spec: SweepSpec) -> list[dict[str, tuple[Any, int]]]:
    """The axis values of every point (axis name -> (value, line)), in a stable order."""
    axes = spec.grid_axes
    if spec.sampling == "random":
        rng = np.random.default_rng(spec.seed)
        out = []
        for _ in range(spec.samples):
            row = {}
            for a in axes:
                if a.kind in ("values", "linspace", "logspace"):
                    i = int(rng.integers(len(a.values)))
                    row[a.name] = (a.values[i], a.value_lines[i])
                elif a.kind == "uniform":
                    row[a.name] = (float(f"{rng.uniform(a.low, a.high):.6g}"), a.value_lines[0])
                else:
                    u = rng.uniform(math.log(a.low), math.log(a.high))
                    row[a.name] = (float(f"{math.exp(u):.6g}"), a.value_lines[0])
            out.append(row)
        return out
    lists = [[(v, ln) for v, ln in zip(a.values, a.value_lines, strict=True)] for a in axes]
    return [dict(zip([a.name for a in axes], combo, strict=True)) for combo in itertools.product(*lists)]


def resolve(spec: SweepSpec, base: Base, values: dict[str, Any], revision: str,
            lines: dict[str, int] | None = None, group: str = "") -> Point:  # fmt: skip
    """One point: the base with the axes' overrides, resolved and checked by the scenario schema.
    values: axis name -> value; lines: axis name -> the sweep file's line of the value (messages)."""
    by_name = {a.name: a for a in spec.axes}
    overrides = dict(spec.fixed)
    src: dict[str, str] = {}
    problems = []
    base_tree = base.scenario.to_dict()
    # the plain axes first, then the scale axes on the value they leave (a direction × a magnitude)
    order = sorted(values, key=lambda n: by_name[n].scale)
    for name in order:
        a, v = by_name[name], values[name]
        if a.scale and any(not by_name[n].scale and by_name[n].path == a.path for n in values):
            try:
                base_tree = load_scenario(base.file, robot=base.robot, overrides=overrides).to_dict()
            except ScenarioError:
                pass  # reported below, with every problem of the point
        where = f"{spec.file}:{(lines or {}).get(name, a.line)}: axes[{spec.axes.index(a)}].{a.kind}"
        try:
            sets = axis_overrides(a, v, base_tree)
        except HwbcError as e:
            problems.append(f"{where}: {base.scenario.name} ({base.scenario.robot}): {e}")
            continue
        overrides.update(sets)
        src.update(
            dict.fromkeys(sets, f"{(lines or {}).get(name, a.line)}: axes[{spec.axes.index(a)}].{a.kind}")
        )
    if problems:
        raise SweepError(*problems)
    try:
        s = load_scenario(base.file, robot=base.robot, overrides=overrides)
    except ScenarioError as e:
        what = f"{base.scenario.name} ({base.scenario.robot}), {_show_values(values)}"
        raise SweepError(*(_where(spec, p, "set", what, src) for p in e.problems)) from None
    return Point(base.scenario.name, s.robot, dict(values), overrides, s, point_id(s, revision), group)


def _show_values(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={_short(v)}" for k, v in values.items())


def _short(v: Any) -> str:
    return json.dumps(v) if not isinstance(v, float) else f"{v:g}"


def points(spec: SweepSpec, revision: str) -> list[Point]:
    """Every point of a grid or random sweep (bisect: the endpoints of every bracket, resolved to check
    them; runner.bisect makes the rest), every one resolved: SweepError lists every bad one."""
    out: list[Point] = []
    problems: list[str] = []
    bs = bases(spec)
    n = task_count(spec, bs)  # from the axes' lengths: nothing is made or resolved for a sweep too large
    if n > MAX_TASKS:
        raise SweepError(f"{spec.file}:{spec.lines.get('axes', 1)}: axes: {n} runs (points × variants) is more "
                         f"than {MAX_TASKS}: fewer values, or a random sweep (sampling: random, samples: N)")  # fmt: skip
    grid = grid_values(spec)
    bis = spec.bisect_axis
    for base in bs:
        for row in grid:
            values = {k: v for k, (v, _) in row.items()}
            lines = {k: ln for k, (_, ln) in row.items()}
            ends = [(bis.low, bis.high)] if bis is not None else [(None, None)]
            for lo, hi in ends:
                try:
                    if bis is None:
                        out.append(resolve(spec, base, values, revision, lines))
                    else:
                        group = group_key(base, values)
                        for x in (lo, hi):
                            out.append(resolve(spec, base, {**values, bis.name: x}, revision, lines, group))
                except SweepError as e:
                    problems += e.problems
    if problems:
        raise SweepError(*dict.fromkeys(problems))
    return out


def task_count(spec: SweepSpec, bs: Sequence[Base]) -> int:
    """The runs `points` would plan (points × variants; bisect: both ends of every bracket), counted
    from the axes' lengths without making any point: grid rows (the product of the grid axes' value
    counts, or `samples`) × bracket ends × each base's variants."""
    rows = spec.samples if spec.sampling == "random" else math.prod(len(a.values) for a in spec.grid_axes)
    ends = 2 if spec.bisect_axis is not None else 1
    return sum(rows * ends * len(spec.variants or b.scenario.variants) for b in bs)


def group_key(base: Base, values: dict[str, Any]) -> str:
    """A bisect bracket's identity: base, robot and the other axes' values."""
    return f"{base.scenario.name}/{base.scenario.robot}" + "".join(
        f" {k}={_short(v)}" for k, v in values.items()
    )


def describe(spec: SweepSpec, pts: Sequence[Point]) -> str:
    """One line: what the sweep runs."""
    tasks = sum(len(p.variants(spec.variants)) for p in pts)
    axes = ", ".join(f"{a.name} ({a.kind}{', scale' if a.scale else ''})" for a in spec.axes)
    return f"{spec.name}: {len(pts)} points × variants = {tasks} runs ({spec.mode}; axes {axes})"
