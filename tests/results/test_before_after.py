"""`hwbc compare OLD NEW` (issue 16): two results folders side by side. Each case copies the
committed results/ twice, edits NEW in one known way and checks that exactly that difference is
reported, flagged and gated on by --check, in every format.

In com_step/summary.csv line 2 is int_over_com hand_r_pos_err (line 1 is the header): peak
0.000934735837, rms 0.000168148173, steady_state 4.14931133e-09; lines 6 and 7 are hro.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pandas as pd
import pytest
from helpers import ROOT, hwbc
from test_compare_output import copy_results, documented_columns, edit_run, fell, not_held, set_cell

from hwbc_cli.results.compare import DIFF_COLUMNS

N_VALUES = 90  # TORO's committed results: 5 scenarios × 3 variants × 2 quantities × 3 statistics
N_CLAIMS = 9


@pytest.fixture
def folders(tmp_path: Path) -> tuple[Path, Path]:
    return copy_results(tmp_path, "old"), copy_results(tmp_path, "new")


def diff_csv(old: Path, new: Path, *extra: str, code: int = 0) -> pd.DataFrame:
    res = hwbc("compare", str(old), str(new), "--format", "csv", *extra)
    assert res.returncode == code, res.stderr
    return pd.read_csv(io.StringIO(res.stdout))


def rows(df: pd.DataFrame, kind: str) -> pd.DataFrame:
    return df[df["kind"] == kind]


def test_identical_folders_differ_in_nothing_in_every_format(folders):
    old, new = folders
    df = diff_csv(old, new, "--check")
    assert list(df.columns) == documented_columns("## Two folders: before/after") == list(DIFF_COLUMNS)
    assert len(rows(df, "metric")) == N_VALUES and len(rows(df, "claim")) == N_CLAIMS
    assert not df["flagged"].any() and set(df["present"]) == {"both"}
    assert (rows(df, "metric")["change"] == 0).all() and (
        rows(df, "metric")["old"] == rows(df, "metric")["new"]
    ).all()
    assert set(rows(df, "scenario")["note"]) == {"same configuration, code and packages"}
    for fmt in ("table", "md", "json"):
        res = hwbc("compare", str(old), str(new), "--format", fmt, "--check")
        assert res.returncode == 0 and res.stderr == "", (fmt, res.stderr)
        assert "0 of 90 values changed beyond the tolerance" in res.stdout or fmt == "json"


def test_one_changed_value_is_exactly_the_one_flagged_row_with_its_relative_change(folders):
    old, new = folders
    set_cell(new, "com_step", 2, "rms", "0.0003")
    df = diff_csv(old, new)
    flagged = df[df["flagged"]]
    assert len(flagged) == 1
    row = flagged.iloc[0]
    assert (row["kind"], row["scenario"], row["variant"], row["quantity"], row["statistic"]) == (
        "metric", "com_step", "int_over_com", "hand_r_pos_err", "rms",
    )  # fmt: skip
    assert (row["old"], row["new"]) == (0.000168148173, 0.0003)
    assert row["change"] == pytest.approx(0.0003 - 0.000168148173, rel=1e-12)
    assert row["rel_change"] == pytest.approx(
        (0.0003 - 0.000168148173) / 0.000168148173, rel=1e-12
    )  # +78.4 %
    assert row["note"] == "beyond the tolerance" and row["present"] == "both"
    res = hwbc("compare", str(old), str(new), "--check", "--format", "md")
    assert res.returncode == 1
    assert res.stderr.splitlines() == [
        "error: com_step int_over_com hand_r_pos_err rms: 0.0001681 → 0.0003 (+78.4 %): beyond the tolerance"
    ]
    assert "1 of 90 values changed beyond the tolerance, 0 claims newly not held" in res.stdout
    assert "| com_step | int_over_com | hand_r_pos_err [m] | rms | 0.000168 | 0.0003 |" in res.stdout
    assert res.stdout.count("CHANGED") == 1
    # a larger tolerance accepts it
    loose = hwbc("compare", str(old), str(new), "--check", "--tolerance", "0.8", "--format", "csv")
    assert loose.returncode == 0 and loose.stderr == ""


def test_the_floor_keeps_a_settled_runs_residual_from_being_flagged(folders):
    """steady_state 4.1e-9 m → 5.0e-7 m is +12 000 %, but 0.50 µm: below the default floor of 1 µm."""
    old, new = folders
    set_cell(new, "com_step", 2, "steady_state", "5.0e-07")
    df = diff_csv(old, new, "--check")
    assert not df["flagged"].any()
    row = df[
        (df["variant"] == "int_over_com")
        & (df["statistic"] == "steady_state")
        & (df["scenario"] == "com_step")
    ]
    assert row.iloc[0]["rel_change"] == pytest.approx(5.0e-7 / 4.14931133e-09 - 1)
    strict = diff_csv(old, new, "--check", "--floor", "1e-7", code=1)
    assert strict["flagged"].sum() == 1


def test_a_claim_that_flips_to_not_held_stands_out_and_fails_check(folders):
    old, new = folders
    not_held(new)
    df = diff_csv(old, new, "--check", code=1)
    claims = rows(df, "claim")
    flipped = claims[claims["flagged"]]
    assert len(flipped) == 1
    c = flipped.iloc[0]
    assert c["claim"].startswith("Int-over-CoM: right-hand position error significantly smaller")
    assert (c["verdict_old"], c["verdict_new"], c["note"]) == ("held", "NOT held", "FLIPPED: held → NOT held")
    assert c["new"] == pytest.approx(0.005 / 0.00701905091)
    assert rows(df, "metric")["flagged"].sum() == 1  # the peak itself
    md = hwbc("compare", str(old), str(new), "--format", "md", "--check")
    assert md.returncode == 1 and "FLIPPED: held → NOT held" in md.stdout
    assert "1 claim newly not held" in md.stdout
    assert sum("FLIPPED: held → NOT held (ratio 0.133 → 0.712)" in ln for ln in md.stderr.splitlines()) == 1
    # the other way round the claim is held again: shown, not flagged (only the value is)
    back = diff_csv(new, old, code=0)
    c = rows(back, "claim")[rows(back, "claim")["verdict_old"] == "NOT held"].iloc[0]
    assert not c["flagged"] and c["note"] == "changed: NOT held → held"
    assert back["flagged"].sum() == 1


def test_a_run_that_fell_in_new_flags_its_rows_and_its_claims(folders):
    old, new = folders
    fell(new)
    df = diff_csv(old, new, code=0)
    hro = df[(df["kind"] == "metric") & (df["scenario"] == "com_step") & (df["variant"] == "hro")]
    assert hro["flagged"].all() and len(hro) == 6
    assert set(hro["note"]) == {"NaN on one side; status ok → fell"} and hro["new"].isna().all()
    claims = df[(df["kind"] == "claim") & (df["scenario"] == "com_step")]
    assert claims["flagged"].all() and set(claims["note"]) == {"FLIPPED: held → invalid (hro fell)"}
    assert df["flagged"].sum() == 9


def test_a_scenario_in_one_folder_only_is_reported_and_flagged(folders):
    old, new = folders
    for p in sorted((new / "hand_step").rglob("*"), reverse=True):
        p.rmdir() if p.is_dir() else p.unlink()
    (new / "hand_step").rmdir()
    df = diff_csv(old, new)
    scen = rows(df, "scenario").set_index("scenario")
    assert (scen.loc["hand_step", "present"], scen.loc["hand_step", "note"]) == ("old", "only in OLD")
    alone = df[df["present"] != "both"]
    assert set(alone["scenario"]) == {"hand_step"} and set(alone["present"]) == {"old"}
    metrics = rows(alone, "metric")
    assert len(metrics) == 18 and metrics["flagged"].all() and metrics["new"].isna().all()
    assert set(metrics["note"]) == {"only in OLD"}
    claim = rows(alone, "claim").iloc[0]  # hand_step's one claim was held: gone counts as a flip
    assert (
        claim["flagged"]
        and claim["note"] == "only in OLD, where it is held"
        and pd.isna(claim["verdict_new"])
    )
    res = hwbc("compare", str(new), str(old), "--check", "--json")  # and the other way round
    assert res.returncode == 1
    doc = json.loads(res.stdout)
    entry = next(s for s in doc["scenarios"] if s["scenario"] == "hand_step")
    assert entry == {"scenario": "hand_step", "present": "new", "note": "only in NEW"}
    assert sum(m["present"] == "new" for m in doc["metrics"]) == 18
    assert len(res.stderr.splitlines()) == 18  # the claim is held in NEW: not flagged


def test_a_configuration_difference_is_named_and_compared_all_the_same(folders):
    """NEW's com_step ran with another K_c (so another scenario_hash), from another code revision
    and numpy: the scenario row says so, the values are compared as usual (none changed here)."""
    old, new = folders
    for v in ("int_over_com", "com_over_int", "hro"):
        info = json.loads((new / "com_step" / v / "run.json").read_text())
        info["scenario"]["controller"]["gains"]["K_c"] = [2000.0, 1500.0, 3000.0]
        packages = {**info["packages"], "numpy": "9.9.9"}
        edit_run(new, "com_step", v, scenario=info["scenario"], scenario_hash="0123456789abcdef",
                 git_revision="abcdef0123456789", packages=packages)  # fmt: skip
    df = diff_csv(old, new, "--check")
    note = rows(df, "scenario").set_index("scenario").loc["com_step", "note"]
    was = json.loads((old / "com_step" / "hro" / "run.json").read_text())["git_revision"][:7]
    assert note == (
        "configuration differs: controller.gains.K_c [1500.0, 1500.0, 3000.0] → [2000.0, 1500.0, 3000.0]; "
        f"code revision differs: {was} → abcdef0; package versions differ: numpy 2.4.6 → 9.9.9"
    )
    others = rows(df, "scenario").query("scenario != 'com_step'")["note"]
    assert set(others) == {"same configuration, code and packages"}
    assert not df["flagged"].any() and len(rows(df, "metric")) == N_VALUES
    doc = json.loads(hwbc("compare", str(old), str(new), "--json").stdout)
    assert set(doc) == {"old", "new", "tolerance", "flagged", "scenarios", "metrics", "claims"}
    assert doc["tolerance"] == {"relative": 0.01, "absolute": 1e-06} and doc["flagged"] == 0
    entry = next(s for s in doc["scenarios"] if s["scenario"] == "com_step")
    assert entry["configuration"] == [
        {"key": "controller.gains.K_c", "old": [1500.0, 1500.0, 3000.0], "new": [2000.0, 1500.0, 3000.0]}
    ]
    assert entry["packages"] == [{"package": "numpy", "old": ["2.4.6"], "new": ["9.9.9"]}]
    assert (entry["scenario_hash_old"], entry["scenario_hash_new"]) == (
        "b88d1c21fdf97a03",  # the committed com_step runs (results/)
        "0123456789abcdef",
    )
    assert entry["git_revision_new"] == ["abcdef0123456789"]


def test_the_json_records_have_the_documented_keys(folders):
    old, new = folders
    set_cell(new, "com_step", 2, "rms", "0.0003")
    doc = json.loads(hwbc("compare", str(old), str(new), "--json").stdout)
    assert doc["flagged"] == 1 and doc["old"] == str(old) and doc["new"] == str(new)
    metric_keys = """scenario variant quantity unit statistic old new change rel_change flagged present
        status_old status_new joint_limits_old joint_limits_new note""".split()
    claim_keys = """scenario quantity unit statistic old new change rel_change flagged present claim
        verdict_old verdict_new note""".split()
    scenario_keys = """scenario present note robot_old robot_new scenario_hash_old scenario_hash_new
        configuration git_revision_old git_revision_new packages""".split()
    assert all(list(m) == metric_keys for m in doc["metrics"])
    assert all(list(c) == claim_keys for c in doc["claims"])
    assert all(sorted(s) == sorted(scenario_keys) for s in doc["scenarios"])
    doc_text = (ROOT / "docs" / "compare.md").read_text()
    for key in {*metric_keys, *claim_keys, *scenario_keys}:
        assert f'"{key}"' in doc_text, key
    (changed,) = [m for m in doc["metrics"] if m["flagged"]]
    assert (
        changed["rel_change"] == pytest.approx(0.0003 / 0.000168148173 - 1)
        and changed["joint_limits_new"] == []
    )


def test_two_damaged_folders_are_one_error_line_per_problem_of_either(folders):
    old, new = folders
    set_cell(old, "com_step", 3, "peak", "abc")
    (new / "hand_step" / "hro" / "run.json").write_text("[]")
    res = hwbc("compare", str(old), str(new), "--format", "csv", "--check")
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.splitlines() == [
        f"error: {old}/com_step/summary.csv:3: peak 'abc' is not a number",
        f"error: {new}/hand_step/hro/run.json: not a JSON object but a list",
    ]
    nowhere = old.parent / "nowhere"
    missing = hwbc("compare", str(nowhere), str(ROOT / "results"))
    assert missing.returncode == 2 and missing.stderr.splitlines() == [
        f"error: {nowhere}: no such folder (run `hwbc run --out {nowhere}` first)"
    ]


def test_toro_against_talos_names_the_robot_and_the_flipped_claims():
    """The committed results of the two robots: every scenario's configuration differs (the robot),
    and the two claims Talos does not hold are the flips."""
    res = hwbc(
        "compare", str(ROOT / "results"), str(ROOT / "results" / "talos"), "--format", "csv", "--check"
    )
    assert res.returncode == 1
    df = pd.read_csv(io.StringIO(res.stdout))
    assert rows(df, "scenario")["note"].str.startswith("configuration differs: robot 'toro' → 'talos'").all()
    flips = rows(df, "claim")[rows(df, "claim")["flagged"]]
    assert sorted(flips["scenario"]) == ["hand_loads", "hand_trajectory"]
    assert set(flips["verdict_new"]) == {"NOT held"}
    assert sum("FLIPPED" in ln for ln in res.stderr.splitlines()) == 2
