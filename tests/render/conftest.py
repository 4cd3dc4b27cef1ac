"""Short runs for the render tests: a CoM step at 0.3 s in a 1 s scenario, every variant, made once
per session with the library (the results folder `hwbc run` writes), and whether a GL backend exists."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import short_scenario

from hwbc_cli.experiment.scenario import load_scenarios
from hwbc_cli.run.base import run_batch

STEP_AT = 0.3  # s: the CoM step of the test scenario
DURATION = 1.0  # s after t = 0


@pytest.fixture(scope="session")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A results folder with com_step (1 s, the CoM +5 cm at 0.3 s, 0.5 s settling) for all three variants."""
    root = tmp_path_factory.mktemp("render")
    path = short_scenario(
        root, **{"duration: 1.5": f"duration: {DURATION}", "time: 1.0, offset": f"time: {STEP_AT}, offset"}
    )
    scenarios = load_scenarios([path])
    records = run_batch([(s, v) for s in scenarios for v in s.variants], root / "results", executor=2)
    assert [r.status for r in records] == ["ok"] * 3, records
    return root / "results"


@pytest.fixture(scope="session")
def run_dir(results: Path) -> Path:
    return results / "com_step" / "int_over_com"


@pytest.fixture(scope="session")
def gl_backend() -> str:
    """MUJOCO_GL as `hwbc render` uses it, or skip: no backend can create a context on this machine."""
    backend = os.environ.get("MUJOCO_GL", "egl")
    code = "import mujoco; mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8).close()"
    proc = subprocess.run([sys.executable, "-c", code], env={**os.environ, "MUJOCO_GL": backend},
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        pytest.skip(f"no OpenGL backend for offscreen rendering (MUJOCO_GL={backend}): {last}")
    return backend
