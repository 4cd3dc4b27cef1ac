"""The installed packages are exactly those of requirements.lock (what `make install` and CI install
from), and the lock covers every dependency pyproject.toml declares."""

from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;\\]+)", re.M)


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _locked() -> dict[str, str]:
    return {_norm(n): v for n, v in _PIN.findall((ROOT / "requirements.lock").read_text())}


def test_every_locked_package_is_installed_at_its_locked_version():
    wrong = {}
    for name, version in _locked().items():
        try:
            have = metadata.version(name)
        except metadata.PackageNotFoundError:
            have = "not installed"
        if have != version:
            wrong[name] = (version, have)
    assert not wrong, f"locked vs installed: {wrong} (run `make install`)"


def test_every_line_has_a_hash():
    text = (ROOT / "requirements.lock").read_text()
    entries = re.split(r"\n(?=[A-Za-z0-9])", text.split("\n", 1)[1] if text.startswith("#") else text)
    pins = [e for e in entries if _PIN.match(e)]
    assert len(pins) == len(_locked()) > 20
    assert all("--hash=sha256:" in e for e in pins)


def test_the_lock_covers_pyprojects_runtime_and_dev_dependencies():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = [*project["dependencies"], *project["optional-dependencies"]["dev"]]
    names = {_norm(re.split(r"[<>=!~\[; ]", d, maxsplit=1)[0]) for d in declared}
    assert names - set(_locked()) == set()
