"""Strict readers of composed YAML nodes: every error names ``file:line: field.path: msg``.

`compose_file` reads a file (UTF-8, size-limited) into a node tree; `NodeReader` turns nodes into typed
values (mappings with known keys, finite numbers in a `Limits` range, strings from a set of choices, lists
of names, vectors) and names the node's line and field path when a value is not allowed. The robot spec
(model/spec.py, ModelError) and the scenario reader (experiment/scenario.py, ScenarioError) build on it.

A reader with `collect = True` does not stop at the first problem: `attempt` notes it and goes on with a
placeholder, mappings skip bad keys, and `raise_problems` raises them all at once, in file order.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import fields, replace
from pathlib import Path
from typing import Any, NamedTuple, NoReturn, TypeVar

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from hwbc_cli.errors import HwbcError, ScenarioError

_PLAIN_NUMBER_RE = re.compile(r"[-+]?(\d[\d_]*\.?\d*|\.\d+)([eE][-+]?\d+)?\Z")
_TAG = "tag:yaml.org,2002:"
_INDEX_RE = re.compile(r"(\[\d+\])+$")
# A name that becomes a folder or file name (a robot, a scenario, a sweep): a letter or _, then letters,
# digits, _ or -; at most 64 characters.
NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_-]{0,63}\Z")
T = TypeVar("T")
D = TypeVar("D")  # a placeholder's type


def _beside(value: float, limit: float) -> str:
    """value as %g, or with every digit where %g would read like the limit (3600.0000001, not 3600)."""
    return repr(value) if f"{value:g}" == bound(limit) and value != limit else f"{value:g}"


def yaml12_numbers(node: Node) -> Node:
    """The tree with every plain (unquoted) scalar that YAML 1.2 reads as a number but YAML 1.1
    (PyYAML) as a string, such as 2e0 or 1e3, tagged a float: read as the scenario reader reads
    numbers. Quoted strings stay strings."""
    todo = [node]
    while todo:
        n = todo.pop()
        if isinstance(n, ScalarNode):
            if n.tag == _TAG + "str" and n.style is None and _PLAIN_NUMBER_RE.match(n.value):
                n.tag = _TAG + "float"
        elif isinstance(n, SequenceNode):
            todo += n.value
        elif isinstance(n, MappingNode):
            todo += [v for _, v in n.value]
    return node


def bound(x: float) -> str:
    """A bound in a message: an int as written (a seed's 4294967295), a float as %g (1e+06)."""
    return str(x) if isinstance(x, int) else f"{x:g}"


class Limits(NamedTuple):
    """The range of a number: low <= x (low < x if strict) and x <= high; None: no bound that side.
    unit and why go into the error message: `(0 < duration <= 3600 s; at most an hour)`."""

    low: float | None = None
    high: float | None = None
    strict: bool = False
    unit: str = ""
    why: str = ""

    def describe(self, name: str) -> str:
        """The allowed range in words, e.g. `0 < duration <= 3600 s; at most an hour`."""
        lo = "" if self.low is None else f"{bound(self.low)} {'<' if self.strict else '<='} "
        hi = "" if self.high is None else f" <= {bound(self.high)}"
        text = f"{lo}{name}{hi}" + (f" {self.unit}" if self.unit else "")
        return text + (f"; {self.why}" if self.why else "")


def compose_file(
    path: Path, file: str, max_bytes: int, error: type[HwbcError] = ScenarioError
) -> Node | None:
    """The node tree of the YAML file `path` (None if it is empty); `file` is its name in messages.
    Every problem is raised as `error`."""
    try:
        return _compose(path, file, max_bytes)
    except ScenarioError as e:
        if error is ScenarioError:
            raise
        raise error(str(e)) from None


def _compose(path: Path, file: str, max_bytes: int) -> Node | None:
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise ScenarioError(f"{file}: not a file")
        if size > max_bytes:
            raise ScenarioError(f"{file}: {size} bytes is more than the {max_bytes} bytes allowed")
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{file}: no such file") from None
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{file}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise ScenarioError(f"{file}: cannot read: {e.strerror or e}") from None
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = f"{mark.line + 1}:" if mark is not None else ""
        what = "; ".join(x for x in (e.context, e.problem) if x)
        raise ScenarioError(f"{file}:{line} invalid YAML: {what}") from None
    except yaml.reader.ReaderError as e:
        at = text[: e.position].count("\n") + 1
        msg = f"{file}:{at}: invalid YAML: character #x{e.character:04x} is not allowed"
        raise ScenarioError(msg) from None
    except yaml.YAMLError as e:
        raise ScenarioError(f"{file}: invalid YAML: {e}") from None
    except RecursionError:
        raise ScenarioError(f"{file}: invalid YAML: nested too deeply") from None
    return root


SET = "--set"  # the mark of the nodes an override made: their problems read `--set field.path: ...`
_NO_LINE = 1 << 30  # an override's problems sort after the file's
_KEY_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")
_STEP_RE = re.compile(r"\.([A-Za-z_][A-Za-z0-9_-]*)|\[(\d+)\]")


def override_path(path: str) -> list[str | int]:
    """`controller.gains.K_c` -> ["controller", "gains", "K_c"]; `loads[0].mass` -> ["loads", 0, "mass"]."""
    first = _KEY_RE.match(path)
    if first is None:
        raise ScenarioError(
            f"{SET} {path}: expected a field path such as controller.gains.K_c or loads[0].mass"
        )
    steps: list[str | int] = [first.group()]
    at = first.end()
    while at < len(path):
        m = _STEP_RE.match(path, at)
        if m is None:
            raise ScenarioError(
                f"{SET} {path}: expected a field path such as controller.gains.K_c or loads[0].mass "
                f"(at {path[at:]!r})"
            )
        steps.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        at = m.end()
    return steps


def parse_override(text: str) -> tuple[str, str]:
    """`PATH=VALUE` -> (PATH, VALUE); VALUE is YAML (`[1000, 1000, 2000]`, `4`, `pyramid`)."""
    path, eq, value = text.partition("=")
    path = path.strip()
    if not eq or not path:
        raise ScenarioError(
            f"{SET} {text}: expected PATH=VALUE, e.g. --set controller.gains.K_c=[1000,1000,2000]"
        )
    override_path(path)
    return path, value.strip()


def _marked(node: Node) -> Node:
    """node and everything below it marked as made by --set (see NodeReader.fail)."""
    for n in (node, *(_children(node))):
        n.start_mark = n.end_mark = yaml.Mark(SET, 0, _NO_LINE, 0, None, None)
    return node


def _children(node: Node) -> list[Node]:
    if isinstance(node, MappingNode):
        return [x for k, v in node.value for x in (k, *_children(k), v, *_children(v))]
    if isinstance(node, SequenceNode):
        return [x for v in node.value for x in (v, *_children(v))]
    return []


def _value_node(path: str, value: str) -> Node:
    try:
        node = yaml.compose(value, Loader=yaml.SafeLoader)
    except yaml.YAMLError as e:
        what = "; ".join(x for x in (getattr(e, "context", None), getattr(e, "problem", None)) if x) or str(e)
        raise ScenarioError(f"{SET} {path}: invalid YAML value {value!r}: {what}") from None
    if node is None:  # `--set duration=`: YAML's empty document
        node = ScalarNode(_TAG + "null", "")
    return _marked(node)


def apply_overrides(root: Node | None, overrides: Sequence[tuple[str, str]]) -> Node:
    """The scenario tree with each (PATH, VALUE) set, in order: a mapping key is replaced or added
    (missing mappings on the way are made), a list item must exist. The new nodes are marked, so a
    reader names them as `--set PATH` in its messages; what they may hold is the reader's business
    (the same schema as the file's)."""
    if root is None:
        root = MappingNode(_TAG + "map", [])
    for path, value in overrides:
        steps = override_path(path)
        node: Node = root
        for i, step in enumerate(steps):
            last = i == len(steps) - 1
            where = _show_path(steps[: i + 1])
            if isinstance(step, int):
                if not isinstance(node, SequenceNode):
                    raise ScenarioError(
                        f"{SET} {path}: {_show_path(steps[:i])} is not a list in the scenario"
                    )
                if step >= len(node.value):
                    n = len(node.value)
                    raise ScenarioError(
                        f"{SET} {path}: {where}: the scenario's list has {n} item{'s' * (n != 1)}"
                        + (f" (index 0 .. {n - 1})" if n else "")
                    )
                if last:
                    node.value[step] = _value_node(path, value)
                node = node.value[step]
                continue
            if not isinstance(node, MappingNode):
                raise ScenarioError(
                    f"{SET} {path}: {_show_path(steps[:i]) or '(top level)'} is not a mapping"
                )
            entry = next(
                (kv for kv in node.value if isinstance(kv[0], ScalarNode) and kv[0].value == step), None
            )
            if last:
                new = _value_node(path, value)
                if entry is None:
                    node.value.append((_marked(ScalarNode(_TAG + "str", step)), new))
                else:
                    node.value[node.value.index(entry)] = (entry[0], new)
            elif entry is None:
                child = _marked(MappingNode(_TAG + "map", []))
                node.value.append((_marked(ScalarNode(_TAG + "str", step)), child))
                node = child
            else:
                node = entry[1]
    return root


def _show_path(steps: Sequence[str | int]) -> str:
    out = ""
    for s in steps:
        out = join(out, s)
    return out


def join(path: str, key: str | int) -> str:
    """The field path of `key` (a mapping key or a list index) under `path`: a.b, a[0]."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def field_name(path: str) -> str:
    """The last name of a field path, without list indices: references.com.position.offset[2] -> offset."""
    return _INDEX_RE.sub("", path).rsplit(".", 1)[-1]


def _own_format(node: Node, allowed: Sequence[str]) -> bool:
    """Whether a file's top node looks like hwbc's own format: a mapping with at least one allowed key
    written in the file (not made by --set). Only then do messages quote its keys and values: the
    content of another file (a sweep or a robot.yaml pointing at /etc/shadow) is never echoed."""
    if not isinstance(node, MappingNode):
        return False
    written = [k for k, _ in node.value if k.start_mark.name != SET]
    return not written or any(isinstance(k, ScalarNode) and k.value in allowed for k in written)


_KINDS = {"null": "null", "bool": "a boolean", "int": "an integer", "float": "a number", "str": "a string"}


def _kind(node: Node) -> str:
    """What a node is, without its value: a mapping, a list, a string, null..."""
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    kind = node.tag.removeprefix(_TAG)
    return _KINDS.get(kind, "a value tagged " + node.tag)


def show(node: Node) -> str:
    """How a node looks in an error message."""
    if not isinstance(node, ScalarNode) or node.tag == _TAG + "null":
        return _kind(node)
    text = node.value if len(node.value) <= 40 else node.value[:37] + "..."
    return f"{_kind(node)} {text!r}"


class NodeReader:
    """Walks a composed node tree; every node keeps its line for the error message."""

    error: type[HwbcError] = ScenarioError  # what fail() raises
    collect = False  # True: note every problem and go on (see the module docstring); False: stop at the first
    with_lines = True  # messages name the line (False for a tree made from a Python dict)
    kind = "hwbc"  # the file's kind in words: "scenario", "robot", "sweep"

    def __init__(self, file: str) -> None:
        self.file = file
        self.problems: list[tuple[tuple[int, int], str]] = []  # ((line, column), message) noted so far
        self._at = (0, 0)  # where the last fail() was

    def fail(self, node: Node, path: str, msg: str) -> NoReturn:
        self._at = (node.start_mark.line + 1, node.start_mark.column)
        field = path or "(top level)"
        if node.start_mark.name == SET:  # a value from the command line (apply_overrides)
            raise self.error(f"{SET} {field}: {msg}")
        if not self.with_lines:  # a tree made from a dict: its line numbers mean nothing to a user
            raise self.error(f"{self.file}: {field}: {msg}")
        raise self.error(f"{self.file}:{self._at[0]}: {field}: {msg}")

    def note(self, node: Node, path: str, msg: str, last_on_line: bool = False) -> None:
        """A problem that does not stop the reader if it collects (fail() if it does not). last_on_line:
        it sorts after the others of its line (a missing key of a mapping, after its bad keys)."""
        try:
            self.fail(node, path, msg)
        except self.error as e:
            if not self.collect:
                raise
            at = (self._at[0], 1 << 30) if last_on_line else self._at
            self.problems += [(at, p) for p in e.problems]

    def attempt(self, default: D, read: Callable[..., T], *args: Any, **kwargs: Any) -> T | D:
        """read(*args, **kwargs); if the reader collects, a problem in it is noted and `default` returned."""
        if not self.collect:
            return read(*args, **kwargs)
        try:
            return read(*args, **kwargs)
        except self.error as e:
            self.problems += [(self._at, p) for p in e.problems]
            return default

    def raise_problems(self) -> None:
        """Every problem noted so far, in file order (line, then column), as one error."""
        if self.problems:
            raise self.error(*(msg for _, msg in sorted(self.problems, key=lambda p: p[0])))

    # -- typed leaves --------------------------------------------------------------------------------------
    def mapping(
        self, node: Node, path: str, allowed: Sequence[str], required: Sequence[str] = (), what: str = "key"
    ) -> dict[str, Node]:
        """The entries with allowed keys; a bad key is a problem (skipped if the reader collects), and so
        is a missing required key (then absent from the result)."""
        if not path and self.with_lines and not _own_format(node, allowed):
            got = "a mapping with none of them" if isinstance(node, MappingNode) else _kind(node)
            self.fail(node, path, f"not a {self.kind} file: expected a mapping with keys such as "
                      f"{', '.join(allowed[:4])}, got {got} (nothing of it is shown: it may be anyone's file)")  # fmt: skip
        if not isinstance(node, MappingNode):
            self.fail(node, path, f"expected a mapping with keys {', '.join(allowed)}, got {show(node)}")
        out: dict[str, Node] = {}
        for k, v in node.value:
            if not (isinstance(k, ScalarNode) and k.tag == _TAG + "str"):
                self.note(k, path, f"keys must be plain strings ({', '.join(allowed)}), got {show(k)}")
            elif k.value not in allowed:
                self.note(k, join(path, k.value), f"unknown {what}; allowed: {', '.join(allowed)}")
            elif k.value in out:
                self.note(k, join(path, k.value), "duplicate key")
            else:
                out[k.value] = v
        for key in required:
            if key not in out:
                self.note(node, join(path, key), f"required {what} missing", last_on_line=True)
        return out

    def number(
        self,
        node: Node,
        path: str,
        low: float | None = None,
        strict: bool = False,
        high: float | None = None,
        *,
        unit: str = "",
        why: str = "",
    ) -> float:
        """A finite float; with `low`, value >= low (or > low if strict); with `high`, value <= high.
        The message of a value out of range names the whole range (with unit and why, if given)."""
        value = math.nan
        if isinstance(node, ScalarNode) and node.tag in (_TAG + "int", _TAG + "float"):
            try:
                value = float(yaml.constructor.SafeConstructor().construct_object(node))
            except (ValueError, OverflowError, TypeError, yaml.YAMLError):
                self.fail(node, path, f"{show(node)} is not a usable number")
        elif (
            isinstance(node, ScalarNode)
            and node.tag == _TAG + "str"
            and node.style is None
            and _PLAIN_NUMBER_RE.match(node.value)
        ):
            value = float(node.value)
        else:
            self.fail(node, path, f"expected a number, got {show(node)}")
        if not math.isfinite(value):
            self.fail(node, path, f"{node.value!r} must be a finite number")
        limits = Limits(low, high, strict, unit, why)
        allowed = ""
        if unit or why or (low is not None and high is not None):
            allowed = f" ({limits.describe(field_name(path))})"
        if low is not None and (value < low or (strict and value == low)):
            self.fail(
                node, path, f"{_beside(value, low)} must be {'>' if strict else '>='} {bound(low)}{allowed}"
            )
        if high is not None and value > high:
            self.fail(node, path, f"{_beside(value, high)} must be <= {bound(high)}{allowed}")
        return value

    def within(self, node: Node, path: str, limits: Limits) -> float:
        """A finite float in `limits`."""
        return self.number(
            node, path, limits.low, limits.strict, limits.high, unit=limits.unit, why=limits.why
        )

    def string(self, node: Node, path: str, choices: Sequence[str] | None = None) -> str:
        allowed = f" (one of {', '.join(choices)})" if choices is not None else ""
        if not (isinstance(node, ScalarNode) and node.tag == _TAG + "str"):
            self.fail(node, path, f"expected a string{allowed}, got {show(node)}")
        if choices is not None and node.value not in choices:
            shown = node.value if len(node.value) <= 40 else node.value[:37] + "..."
            self.fail(node, path, f"{shown!r} is not one of {', '.join(choices) or '(none available)'}")
        return node.value

    def sequence(self, node: Node, path: str, what: str) -> list[Node]:
        if not isinstance(node, SequenceNode):
            self.fail(node, path, f"expected a list of {what}, got {show(node)}")
        return node.value

    def names(self, node: Node, path: str, choices: Sequence[str]) -> tuple[str, ...]:
        """A non-empty list of distinct names from `choices` (if the reader collects, the good ones)."""
        items = self.sequence(node, path, f"names from {', '.join(choices)}")
        if not items:
            self.fail(node, path, f"must not be empty; choose from {', '.join(choices)}")
        out: list[str] = []
        for i, item in enumerate(items):
            name = self.attempt(None, self.string, item, join(path, i), choices)
            if name in out:
                self.note(item, join(path, i), f"{name!r} is listed twice")
            elif name is not None:
                out.append(name)
        return tuple(out)

    def vector(
        self,
        node: Node,
        path: str,
        n: int,
        low: float | None = None,
        strict: bool = False,
        unit: bool = False,
        high: float | None = None,
        limits: Limits | None = None,
        min_norm: float = 1e-9,
    ) -> tuple[float, ...]:
        """n finite numbers, each in `limits` (default: low, strict, high); with unit, scaled to length 1
        (the length must be at least min_norm)."""
        lim = limits if limits is not None else Limits(low, high, strict)
        items = self.sequence(node, path, f"{n} numbers")
        if len(items) != n:
            self.fail(node, path, f"expected {n} numbers, got {len(items)}")
        noted = len(self.problems)
        v = tuple(self.attempt(0.0, self.within, x, join(path, i), lim) for i, x in enumerate(items))
        if unit and len(self.problems) == noted:
            norm = math.hypot(*v)  # neither overflows nor underflows, unlike sqrt(sum(x*x))
            if norm < min_norm:
                self.fail(
                    node, path, f"must be a non-zero vector (length >= {min_norm:g}), got length {norm:g}"
                )
            v = tuple(x / norm for x in v)
        return v

    def overrides(self, node: Node, path: str, base: Any, limits: Callable[[str], Limits]) -> Any:
        """replace(base, ...) (base: a dataclass instance) with values shaped like base's fields, each
        number in limits(field name)."""
        names = [f.name for f in fields(base)]
        changes: dict[str, Any] = {}
        for key, v in self.mapping(node, path, names).items():
            default = getattr(base, key)
            if isinstance(default, tuple):
                changes[key] = self.attempt(
                    default, self.vector, v, join(path, key), len(default), limits=limits(key)
                )
            else:
                changes[key] = self.attempt(default, self.within, v, join(path, key), limits(key))
        return replace(base, **changes)
