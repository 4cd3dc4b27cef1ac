"""The Python API (hwbc_cli/api.py): the example of docs/api.md runs as written; results read back
equal the files the runs wrote; bad input raises before anything is written."""

from __future__ import annotations

import json
import re
import shutil

import pandas as pd
import pytest
import yaml
from helpers import ROOT

from hwbc_cli import api as hwbc
from hwbc_cli.errors import HwbcError, ScenarioError


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A folder with the paper's scenarios, as a user's checkout has them; runs/ lands here."""
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_documented_example_runs(workdir, capsys):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), re.S)
    assert len(blocks) == 1
    namespace: dict = {}
    exec(compile(blocks[0], "docs/api.md", "exec"), namespace)
    res, base, change = namespace["res"], namespace["base"], namespace["change"]
    assert res.ok and base.ok and res.folder != base.folder
    assert res.folder.parent == workdir / "runs" or res.folder.parent == hwbc.RUNS_ROOT
    run = res["int_over_com"]
    assert run.provenance["overrides"] == ["controller.gains.K_c=[1000, 1000, 2000]", "duration=3"]
    assert run.info["scenario"]["controller"]["gains"]["K_c"] == [1000.0, 1000.0, 2000.0]
    # 1 s before the step + 3 s after, logged every 10 ms, plus the settling phase
    ts = run.timeseries
    assert ts["t"].max() == pytest.approx(3.0, abs=0.011)
    # a softer CoM stiffness changes the errors: the comparison flags at least one of them
    metrics = change[change["kind"] == "metric"]
    assert len(metrics) == 2 * 3 and metrics["flagged"].any()
    row = metrics.iloc[0]
    assert row["rel_change"] == pytest.approx((row["new"] - row["old"]) / abs(row["old"]))
    assert change[change["kind"] == "scenario"]["note"].str.contains("controller.gains.K_c").all()
    assert "Results(" in capsys.readouterr().out


def test_summary_and_timeseries_equal_the_files(workdir):
    res = hwbc.run("scenarios/com_step.yaml", variants=["hro"], set={"duration": 1.5}, out="a")
    on_disk = pd.read_csv(workdir / "a" / "com_step" / "summary.csv")
    pd.testing.assert_frame_equal(
        res.summary.drop(columns="joint_limits"), on_disk.drop(columns="joint_limits"), check_exact=True
    )
    ts = res["hro"].timeseries
    assert len(ts) == json.loads((workdir / "a/com_step/hro/run.json").read_text())["timeseries_rows"]
    assert res["com_step", "hro"] is res["hro"]
    with pytest.raises(KeyError, match="int_over_com: no such run"):
        _ = res["int_over_com"]


def test_a_scenario_from_a_dict_runs_like_its_file(workdir):
    data = yaml.safe_load((workdir / "scenarios/com_step.yaml").read_text())
    data.update(name="from_dict", duration=1.5)
    res = hwbc.run(data, variants=["int_over_com"], out="d")
    assert res.ok and res["int_over_com"].info["scenario_file"] == "<dict>"
    same = hwbc.run("scenarios/com_step.yaml", variants=["int_over_com"], set={"duration": 1.5}, out="f")
    a = res.summary.drop(columns="scenario")
    b = same.summary.drop(columns="scenario")
    pd.testing.assert_frame_equal(a, b, check_exact=True)  # the same physics, bit for bit


def test_bad_input_raises_before_anything_is_written(workdir):
    with pytest.raises(ScenarioError, match=r"--set controller.gains.K_c: expected 3 numbers, got 2"):
        hwbc.run("scenarios/com_step.yaml", set={"controller.gains.K_c": [1, 2]}, out="x")
    with pytest.raises(HwbcError, match="unknown variant|not one of|no variant"):
        hwbc.run("scenarios/com_step.yaml", variants=["nope"], out="x")
    with pytest.raises(HwbcError, match="a folder holds several scenarios; use load_all"):
        hwbc.load("scenarios")
    assert not (workdir / "x").exists() and not (workdir / "runs").exists()


def test_open_results_reads_the_committed_reference_folder():
    res = hwbc.open_results(ROOT / "results")
    assert len(res) == 15 and res.ok
    claims = res.claims
    assert len(claims) == 9 and set(claims["verdict"]) == {"held"}
    assert (claims["ratio"] >= claims["low"]).all() and (claims["ratio"] <= claims["high"]).all()
    with pytest.raises(KeyError, match="several scenarios ran it"):
        _ = res["hro"]


def test_a_committed_folder_has_no_time_series_and_says_so(tmp_path):
    """As a fresh clone has it: run.json without timeseries.csv (make reproduce-figures writes them)."""
    (tmp_path / "com_step" / "hro").mkdir(parents=True)
    shutil.copy(ROOT / "results" / "com_step" / "hro" / "run.json", tmp_path / "com_step" / "hro")
    run = hwbc.open_results(tmp_path)["hro"]
    assert run.status == "ok" and run.provenance["scenario_hash"]
    with pytest.raises(HwbcError, match="no time series"):
        _ = run.timeseries


def test_fresh_folders_never_collide(tmp_path):
    a = hwbc.fresh_folder(tmp_path)
    a.mkdir()
    b = hwbc.fresh_folder(tmp_path)
    assert a != b and not b.exists()
