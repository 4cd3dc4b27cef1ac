"""`hwbc compare` on damaged results folders (issue 13): one `error:` line per problem, exit 2, no
traceback, and never a claim verdict computed from damaged data.

Each case copies the committed results/ (summary.csv and run.json files only) to tmp_path, damages
it in one way and runs the CLI in a subprocess. Paths in the expected messages are written with
`{r}` for the copied folder. Line numbers count the header as line 1, so in com_step/summary.csv
line 2 is int_over_com hand_r_pos_err, 3 int_over_com hand_r_rot_err, ..., 7 hro hand_r_rot_err.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import pytest
from helpers import ROOT, hwbc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hwbc_cli.errors import HwbcError
from hwbc_cli.results.compare import compare

RESULTS = ROOT / "results"
SUMMARY = "{r}/com_step/summary.csv"
HRO_RUN = "{r}/com_step/hro/run.json"


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "r"
    keep = {"summary.csv", "run.json"}
    shutil.copytree(
        RESULTS,
        root,
        ignore=lambda d, names: [n for n in names if not (Path(d, n).is_dir() or n in keep)],
    )
    return root


def _summary(root: Path, scenario: str = "com_step") -> Path:
    return root / scenario / "summary.csv"


def _lines(root: Path) -> list[str]:
    return _summary(root).read_text().splitlines()


def _write_lines(root: Path, lines: list[str]) -> None:
    _summary(root).write_text("\n".join(lines) + "\n")


def _set(root: Path, line: int, column: str, value: str) -> None:
    """Set one cell of com_step/summary.csv (line 1 is the header)."""
    lines = _lines(root)
    col = lines[0].split(",").index(column)
    cells = lines[line - 1].split(",")
    cells[col] = value
    lines[line - 1] = ",".join(cells)
    _write_lines(root, lines)


def _rename_column(root: Path, old: str, new: str) -> None:
    lines = _lines(root)
    lines[0] = ",".join(new if c == old else c for c in lines[0].split(","))
    _write_lines(root, lines)


def _drop_column(root: Path, column: str) -> None:
    lines = _lines(root)
    col = lines[0].split(",").index(column)
    _write_lines(root, [",".join(c for k, c in enumerate(ln.split(",")) if k != col) for ln in lines])


def _edit_run(root: Path, variant: str, edit: Callable[[dict[str, Any]], object]) -> None:
    path = root / "com_step" / variant / "run.json"
    info = json.loads(path.read_text())
    edit(info)
    path.write_text(json.dumps(info, indent=2) + "\n")


def _edit_claims(
    root: Path, edit: Callable[[list[Any]], object], variants: tuple[str, ...] = ("hro",)
) -> None:
    """Edit scenario.claims of com_step's run.json files (by default only hro's; the first run.json
    of the summary, int_over_com's, is where claims used to be read from)."""
    for v in variants:
        _edit_run(root, v, lambda info: edit(info["scenario"]["claims"]))


def _truncate(root: Path, cut: int) -> None:
    data = _summary(root).read_bytes()
    _summary(root).write_bytes(data[:-cut])


def _replace(path: Path, data: bytes | None) -> None:
    """path replaced by a file with data, or by an empty folder (data None)."""
    path.unlink()
    if data is None:
        path.mkdir()
    else:
        path.write_bytes(data)


def _symlink(link: Path, target: str) -> None:
    if link.is_dir() and not link.is_symlink():
        shutil.rmtree(link)
    elif link.exists():
        link.unlink()
    link.symlink_to(target)


def _two_problems(root: Path) -> None:
    _set(root, 3, "peak", "abc")
    _replace(root / "hand_step" / "hro" / "run.json", b"[]\n")


def _many_bad_rows(root: Path) -> None:
    lines = _lines(root)
    _write_lines(root, lines[:1] + [lines[2].replace("0.00118855204", f"x{k}") for k in range(25)])


class Case(NamedTuple):
    damage: Callable[[Path], None]
    fragments: tuple[str, ...]  # each must appear in an error line ({r}: the folder, {R}: it resolved)
    lines: int = 1  # error lines in all: one per problem


