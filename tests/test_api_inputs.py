"""The API on the inputs a notebook gives it (issue 29, item 15): wrong types are one HwbcError
before anything is written, numpy values work as overrides; open_results checks what compare
checks; a reused pid does not keep a killed run `running`; a zero step leaks no warning; render
refuses a damaged series instead of drawing it."""

from __future__ import annotations

import decimal
import json
import os
import shutil
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, short_scenario

from hwbc_cli import api as hwbc
from hwbc_cli.errors import HwbcError
from hwbc_cli.render.replay import load_run
from hwbc_cli.results.store import process_start, run_status


@pytest.mark.parametrize(
    "call",
    [
        lambda s, o: hwbc.run(123, out=o),
        lambda s, o: hwbc.run(None, out=o),
        lambda s, o: hwbc.run([], out=o),
        lambda s, o: hwbc.run(s, out=123),
        lambda s, o: hwbc.run(s, out=o, jobs="2"),
        lambda s, o: hwbc.run(s, out=o, jobs=0),
        lambda s, o: hwbc.run(s, out=o, jobs=True),
        lambda s, o: hwbc.run(s, out=o, progress="yes"),
        lambda s, o: hwbc.run(s, out=o, variants=[]),
        lambda s, o: hwbc.run(s, out=o, variants=["hro", 3]),
        lambda s, o: hwbc.run(s, out=o, set={1: 2}),
        lambda s, o: hwbc.run(s, out=o, set={"duration": object()}),
        lambda s, o: hwbc.run(s, out=o, set=5),
        lambda s, o: hwbc.load(object()),
        lambda s, o: hwbc.compare(123),
        lambda s, o: hwbc.open_results(123),
    ],
    ids=["run(123)", "run(None)", "run([])", "out=123", "jobs='2'", "jobs=0", "jobs=True", "progress='yes'",
         "variants=[]", "variants=[hro, 3]", "set={1: 2}", "set=object", "set=5", "load(object())", "compare(123)",
         "open_results(123)"],
)  # fmt: skip
def test_wrong_types_are_one_hwbc_error_and_nothing_is_written(tmp_path, call):
    out = tmp_path / "out"
    with pytest.raises(HwbcError) as err:
        call(short_scenario(tmp_path), out)
    assert len(err.value.problems) == 1 and "Traceback" not in str(err.value)
    assert not out.exists()  # no folder, no .hwbc-lock


def test_numpy_and_decimal_values_work_as_overrides(tmp_path):
    s = short_scenario(tmp_path)
    via_numpy = hwbc.load(s, set={"duration": np.float64(2), "controller.gains.K_c": np.linspace(1000, 2000, 3),
                                  "settle_time": decimal.Decimal("0.5")})  # fmt: skip
    plain = hwbc.load(
        s, set={"duration": 2.0, "controller.gains.K_c": [1000.0, 1500.0, 2000.0], "settle_time": 0.5}
    )
    assert via_numpy.to_dict() == plain.to_dict()
    assert hwbc.load(s, set=[("duration", 2.0)]).duration == 2.0


def test_a_string_names_one_variant(tmp_path):
    res = hwbc.run(short_scenario(tmp_path), out=tmp_path / "o", variants="hro")
    assert [r.variant for r in res.runs] == ["hro"] and res.ok


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "r"
    shutil.copytree(ROOT / "results" / "com_step", root / "com_step")
    return root


@pytest.mark.parametrize("damage", ["peak abc", "duplicate row", "alias", "variant link", "run.json list"])
def test_open_results_checks_what_compare_checks(tmp_path, damage):
    root = _copy(tmp_path)
    summary = root / "com_step" / "summary.csv"
    lines = summary.read_text().splitlines()
    if damage == "peak abc":
        cells = lines[1].split(",")
        cells[lines[0].split(",").index("peak")] = "abc"
        summary.write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    elif damage == "duplicate row":
        summary.write_text("\n".join([*lines, lines[1]]) + "\n")
    elif damage == "alias":
        (root / "latest").symlink_to("com_step")
    elif damage == "variant link":
        (tmp_path / "elsewhere").mkdir()
        (tmp_path / "elsewhere" / "run.json").write_text("{}")
        (root / "com_step" / "evil").symlink_to(tmp_path / "elsewhere")
    else:
        (root / "com_step" / "hro" / "run.json").write_text("[1, 2, 3]")
    with pytest.raises(HwbcError):
        hwbc.open_results(root)
    assert len(hwbc.open_results(_copy(tmp_path / "clean")).runs) == 3  # undamaged: as before


def test_a_reused_pid_does_not_keep_a_killed_run_running(tmp_path):
    info = json.loads((ROOT / "results" / "com_step" / "hro" / "run.json").read_text())
    info["status"] = "running"
    began = process_start(1) - 60  # the run began before pid 1's process did: pid 1 is not its writer
    info["started"] = time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(began))
    info["writer"] = {"host": os.uname().nodename, "pid": 1}  # a run.json without process_start
    assert run_status(info)[0] == "interrupted"
    info["writer"]["process_start"] = began  # with it: pid 1's process is another one
    assert run_status(info)[0] == "interrupted"
    info["writer"]["process_start"] = process_start(1)  # the writer itself, still going
    assert run_status(info)[0] == "running"
    info["writer"] = {
        "host": os.uname().nodename,
        "pid": os.getpid(),
        "process_start": process_start(os.getpid()),
    }
    assert run_status(info)[0] == "running"
    info["writer"]["process_start"] -= 3600  # this pid, but another process an hour earlier
    assert run_status(info)[0] == "interrupted"


def test_a_zero_step_warns_nothing_and_draws_no_nan(tmp_path):
    s = hwbc.load(short_scenario(tmp_path), set={"references.com.position.offset": [0, 0, 0]})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy RuntimeWarning fails the test
        res = hwbc.run(s, out=tmp_path / "o", variants=["hro"])
    assert res.ok and np.isfinite(res.summary["peak"]).all()
    assert (tmp_path / "o" / "com_step" / "figure.png").is_file()


@pytest.mark.parametrize("damage", ["nan q", "reversed", "huge base"])
def test_render_refuses_a_damaged_series(tmp_path, damage):
    res = hwbc.run(short_scenario(tmp_path), out=tmp_path / "o", variants=["hro"])
    folder = res["hro"].folder
    ts = res["hro"].timeseries
    load_run(folder)  # undamaged: replayable
    q = next(c for c in ts.columns if c.startswith("q_"))
    if damage == "nan q":
        ts.loc[10:70, q] = np.nan
    elif damage == "reversed":
        ts = ts.iloc[::-1]
    else:
        ts.loc[5, "base_x"] = 1e308
    ts.to_csv(folder / "timeseries.csv", index=False)
    with pytest.raises(HwbcError, match="damaged"):
        load_run(folder)
