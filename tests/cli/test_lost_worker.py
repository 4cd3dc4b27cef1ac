"""A pool process killed by the OOM killer (SIGKILL) breaks the process pool: every run of the batch
used to read `error: BrokenProcessPool` although the others finished `ok` on disk (issue 29, item
12). Each run is reported from what it wrote: the finished one `ok`, the killed one `interrupted`."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from helpers import ROOT, short_scenario


def _info(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def test_a_killed_pool_process_breaks_only_its_own_run(tmp_path):
    # both run at once: the quick one still simulates when the slow one's process is killed
    quick = short_scenario(
        tmp_path, "quick.yaml", **{"name: com_step": "name: quick", "duration: 1.5": "duration: 20"}
    )
    slow = short_scenario(
        tmp_path, "slow.yaml", **{"name: com_step": "name: slow", "duration: 1.5": "duration: 600"}
    )
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "hwbc_cli", "run", str(slow), str(quick), "--variant", "hro", "--jobs", "2",
           "--out", str(out), "--json", "-q"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:  # both simulate
            s, q = _info(out / "slow" / "hro" / "run.json"), _info(out / "quick" / "hro" / "run.json")
            if s and s.get("status") == "running" and q and q.get("status") == "running":
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        else:
            raise AssertionError("the runs did not start in time")
        os.kill(int(s["writer"]["pid"]), signal.SIGKILL)  # what the OOM killer does
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 1, stderr
    runs = {r["scenario"]: r for r in json.loads(stdout)["runs"]}
    assert runs["quick"]["status"] == "ok", runs  # it went on and finished, as on disk
    assert runs["slow"]["status"] == "interrupted", runs
    assert "ended without recording an outcome" in runs["slow"]["reason"]
    assert "BrokenProcessPool" not in runs["quick"]["reason"]
    assert _info(out / "quick" / "hro" / "run.json")["status"] == "ok"
    assert (out / "quick" / "summary.csv").is_file()