CASES: dict[str, Case] = {
    # summary.csv: its bytes
    "empty_file": Case(lambda r: _summary(r).write_text(""), (f"{SUMMARY}: empty file",)),
    "header_only": Case(lambda r: _write_lines(r, _lines(r)[:1]), (f"{SUMMARY}: no rows",)),
    "binary_garbage": Case(
        lambda r: _summary(r).write_bytes(bytes(range(256)) * 4), (f"{SUMMARY}: binary data",)
    ),
    "not_utf8": Case(
        lambda r: _summary(r).write_bytes(b"scenario,\xff\xfe\n"), (f"{SUMMARY}: not UTF-8 text",)
    ),
    "summary_is_a_folder": Case(lambda r: _replace(_summary(r), None), (f"{SUMMARY}: a folder, not a file",)),
    "truncated_mid_line": Case(
        lambda r: _truncate(r, 20), (f"{SUMMARY}:7: the last line is cut short (no line end)", "truncated")
    ),
    "truncated_whole_line": Case(
        lambda r: _write_lines(r, _lines(r)[:-1]),
        (
            f"{SUMMARY}: no row for hro hand_r_rot_err",
            "the scenario evaluates hand_r_pos_err, hand_r_rot_err",
        ),
    ),
    "short_row": Case(
        lambda r: _write_lines(r, [*_lines(r)[:3], "com_step,com_over_int,hand_r_pos_err", *_lines(r)[4:]]),
        (f"{SUMMARY}:4: 3 fields, the header has 9",),
    ),
    "duplicate_row": Case(
        lambda r: _write_lines(r, [*_lines(r), _lines(r)[2]]),
        (f"{SUMMARY}:8: duplicate of line 3 (int_over_com hand_r_rot_err)",),
    ),
    # summary.csv: its header
    "renamed_column": Case(
        lambda r: _rename_column(r, "peak", "peak_max"),
        (f"{SUMMARY}:1: missing column peak", f"{SUMMARY}:1: unknown column peak_max"),
        lines=2,
    ),
    "missing_column": Case(lambda r: _drop_column(r, "status"), (f"{SUMMARY}:1: missing column status",)),
    "extra_column": Case(
        lambda r: _write_lines(r, [_lines(r)[0] + ",note"] + [ln + ",x" for ln in _lines(r)[1:]]),
        (f"{SUMMARY}:1: unknown column note",),
    ),
    "duplicate_column": Case(
        lambda r: _write_lines(r, [_lines(r)[0] + ",rms"] + [ln + ",1" for ln in _lines(r)[1:]]),
        (f"{SUMMARY}:1: column rms appears twice",),
    ),
    # summary.csv: its values
    "non_numeric": Case(lambda r: _set(r, 3, "peak", "abc"), (f"{SUMMARY}:3: peak 'abc' is not a number",)),
    "nan_in_an_ok_run": Case(
        lambda r: _set(r, 3, "peak", "nan"), (f"{SUMMARY}:3: peak is NaN, but the run ended ok",)
    ),
    "empty_cell_in_an_ok_run": Case(
        lambda r: _set(r, 3, "rms", ""), (f"{SUMMARY}:3: rms is empty, but the run ended ok",)
    ),
    "inf": Case(lambda r: _set(r, 3, "rms", "inf"), (f"{SUMMARY}:3: rms 'inf' is not finite",)),
    "negative_peak": Case(
        lambda r: _set(r, 3, "peak", "-0.001"),
        (f"{SUMMARY}:3: peak -0.001 is negative (errors are magnitudes, >= 0)",),
    ),
    "negative_steady_state": Case(
        lambda r: _set(r, 3, "steady_state", "-3e-05"), (f"{SUMMARY}:3: steady_state -3e-05 is negative",)
    ),
    "rms_above_peak": Case(
        lambda r: _set(r, 3, "rms", "0.5"), (f"{SUMMARY}:3: rms 0.5 exceeds peak 0.00118855",)
    ),
    "unknown_variant": Case(
        lambda r: _set(r, 3, "variant", "foo"),
        (f"{SUMMARY}:3: variant 'foo' is not one of int_over_com, com_over_int, hro",),
    ),
    "unknown_quantity": Case(
        lambda r: _set(r, 3, "quantity", "hand_x_err"),
        (f"{SUMMARY}:3: quantity 'hand_x_err' is not one of", "com_pos_err"),
    ),
    "unit_disagrees": Case(
        lambda r: _set(r, 2, "unit", "mm"), (f"{SUMMARY}:2: unit 'mm' of hand_r_pos_err is not m",)
    ),
    "scenario_column_disagrees": Case(
        lambda r: _set(r, 3, "scenario", "hand_step"),
        (f"{SUMMARY}:3: scenario 'hand_step', but the row is in the folder com_step",),
    ),
    "unknown_status": Case(
        lambda r: _set(r, 3, "status", "crashed"),
        (f"{SUMMARY}:3: status 'crashed' is not one of ok, fell, interrupted, error, running",),
    ),
    "many_bad_rows_are_capped": Case(
        _many_bad_rows,
        (
            f"{SUMMARY}:2: peak 'x0' is not a number",
            f"{SUMMARY}:11: peak 'x9'",
            f"{SUMMARY}: 15 more problems",
        ),
        lines=11,
    ),
    # run.json of a variant the summary includes
    "run_json_missing": Case(
        lambda r: (r / "com_step" / "hro" / "run.json").unlink(),
        (f"{HRO_RUN}: missing (summary.csv has rows of hro)",),
    ),
    "run_json_a_list": Case(
        lambda r: _replace(r / "com_step" / "hro" / "run.json", b"[1, 2]\n"),
        (f"{HRO_RUN}: not a JSON object but a list",),
    ),
    "run_json_not_json": Case(
        lambda r: _replace(r / "com_step" / "hro" / "run.json", b'{"status": "ok",'),
        (f"{HRO_RUN}: not valid JSON",),
    ),
    "run_json_binary": Case(
        lambda r: _replace(r / "com_step" / "hro" / "run.json", b"\0\1\2" * 50), (f"{HRO_RUN}: binary data",)
    ),
    "run_json_a_folder": Case(
        lambda r: _replace(r / "com_step" / "hro" / "run.json", None), (f"{HRO_RUN}: a folder, not a file",)
    ),
    "run_json_without_scenario": Case(
        lambda r: _edit_run(r, "hro", lambda i: i.pop("scenario")), (f"{HRO_RUN}: missing key scenario",)
    ),
    "run_json_unknown_status": Case(
        lambda r: _edit_run(r, "hro", lambda i: i.update(status="crashed")),
        (f"{HRO_RUN}: status 'crashed' is not one of ok, fell, interrupted, error, running",),
    ),
    "run_json_status_disagrees_with_summary": Case(
        lambda r: _edit_run(r, "hro", lambda i: i.update(status="fell")),
        (f"{HRO_RUN}: status fell, but summary.csv says ok", "stale"),
    ),
    "run_json_joint_limits_disagree_with_summary": Case(
        lambda r: _edit_run(r, "hro", lambda i: i["joint_limits"].update(touched={"r_knee_y": {}})),
        (f"{HRO_RUN}: joint limits touched: r_knee_y, but summary.csv says none",),
    ),
    "run_json_of_another_variant": Case(
        lambda r: _edit_run(r, "hro", lambda i: i.update(variant="com_over_int")),
        (f"{HRO_RUN}: variant 'com_over_int', but the file is in the folder hro",),
    ),
    "run_json_of_another_scenario": Case(
        lambda r: _edit_run(r, "hro", lambda i: i["scenario"].update(name="hand_step")),
        (f"{HRO_RUN}: scenario.name 'hand_step', but the file is in the folder com_step",),
    ),
    "runs_of_two_configurations": Case(
        lambda r: _edit_run(r, "hro", lambda i: i.update(scenario_hash="0123456789abcdef")),
        (
            f"{HRO_RUN}: scenario_hash 0123456789abcdef differs from ",  # the committed hash: results/ moves
            "of {r}/com_step/int_over_com/run.json: summary.csv mixes runs of two configurations",
        ),
    ),
    "claims_not_a_list": Case(
        lambda r: _edit_run(r, "hro", lambda i: i["scenario"].update(claims="all hold")),
        (f"{HRO_RUN}: scenario.claims: expected a list of claims, got a string",),
    ),
    "claim_not_an_object": Case(
        lambda r: _edit_claims(r, lambda c: c.__setitem__(0, 3)),
        (f"{HRO_RUN}: scenario.claims[0]: expected an object with keys text, quantity",),
    ),
    "claim_missing_key": Case(
        lambda r: _edit_claims(r, lambda c: c[1].pop("quantity")),
        (f"{HRO_RUN}: scenario.claims[1]: missing key quantity",),
    ),
    "claim_bounds_malformed": Case(
        lambda r: _edit_claims(r, lambda c: c[0].update(bounds=[0.5])),
        (f"{HRO_RUN}: scenario.claims[0].bounds: expected 2 numbers [low, high], got [0.5]",),
    ),
    "claim_bounds_reversed": Case(
        lambda r: _edit_claims(r, lambda c: c[0].update(bounds=[2, 1])),
        (f"{HRO_RUN}: scenario.claims[0].bounds: low 2 is above high 1",),
    ),
    "claim_unknown_statistic": Case(
        lambda r: _edit_claims(r, lambda c: c[0].update(statistic="max")),
        (f"{HRO_RUN}: scenario.claims[0].statistic: 'max' is not one of peak, rms, steady_state",),
    ),
    "claim_unknown_quantity": Case(
        lambda r: _edit_claims(r, lambda c: c[0].update(quantity="hand_x_err")),
        (f"{HRO_RUN}: scenario.claims[0].quantity: 'hand_x_err' is not one of",),
    ),
    "claim_unknown_variant": Case(
        lambda r: _edit_claims(r, lambda c: c[0].update(subject=["foo"])),
        (f"{HRO_RUN}: scenario.claims[0].subject[0]: 'foo' is not one of int_over_com, com_over_int, hro",),
    ),
    "claims_differ_between_runs": Case(  # the same scenario_hash, so only the claims tell
        lambda r: _edit_claims(r, lambda c: c.pop()),
        (f"{HRO_RUN}: scenario.claims differ from those of {{r}}/com_step/int_over_com/run.json",),
    ),
    # symbolic links
    "scenario_folder_alias": Case(
        lambda r: (r / "latest").symlink_to("com_step"),
        ("{r}/latest: a symbolic link to {R}/com_step", "an alias"),
    ),
    "summary_symlink": Case(
        lambda r: _symlink(_summary(r), "../hand_step/summary.csv"),
        (f"{SUMMARY}: a symbolic link to {{R}}/hand_step/summary.csv",),
    ),
    "variant_folder_symlink": Case(
        lambda r: _symlink(r / "com_step" / "hro", "../hand_step/hro"),
        ("{r}/com_step/hro: a symbolic link to {R}/hand_step/hro",),
    ),
    # one line per problem, in several files
    "two_problems_two_lines": Case(
        _two_problems,
        (
            f"{SUMMARY}:3: peak 'abc' is not a number",
            "{r}/hand_step/hro/run.json: not a JSON object but a list",
        ),
        lines=2,
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_damaged_results_are_refused_one_line_per_problem(tmp_path, case):
    root = _copy(tmp_path)
    CASES[case].damage(root)
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 2, res.stdout + res.stderr
    assert "Traceback" not in res.stderr, res.stderr
    lines = res.stderr.splitlines()
    assert all(line.startswith("error: ") for line in lines), res.stderr
    assert len(lines) == CASES[case].lines, res.stderr  # one line per problem, nothing else
    for fragment in CASES[case].fragments:
        wanted = fragment.replace("{r}", str(root)).replace("{R}", str(root.resolve()))
        assert any(wanted in line for line in lines), f"{wanted!r} not in:\n{res.stderr}"
    assert res.stdout == "" and "held" not in res.stdout


def test_a_valid_copy_compares_exactly_like_the_committed_comparison(tmp_path):
    root = _copy(tmp_path)
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert res.stdout == (RESULTS / "comparison.md").read_text()


def test_columns_in_another_order_are_the_same_summary(tmp_path):
    root = _copy(tmp_path)
    lines = [ln.split(",") for ln in _lines(root)]
    _write_lines(root, [",".join(cells[::-1]) for cells in lines])
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 0 and res.stdout == (RESULTS / "comparison.md").read_text(), res.stderr


def _verdicts(stdout: str, scenario: str) -> list[str]:
    """The verdict column of the claims table, for one scenario."""
    return [
        ln.rsplit("|", 2)[1].strip()
        for ln in stdout.splitlines()
        if ln.startswith(f"| {scenario} | ") and " ≤ ratio " in ln
    ]


def test_a_variant_missing_from_the_summary_is_not_run_not_damage(tmp_path):
    """A summary of two variants (as `hwbc run --variant` leaves it): hro's claims are `not run`."""
    root = _copy(tmp_path)
    _write_lines(root, [ln for ln in _lines(root) if ",hro," not in ln])
    shutil.rmtree(root / "com_step" / "hro")
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 0, res.stderr
    assert _verdicts(res.stdout, "com_step") == ["not run"] * 3


def test_a_claim_on_a_quantity_the_summary_lacks_is_not_run_not_damage(tmp_path):
    root = _copy(tmp_path)
    _edit_claims(root, lambda c: c[0].update(quantity="com_pos_err"), ("int_over_com", "com_over_int", "hro"))
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 0, res.stderr
    assert _verdicts(res.stdout, "com_step") == ["not run", "held", "held"]


@pytest.mark.parametrize("in_summary", ["running", "interrupted"])
def test_a_running_run_json_is_accepted_and_its_claims_are_invalid(tmp_path, in_summary):
    """run.json may say `running`: a run in progress (the summary says running), or one whose
    process is gone, which the store summarizes as `interrupted` (store.run_status): both agree."""
    root = _copy(tmp_path)
    _edit_run(root, "hro", lambda i: i.update(status="running"))
    for line in (6, 7):
        _set(root, line, "status", in_summary)
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 0, res.stderr
    assert _verdicts(res.stdout, "com_step") == [f"invalid (hro {in_summary})"] * 3


def test_a_run_that_fell_before_t0_has_empty_statistics_and_invalid_claims(tmp_path):
    """A run that falls while settling has no samples at t >= 0: its statistics are NaN (written as
    empty cells), which is not damage for a run that did not end ok."""
    root = _copy(tmp_path)
    _edit_run(root, "hro", lambda i: i.update(status="fell"))
    for line in (6, 7):
        for col in ("peak", "rms", "steady_state"):
            _set(root, line, col, "")
        _set(root, line, "status", "fell")
    res = hwbc("compare", str(root), "--format", "md")
    assert res.returncode == 0, res.stderr
    assert "| com_step | hand_r_pos_err [m] | peak | 0.000935 | 0.0075 | nan (fell) |" in res.stdout
    assert _verdicts(res.stdout, "com_step") == ["invalid (hro fell)"] * 3


TOKENS = [
    b",",
    b"\n",
    b'"',
    b"nan",
    b"inf",
    b"-",
    b"{",
    b"}",
    b"[",
    b"]",
    b":",
    b"null",
    b"1e999",
    b"\xff",
    b"\0",
]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_any_byte_damage_is_a_comparison_or_one_message_per_problem(tmp_path, data):
    """Cut, splice or overwrite the bytes of com_step's files: compare either works (the damage
    changed a digit, say) or raises HwbcError whose every line names a path in the folder; never
    another exception (a traceback at the CLI)."""
    pristine = tmp_path / "pristine"
    if not pristine.exists():
        _copy(tmp_path)
        pristine.mkdir()
        shutil.move(tmp_path / "r" / "com_step", pristine / "com_step")
    with tempfile.TemporaryDirectory() as d:
        root = Path(d) / "r"
        shutil.copytree(pristine, root)
        runs = sorted(root.glob("com_step/*/run.json"))
        files = [root / "com_step" / "summary.csv"] * len(runs) + runs  # half the damage in the summary
        for _ in range(data.draw(st.integers(1, 3))):
            path = data.draw(st.sampled_from(files))
            raw = path.read_bytes()
            at = data.draw(st.integers(0, len(raw)))
            op = data.draw(st.sampled_from(["cut", "insert", "byte", "truncate"]))
            if op == "cut":
                raw = raw[:at] + raw[at + data.draw(st.integers(1, 30)) :]
            elif op == "insert":
                raw = raw[:at] + data.draw(st.sampled_from(TOKENS)) + raw[at:]
            elif op == "byte":
                raw = raw[:at] + bytes([data.draw(st.integers(0, 255))]) + raw[at + 1 :]
            else:
                raw = raw[:at]
            path.write_bytes(raw)
        try:
            compare(root)
        except HwbcError as exc:
            lines = str(exc).splitlines()
            assert lines and all(line.startswith(f"{root}/") for line in lines), str(exc)


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root reads any file")
def test_an_unreadable_summary_is_refused(tmp_path):
    root = _copy(tmp_path)
    _summary(root).chmod(0)
    res = hwbc("compare", str(root))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith(f"error: {_summary(root)}: cannot read") and res.stdout == ""


def _fell(root: Path) -> None:
    _edit_run(root, "hro", lambda i: i.update(status="fell"))
    for line in (6, 7):
        _set(root, line, "status", "fell")


@pytest.mark.parametrize(
    ("edit", "folder", "code", "failing"),
    [
        (None, ".", 0, []),  # TORO as committed: all nine held
        (_fell, ".", 1, ["com_step: "] * 3),  # a run that fell: its scenario's three claims invalid
        (None, "talos", 1, ["hand_loads: ", "hand_trajectory: "]),  # Talos as committed: two NOT held
    ],
    ids=["all_held", "invalid", "not_held"],
)
def test_compare_check_gates_on_the_verdicts(tmp_path, edit, folder, code, failing):
    """--check: exit 0 only if every claim is held; one error line per claim that is not."""
    root = _copy(tmp_path)
    if edit is not None:
        edit(root)
    res = hwbc("compare", str(root / folder), "--check", "--format", "md")
    assert res.returncode == code, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == len(failing), res.stderr
    assert [ln.split(": ", 1)[1][: len(f)] for ln, f in zip(lines, failing, strict=True)] == failing
    assert all(ln.startswith("error: ") and ("NOT held" in ln or "invalid" in ln) for ln in lines)
    assert (
        "| Paper claims |" not in res.stdout and "### Paper claims" in res.stdout
    )  # the table is still printed
