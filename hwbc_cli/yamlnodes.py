"""Strict readers of composed YAML nodes: every error names ``file:line: field.path: msg``.

`compose_file` reads a file (UTF-8, size-limited) into a node tree; `NodeReader` turns nodes into typed
values (mappings with known keys, finite numbers, strings from a set of choices, lists of names, vectors)
and names the node's line and field path when a value is not allowed. The robot spec (model/spec.py,
ModelError) and the scenario reader (experiment/scenario.py, ScenarioError) build on it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import fields, replace
from pathlib import Path
from typing import Any, NoReturn

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from hwbc_cli.errors import HwbcError, ScenarioError

_PLAIN_NUMBER_RE = re.compile(r"[-+]?(\d[\d_]*\.?\d*|\.\d+)([eE][-+]?\d+)?\Z")
_TAG = "tag:yaml.org,2002:"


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


def join(path: str, key: str | int) -> str:
    """The field path of `key` (a mapping key or a list index) under `path`: a.b, a[0]."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def show(node: Node) -> str:
    """How a node looks in an error message."""
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    text = node.value if len(node.value) <= 40 else node.value[:37] + "..."
    kind = node.tag.removeprefix(_TAG)
    names = {"null": "null", "bool": "a boolean", "int": "an integer", "float": "a number", "str": "a string"}
    return f"{names.get(kind, 'a value tagged ' + node.tag)} {text!r}" if kind != "null" else "null"


class NodeReader:
    """Walks a composed node tree; every node keeps its line for the error message."""

    error: type[HwbcError] = ScenarioError  # what fail() raises

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, node: Node, path: str, msg: str) -> NoReturn:
        raise self.error(f"{self.file}:{node.start_mark.line + 1}: {path or '(top level)'}: {msg}")

    # -- typed leaves --------------------------------------------------------------------------------------
    def mapping(
        self, node: Node, path: str, allowed: Sequence[str], required: Sequence[str] = (), what: str = "key"
    ) -> dict[str, Node]:
        if not isinstance(node, MappingNode):
            self.fail(node, path, f"expected a mapping with keys {', '.join(allowed)}, got {show(node)}")
        out: dict[str, Node] = {}
        for k, v in node.value:
            if not (isinstance(k, ScalarNode) and k.tag == _TAG + "str"):
                self.fail(k, path, f"keys must be plain strings ({', '.join(allowed)}), got {show(k)}")
            if k.value not in allowed:
                self.fail(k, join(path, k.value), f"unknown {what}; allowed: {', '.join(allowed)}")
            if k.value in out:
                self.fail(k, join(path, k.value), "duplicate key")
            out[k.value] = v
        for key in required:
            if key not in out:
                self.fail(node, join(path, key), f"required {what} missing")
        return out

    def number(
        self, node: Node, path: str, low: float | None = None, strict: bool = False, high: float | None = None
    ) -> float:
        """A finite float; with `low`, value >= low (or > low if strict); with `high`, value <= high."""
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
        if low is not None and (value < low or (strict and value == low)):
            self.fail(node, path, f"{value:g} must be {'>' if strict else '>='} {low:g}")
        if high is not None and value > high:
            self.fail(node, path, f"{value:g} must be <= {high:g}")
        return value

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
        """A non-empty list of distinct names from `choices`."""
        items = self.sequence(node, path, f"names from {', '.join(choices)}")
        if not items:
            self.fail(node, path, f"must not be empty; choose from {', '.join(choices)}")
        out: list[str] = []
        for i, item in enumerate(items):
            name = self.string(item, join(path, i), choices)
            if name in out:
                self.fail(item, join(path, i), f"{name!r} is listed twice")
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
    ) -> tuple[float, ...]:
        items = self.sequence(node, path, f"{n} numbers")
        if len(items) != n:
            self.fail(node, path, f"expected {n} numbers, got {len(items)}")
        v = tuple(self.number(x, join(path, i), low, strict, high) for i, x in enumerate(items))
        if unit:
            norm = math.sqrt(sum(x * x for x in v))
            if norm < 1e-9:
                self.fail(node, path, "must be a non-zero vector")
            v = tuple(x / norm for x in v)
        return v

    def overrides(
        self,
        node: Node,
        path: str,
        base: Any,  # a dataclass instance
        strict: Any,
        high: float | None = None,
    ) -> Any:
        """replace(base, ...) with values shaped like base's fields, all >= 0 (> 0 if strict(name)), <= high."""
        names = [f.name for f in fields(base)]
        changes: dict[str, Any] = {}
        for key, v in self.mapping(node, path, names).items():
            default = getattr(base, key)
            if isinstance(default, tuple):
                changes[key] = self.vector(v, join(path, key), len(default), 0.0, strict(key), high=high)
            else:
                changes[key] = self.number(v, join(path, key), 0.0, strict(key), high)
        return replace(base, **changes)
