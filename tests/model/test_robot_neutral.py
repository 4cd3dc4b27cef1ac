"""The package knows no robot: no name of toro's joints, bodies, sites or contacts, and not toro's
own name, in hwbc_cli's code (identifiers and string constants; docstrings and comments may cite
the paper's robot). Every robot-specific fact lives in robots/<name>/."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import yaml
from helpers import ROOT

from hwbc_cli.model.spec import ROLES

PACKAGE = ROOT / "hwbc_cli"


def _toro_names() -> set[str]:
    folder = ROOT / "robots" / "toro"
    spec = yaml.safe_load((folder / "robot.yaml").read_text())
    names = {"toro", spec["robot_file"], spec["scene_file"]}
    names |= set(spec["torque_limits"]) | set(spec.get("locked_joints", {})) | set(spec["contacts"])
    names |= {c["frame"] for c in spec["contacts"].values()} | set(spec["frames"].values())
    xml = (folder / spec["robot_file"]).read_text()
    names |= set(re.findall(r'<(?:body|joint|site|geom) name="([^"]+)"', xml))
    return names - set(ROLES)  # the roles are the schema's own names (robot.yaml `frames` keys)


def _code_words(path: Path) -> list[tuple[int, str]]:
    """(line, word) of every identifier and non-docstring string constant of a module."""
    tree = ast.parse(path.read_text())
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    words: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            words += [(node.lineno, w) for w in re.findall(r"[A-Za-z_][A-Za-z0-9_.]*", node.value)]
        elif isinstance(node, ast.Name):
            words.append((node.lineno, node.id))
        elif isinstance(node, ast.Attribute):
            words.append((node.lineno, node.attr))
        elif isinstance(node, ast.arg):
            words.append((node.lineno, node.arg))
    return words


def test_the_toro_names_are_found_where_they_are():
    """The search finds what it looks for: toro's generator is full of them."""
    names = _toro_names()
    assert {"toro", "r_knee_y", "sole_r"} <= names and "hand_r" not in names
    found = {w for _, w in _code_words(ROOT / "robots" / "toro" / "generate.py")} & names
    assert len(found) >= 10, found


def test_no_toro_name_in_the_package_code():
    names = _toro_names()
    hits = [
        f"{p.relative_to(ROOT)}:{line}: {w}"
        for p in sorted(PACKAGE.rglob("*.py"))
        for line, w in _code_words(p)
        if w in names or w.lower() == "toro"
    ]
    assert not hits, hits
