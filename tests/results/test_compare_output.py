"""`hwbc compare` for scripts (issue 16): `--format csv` is one tidy table with the columns
docs/compare.md documents, at full precision; `--json` has the documented keys; `--check` gives the
verdict as the exit code in every format.

The cases run the CLI in a subprocess on the committed results/ or on a copy of it (summary.csv and
run.json files only) edited in one known way. In com_step/summary.csv line 2 is int_over_com
hand_r_pos_err (line 1 is the header), lines 6 and 7 are hro.
"""

from __future__ import annotations

import io
import json
import math
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest
from helpers import ROOT, hwbc

from hwbc_cli.results.compare import STATS, TIDY_COLUMNS

RESULTS = ROOT / "results"
DOC = ROOT / "docs" / "compare.md"
KEY = ["scenario", "variant", "quantity", "statistic"]


def copy_results(tmp_path: Path, name: str = "r") -> Path:
    root = tmp_path / name
    keep = {"summary.csv", "run.json"}
    shutil.copytree(
        RESULTS, root, ignore=lambda d, names: [n for n in names if not (Path(d, n).is_dir() or n in keep)]
    )
    return root


def set_cell(root: Path, scenario: str, line: int, column: str, value: str) -> None:
    """Set one cell of root/<scenario>/summary.csv (line 1 is the header)."""
    path = root / scenario / "summary.csv"
    lines = path.read_text().splitlines()
    cells = lines[line - 1].split(",")
    cells[lines[0].split(",").index(column)] = value
    lines[line - 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


def edit_run(root: Path, scenario: str, variant: str, /, **changes: object) -> None:
    path = root / scenario / variant / "run.json"
    info = json.loads(path.read_text())
    info.update(changes)
    path.write_text(json.dumps(info))


def fell(root: Path) -> None:
    """com_step's hro run fell while settling: no sample after t = 0, so empty statistics."""
    edit_run(root, "com_step", "hro", status="fell")
    for line in (6, 7):
        for col in STATS:
            set_cell(root, "com_step", line, col, "")
        set_cell(root, "com_step", line, "status", "fell")


def not_held(root: Path) -> None:
    """int_over_com's right-hand peak error 0.005 m: 0.005 / 0.00702 (hro) > 0.5, the first claim
    of com_step ("significantly smaller") is NOT held."""
    set_cell(root, "com_step", 2, "peak", "0.005")


def documented_columns(section: str) -> list[str]:
    """The backquoted names in the first column of the first table in `section` of docs/compare.md."""
    text = DOC.read_text()
    table = re.search(r"\n(\|.*\|\n)+", text[text.index(f"\n{section}\n") :])
    assert table is not None, section
    rows = table.group(0).strip().splitlines()[2:]  # header and separator
    return [re.fullmatch(r"\| `(\w+)` \|.*", r).group(1) for r in rows]  # type: ignore[union-attr]


def tidy_csv(folder: Path, *extra: str) -> pd.DataFrame:
    res = hwbc("compare", str(folder), "--format", "csv", *extra)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    return pd.read_csv(io.StringIO(res.stdout))


def committed_summaries(folder: Path) -> pd.DataFrame:
    return pd.concat([pd.read_csv(p) for p in sorted(folder.glob("*/summary.csv"))], ignore_index=True)


@pytest.mark.parametrize("folder", ["results", "results/talos"])
def test_the_tidy_csv_has_the_documented_columns_and_summary_values_at_full_precision(folder):
    df = tidy_csv(ROOT / folder)
    assert list(df.columns) == documented_columns("## One folder") == list(TIDY_COLUMNS)
    assert set(df["kind"]) == {"metric", "claim"}
    metrics = df[df["kind"] == "metric"]
    assert not metrics.duplicated(KEY).any()
    summary = committed_summaries(ROOT / folder)
    assert len(metrics) == len(summary) * len(STATS)  # one row per scenario × variant × quantity × statistic
    long = summary.melt(
        id_vars=["scenario", "variant", "quantity", "unit"], value_vars=list(STATS), var_name="statistic"
    )
    merged = metrics.merge(long, on=KEY, how="outer", suffixes=("", "_summary"), indicator=True)
    assert (merged["_merge"] == "both").all()
    assert (merged["value"] == merged["value_summary"]).all()  # exact: not rounded to 3 digits
    assert (merged["unit"] == merged["unit_summary"]).all()
    assert metrics["value"].dtype == float and set(metrics["status"]) == {"ok"}
    assert metrics["joint_limits"].isna().all()  # none touched in the committed results
    assert set(df["robot"]) == {"talos" if "talos" in folder else "toro"}


def test_the_tidy_csv_has_one_row_per_claim_with_its_ratio_bounds_and_verdict():
    df = tidy_csv(RESULTS)
    claims = df[df["kind"] == "claim"]
    assert len(claims) == 9 and set(claims["verdict"]) == {"held"}
    assert claims["variant"].isna().all() and (claims["unit"].astype(str) == "1").all()
    first = claims[claims["claim"].str.startswith("Int-over-CoM: right-hand position error")].iloc[0]
    assert (first["scenario"], first["quantity"], first["statistic"]) == (
        "com_step",
        "hand_r_pos_err",
        "peak",
    )
    assert (first["subject"], first["others"], first["low"], first["high"]) == (
        "int_over_com", "hro+com_over_int", 0.0, 0.5,
    )  # fmt: skip
    # max(subject) / min(others), from summary.csv's values at full precision
    assert first["value"] == 0.000934735837 / min(0.00701905091, 0.00750477539)


def test_talos_claims_that_are_not_held_say_so_in_the_tidy_csv():
    claims = tidy_csv(RESULTS / "talos").query("kind == 'claim'")
    bad = claims[claims["verdict"] != "held"]
    assert sorted(bad["scenario"]) == ["hand_loads", "hand_trajectory"]
    assert set(bad["verdict"]) == {"NOT held"}
    assert ((bad["value"] < bad["low"]) | (bad["value"] > bad["high"])).all()


def test_json_has_the_documented_keys_and_the_csv_values():
    res = hwbc("compare", str(RESULTS), "--json")
    assert res.returncode == 0 and res.stderr == "", res.stderr
    doc = json.loads(res.stdout)
    assert set(doc) == {"folder", "metrics", "claims"} and doc["folder"] == str(RESULTS)
    metric_keys = ["scenario", "robot", "variant", "quantity", "unit", "statistic", "value", "status",
                   "joint_limits"]  # fmt: skip
    claim_keys = ["scenario", "robot", "quantity", "unit", "statistic", "ratio", "claim", "subject", "others",
                  "low", "high", "verdict", "why"]  # fmt: skip
    assert all(list(m) == metric_keys for m in doc["metrics"])
    assert all(list(c) == claim_keys for c in doc["claims"])
    for key in metric_keys + claim_keys:
        assert f'"{key}"' in DOC.read_text(), key  # documented
    assert all(isinstance(m["value"], float) and m["joint_limits"] == [] for m in doc["metrics"])
    assert all(isinstance(c["subject"], list) and c["verdict"] == "held" for c in doc["claims"])
    df = tidy_csv(RESULTS)
    assert [m["value"] for m in doc["metrics"]] == list(df.loc[df["kind"] == "metric", "value"])
    assert [c["ratio"] for c in doc["claims"]] == list(df.loc[df["kind"] == "claim", "value"])
    same = hwbc("compare", str(RESULTS), "--format", "json")
    assert same.returncode == 0 and same.stdout == res.stdout  # --json is --format json


def test_nan_statistics_are_empty_in_csv_and_null_in_json(tmp_path):
    root = copy_results(tmp_path)
    fell(root)
    df = tidy_csv(root)
    hro = df[(df["kind"] == "metric") & (df["scenario"] == "com_step") & (df["variant"] == "hro")]
    assert len(hro) == 6 and hro["value"].isna().all() and set(hro["status"]) == {"fell"}
    claims = df[(df["kind"] == "claim") & (df["scenario"] == "com_step")]
    assert set(claims["verdict"]) == {"invalid"} and set(claims["why"]) == {"hro fell"}
    res = hwbc("compare", str(root), "--json")
    doc = json.loads(res.stdout)  # strict JSON: json.loads accepts NaN, so check the text too
    assert "NaN" not in res.stdout and "Infinity" not in res.stdout
    values = [m["value"] for m in doc["metrics"] if m["scenario"] == "com_step" and m["variant"] == "hro"]
    assert values == [None] * 6
    # hro's NaN leaves com_step's ratios without a value (claims.evaluate makes them inf: min() of
    # the others is NaN, not > 0): not finite in csv, null in json, and the verdict says why
    ratios = {c["scenario"]: c["ratio"] for c in doc["claims"]}
    assert ratios.pop("com_step") is None and not claims["value"].apply(math.isfinite).any()
    assert all(isinstance(r, float) and math.isfinite(r) for r in ratios.values())


CHECK_CASES = {
    "held": (None, ".", 0, []),
    "not_held": (not_held, ".", 1, ["com_step: Int-over-CoM: right-hand position error"]),
    "not_held_talos": (None, "talos", 1, ["hand_loads: ", "hand_trajectory: "]),
    "invalid": (fell, ".", 1, ["com_step: "] * 3),
}


@pytest.mark.parametrize("fmt", ["csv", "json"])
@pytest.mark.parametrize("case", list(CHECK_CASES))
def test_check_gives_the_verdict_as_exit_code_in_the_machine_formats(tmp_path, case, fmt):
    """--check composes with csv and json: the output is complete and parses, the exit code is 0
    only if every claim is held, and each claim that is not is one error line."""
    edit, folder, code, failing = CHECK_CASES[case]
    root = copy_results(tmp_path)
    if edit is not None:
        edit(root)
    res = hwbc("compare", str(root / folder), "--check", "--format", fmt)
    assert res.returncode == code, res.stderr
    lines = res.stderr.splitlines()
    assert len(lines) == len(failing), res.stderr
    for line, start in zip(lines, failing, strict=True):
        assert line.startswith(f"error: {start}"), line
        assert ("NOT held" in line) if case.startswith("not_held") else ("invalid" in line), line
    if fmt == "csv":
        verdicts = pd.read_csv(io.StringIO(res.stdout)).query("kind == 'claim'")["verdict"]
    else:
        verdicts = pd.Series([c["verdict"] for c in json.loads(res.stdout)["claims"]])
    assert (verdicts != "held").sum() == len(failing)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--json", "--format", "csv"], "--json and --format csv: give one of them"),
        (["--format", "xml"], "--format: 'xml' is not one of table, md, csv, json"),
        (["results", "results", "results"], "compare takes one results folder or two (OLD NEW), not 3"),
        (
            ["results", "--tolerance", "0.1"],
            "--tolerance: applies to a before/after of two folders (OLD NEW)",
        ),
        (["results", "results", "--floor", "-1"], "--floor: -1 must be a finite number >= 0"),
        (["results", "results", "--tolerance", "nan"], "--tolerance: nan must be a finite number >= 0"),
    ],
)
def test_bad_options_are_one_error_line_and_exit_2(args, message):
    res = hwbc("compare", *args)
    assert res.returncode == 2, res.stderr
    assert res.stdout == "" and res.stderr.splitlines() == [f"error: {message}"], res.stderr


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_a_damaged_folder_is_exit_2_with_nothing_on_stdout_in_the_machine_formats(tmp_path, fmt):
    root = copy_results(tmp_path)
    set_cell(root, "com_step", 3, "peak", "abc")
    res = hwbc("compare", str(root), "--format", fmt, "--check")
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.splitlines() == [f"error: {root}/com_step/summary.csv:3: peak 'abc' is not a number"]


def test_the_default_folder_is_results_and_the_human_formats_are_unchanged():
    """md is what `make reproduce-figures` writes to results/comparison.md: the same bytes; the
    table shows the units (rich would take "[m]" for markup)."""
    md = hwbc("compare", "--format", "md")  # cwd: the repository
    assert md.returncode == 0 and md.stdout == (RESULTS / "comparison.md").read_text()
    table = hwbc("compare", "--check")
    assert table.returncode == 0 and table.stderr == ""
    assert "hand_r_pos_err [m]" in table.stdout and "com_rot_err [rad]" in table.stdout
