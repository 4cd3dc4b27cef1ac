"""The command line end to end, in a subprocess: the contract of DESIGN.md §10."""

from __future__ import annotations

import json
import os
import re
import subprocess

import pandas as pd
import pytest
from helpers import HWBC, ROOT, hwbc, short_scenario


def test_list_shows_toro():
    res = hwbc("list")
    assert res.returncode == 0, res.stderr
    assert "toro" in res.stdout and "76.40" in res.stdout and "25" in res.stdout


def test_validate_accepts_the_shipped_scenarios():
    res = hwbc("validate", "scenarios/", "scenarios/multi_contact/")
    assert res.returncode == 0, res.stderr
    shipped = [*ROOT.glob("scenarios/*.yaml"), *ROOT.glob("scenarios/multi_contact/*.yaml")]
    assert len(shipped) >= 9  # the five paper scenarios, push_recovery, three multi-contact ones
    assert res.stdout.count(": ok") == len(shipped)


def test_bad_variant_is_exit_2_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    res = hwbc("run", "scenarios/com_step.yaml", "--variant", "int-over-com", "--out", str(out))
    assert res.returncode == 2
    assert "int_over_com, com_over_int, hro" in res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists()


def test_bad_scenario_is_exit_2_with_file_line_and_field(tmp_path):
    bad = short_scenario(
        tmp_path, **{"qp_backend": "qp_backend", "robot: toro": "robot: toro\nsettle_tim: 1"}
    )
    out = tmp_path / "out"
    res = hwbc("run", str(bad), "--out", str(out))
    assert res.returncode == 2
    assert "short.yaml:" in res.stderr and "settle_tim" in res.stderr
    assert not out.exists()


@pytest.mark.slow
def test_run_writes_exactly_the_contract_files_and_compare_reads_them(tmp_path):
    out = tmp_path / "res"
    res = hwbc("run", str(short_scenario(tmp_path)), "--variant", "hro", "--out", str(out))
    assert res.returncode == 0, res.stderr
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert files == [
        ".hwbc-lock",  # the folder's lock (results/lock.py): empty once the run has ended
        "com_step/figure.pdf",
        "com_step/figure.png",
        "com_step/hro/run.json",
        "com_step/hro/timeseries.csv",
        "com_step/summary.csv",
    ]
    assert (out / ".hwbc-lock").read_text() == ""
    info = json.loads((out / "com_step/hro/run.json").read_text())
    assert info["status"] == "ok" and info["variant"] == "hro"
    assert info["scenario"]["duration"] == 1.5 and info["packages"]["pin"] != "missing"
    assert info["ticks"] == 2000 and info["tick_us"]["median"] > 0
    ts = pd.read_csv(out / "com_step/hro/timeseries.csv")
    for col in ("t", "reference", "hand_r_pos_err", "com_pos_err", "F_cmd_sole_r_fz", "F_meas_sole_l_fz",
                "tau_r_knee_y", "qp_status", "tick_us"):  # fmt: skip
        assert col in ts.columns, col
    assert ts["t"].iloc[0] == pytest.approx(-0.5) and ts["t"].iloc[-1] == pytest.approx(1.495)
    # the step of +0.05 m at t = 1 s is in the logged reference
    assert ts.loc[ts["t"] >= 1.0, "reference"].min() == pytest.approx(0.05)
    assert ts.loc[ts["t"] < 1.0, "reference"].abs().max() == 0.0
    summary = pd.read_csv(out / "com_step/summary.csv")
    assert list(summary["quantity"]) == ["hand_r_pos_err", "hand_r_rot_err"]
    assert list(summary.columns) == [
        "scenario", "variant", "quantity", "unit", "peak", "rms", "steady_state", "status", "joint_limits",
    ]  # fmt: skip
    assert list(summary["status"]) == ["ok", "ok"] and summary["joint_limits"].isna().all()  # none touched
    assert info["joint_limits"]["touched"] == {} and info["joint_limits"]["margin_rad"] == 0.02
    assert 0.0 < info["joint_limits"]["closest_rad"]["r_knee_y"] < 1.1  # knee at 1.0 rad, stop at -0.1
    after = ts[ts["t"] >= 0]["hand_r_pos_err"]
    assert summary.loc[0, "peak"] == pytest.approx(after.abs().max(), rel=1e-6)
    cmp = hwbc("compare", str(out), "--format", "md")
    assert cmp.returncode == 0, cmp.stderr
    assert "| com_step | hand_r_pos_err [m] | peak |" in cmp.stdout
    assert "not run" in cmp.stdout  # claims needing the other variants are not faked


@pytest.mark.slow
def test_a_cold_kernel_cache_is_compiled_once_with_a_note(tmp_path):
    """With an empty numba cache (NUMBA_CACHE_DIR takes precedence over the in-tree one), `hwbc run`
    says it compiles, fills the cache, and runs; the second run finds the cache and says nothing."""
    path = short_scenario(tmp_path, **{"variants: [int_over_com, com_over_int, hro]": "variants: [hro]"})
    env = {**os.environ, "COLUMNS": "200", "MPLBACKEND": "Agg", "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    runs = [
        subprocess.run(
            [*HWBC, "run", str(path), "--out", str(tmp_path / f"out{k}")],
            cwd=ROOT, capture_output=True, text=True, env=env, timeout=900,
        )
        for k in range(2)
    ]  # fmt: skip
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr + runs[1].stderr
    assert "compiling the controller's kernels" in runs[0].stderr
    assert "compiling" not in runs[1].stderr
    assert list((tmp_path / "cache").rglob("*.nbi"))


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("run", "--jobs", "0", "scenarios/com_step.yaml"), "hwbc run: Invalid value for '--jobs'"),
        (("run", "--jobs", "two", "scenarios/com_step.yaml"), "hwbc run: Invalid value for '--jobs'"),
        (("run", "--bogus", "scenarios/com_step.yaml"), "hwbc run: No such option: --bogus"),
        (("run",), "hwbc run: Missing argument"),
        (("bench", "--ticks", "5"), "hwbc bench: Invalid value for '--ticks'"),
        (("nosuchcommand",), "hwbc: No such command 'nosuchcommand'"),
    ],
)
def test_a_bad_option_is_one_error_line_with_exit_2(args, expected):
    """typer draws a box of six lines for a usage error; hwbc says it in the one `error:` line that
    every other bad input gets."""
    res = hwbc(*args)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {expected}"), res.stderr
    assert "--help" in lines[0] and "╭" not in res.stderr


def test_the_results_table_is_whole_in_a_log_file(tmp_path):
    """Not a terminal (stdout captured, as in a log): no cell is cut, however long the names."""
    name = "a_scenario_name_well_over_fifteen_characters"
    scenario = short_scenario(tmp_path, **{"name: com_step": f"name: {name}"})
    out = tmp_path / "an_output_folder_with_a_long_name"
    res = hwbc("run", str(scenario), "--variant", "hro", "--out", str(out), env={"COLUMNS": "80"})
    assert res.returncode == 0, res.stderr
    row = next(line for line in res.stdout.splitlines() if "hro" in line)
    assert name in row and str(out / name / "hro") in row and "ok" in row


def test_version_names_the_package_and_the_git_revision():
    from hwbc_cli import __version__

    res = hwbc("--version")
    assert res.returncode == 0, res.stderr
    name, version, rev = res.stdout.split(maxsplit=2)
    assert (name, version) == ("hwbc", __version__)
    assert re.fullmatch(r"\(git ([0-9a-f]{40}(-dirty)?|unknown)\)", rev.strip()), rev
