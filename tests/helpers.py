"""Helpers several test packages share: the command line in a subprocess, a short scenario, fuzz values."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parent.parent
HWBC = [sys.executable, "-m", "hwbc_cli"]


def hwbc(*args: str, cwd: Path = ROOT, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "COLUMNS": "200", "MPLBACKEND": "Agg", **(env or {})}
    return subprocess.run([*HWBC, *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=900)


# A small sweep of com_step (hro only, 2 s after 0.5 s of settling); VALUES: the K_c scales.
SMALL_SWEEP = """name: small
scenarios: [scenarios/com_step.yaml]
variants: [hro]
set: {duration: 2.0, settle_time: 0.5, references.com.position.time: 0.5}
axes:
  - {path: controller.gains.K_c, name: K_c_scale, scale: true, values: VALUES}
"""


def stop_processes(procs: list[subprocess.Popen]) -> None:
    """SIGTERM to each still running (the last started first), then wait; SIGKILL after 20 s."""
    for p in reversed(procs):
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in reversed(procs):
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def short_scenario(tmp_path: Path, name: str = "short.yaml", **overrides: str) -> Path:
    """scenarios/com_step.yaml cut to 0.5 s settling and 1.5 s, with text replacements old=new."""
    text = (ROOT / "scenarios" / "com_step.yaml").read_text()
    text = text.replace("duration: 8.0", "duration: 1.5").replace("settle_time: 2.0", "settle_time: 0.5")
    for old, new in overrides.items():
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


# Any YAML-like value: what the fuzz tests put into scenario files.
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True),
    st.text(max_size=20),
    st.sampled_from(["hro", "com", "hand_r", "step", "ramped_sine", "toro", "minibot"]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
    max_leaves=8,
)


def copy_robot(root: Path, name: str, sites: dict[str, str] | None = None) -> Path:
    """robots/toro copied to root/<name> (physics unchanged); sites: MJCF site renames old=new, which
    robot.yaml follows. Returns root, a robots folder that also holds toro itself."""
    import shutil

    if not (root / "toro").exists():
        shutil.copytree(ROOT / "robots" / "toro", root / "toro")
    folder = root / name
    if name != "toro":
        shutil.copytree(ROOT / "robots" / "toro", folder)
    spec = (folder / "robot.yaml").read_text().replace("name: toro", f"name: {name}")
    xml = (folder / "toro.xml").read_text()
    for old, new in (sites or {}).items():
        xml = xml.replace(f'site name="{old}"', f'site name="{new}"')
        spec = spec.replace(f": {old}\n", f": {new}\n").replace(f"frame: {old},", f"frame: {new},")
    (folder / "toro.xml").write_text(xml)
    (folder / "robot.yaml").write_text(spec)
    return root
