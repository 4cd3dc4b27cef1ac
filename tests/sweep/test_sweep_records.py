"""A sweep folder others may have damaged, and records that must not be reused (issue 29, items 7-10):
a damaged record is named in one warning line and run again, never a traceback; `hwbc compare` on a
damaged sweep folder is one error line per problem and exit 2; a worker whose code changes after
the start-up check has none of its runs recorded (exit 1); the point ids of a checkout follow its
uncommitted edit, not the `-dirty` label. Real dask, real runs (hro only, 2 s)."""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from helpers import HWBC, ROOT, SMALL_SWEEP, hwbc

from hwbc_cli.sweep.runner import run_sweep
from hwbc_cli.sweep.spec import load_sweep

SWEEP = SMALL_SWEEP


def sweep_file(d: Path, values: str) -> Path:
    path = d / "sw.yaml"
    path.write_text(SWEEP.replace("VALUES", values))
    return path


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> tuple[Path, Path]:
    """(the sweep file, its finished folder): six points, one run each."""
    d = tmp_path_factory.mktemp("swept")
    f = sweep_file(d, "[0.5, 0.75, 1.0, 1.25, 1.5, 2.0]")
    r = hwbc("sweep", str(f), "--out", str(d / "out"), "--workers", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    return f, d / "out"


def _copy(out: Path, to: Path) -> tuple[Path, list[Path]]:
    shutil.copytree(out, to)
    return to, sorted(p / "hro" for p in (to / "points").iterdir())


def _edit_run(path: Path, change) -> None:
    info = json.loads(path.read_text())
    change(info)
    path.write_text(json.dumps(info))


def test_a_damaged_record_is_named_in_one_line_and_run_again(swept, tmp_path):
    """Five records damaged five ways (P04-P07, P11 of the review): the resume names each by its path
    in one warning line, runs exactly those again, keeps the sixth, and exits 0 with a whole parquet."""
    f, out = swept
    out, runs = _copy(out, tmp_path / "out")
    (runs[0] / "summary.csv").write_bytes(os.urandom(2000))
    text = (runs[1] / "summary.csv").read_text().splitlines()
    cells = text[1].split(",")
    cells[4] = "abc"  # peak
    (runs[1] / "summary.csv").write_text("\n".join([text[0], ",".join(cells), *text[2:]]) + "\n")
    _edit_run(runs[2] / "run.json", lambda i: i.pop("sweep"))
    _edit_run(runs[3] / "run.json", lambda i: i["sweep"].update(point_id=runs[5].parent.name))
    (runs[4] / "summary.csv").unlink()
    (runs[4] / "summary.csv").mkdir()
    kept = (runs[5] / "run.json").read_text()
    r = hwbc("sweep", str(f), "--out", str(out), "--workers", "2", "--quiet")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    warnings = [x for x in r.stderr.splitlines() if x.startswith("warning:")]
    assert len(warnings) == 5, r.stderr
    for run, what in zip(runs, ("binary data", "peak 'abc' is not a number", "no `sweep` block",
                                "sweep.point_id", "a folder, not a file"), strict=False):  # fmt: skip
        line = next((w for w in warnings if str(run) in w), "")
        assert what in line and line.endswith("run again"), (what, warnings)
    assert "6 of 6 runs recorded (1 found finished" in r.stderr, r.stderr
    assert (runs[5] / "run.json").read_text() == kept  # the sound record was not run again
    df = pd.read_parquet(out / "sweep.parquet")
    assert df["point_id"].nunique() == 6 and set(df["status"]) == {"ok"}
    assert all((run / "summary.csv").is_file() for run in runs)


def _parquet(change):
    def damage(out: Path) -> None:
        df = pd.read_parquet(out / "sweep.parquet")
        change(df).to_parquet(out / "sweep.parquet")

    return damage


DAMAGE = {
    "random bytes": (lambda out: (out / "sweep.parquet").write_bytes(os.urandom(3000)), "not a readable parquet"),
    "padded": (lambda out: open(out / "sweep.parquet", "ab").write(b"\0" * 1000), "not a readable parquet"),
    "no value column": (_parquet(lambda df: df.drop(columns="value")), "missing column value"),
    "rows twice": (_parquet(lambda df: pd.concat([df, df])), "duplicate of row 1"),
    "value 'abc'": (_parquet(lambda df: df.assign(value=df["value"].astype(str).where(df.index != 0, "abc"))),
                    "peak 'abc' is not a number"),
    "negative value": (_parquet(lambda df: df.assign(value=df["value"].where(df.index != 0, -1.0))),
                       "peak -1 is negative"),
    "sweep.json a list": (lambda out: (out / "sweep.json").write_text("[1, 2]"), "expected an object"),
    "sweep.json deleted": (lambda out: (out / "sweep.json").unlink(), "not a sweep folder"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(DAMAGE))
def test_compare_on_a_damaged_sweep_folder_is_one_error_line_and_exit_2(swept, tmp_path, case):
    """Q01-Q06, Q09 of the review, as compare treats a damaged scenario folder."""
    damage, says = DAMAGE[case]
    out, _ = _copy(swept[1], tmp_path / "out")
    damage(out)
    r = hwbc("compare", str(out))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert lines[0].startswith("error: ") and says in lines[0], lines
    assert len(lines) <= 11, lines  # at most 10 problems listed, then a count


def test_a_worker_whose_code_changes_after_the_check_has_no_run_recorded(tmp_path, caplog):
    """REV3 of the review: the workers pass the start-up check, then report other package versions in
    their records (numpy 9.9.9, as a worker that joined later would): none is recorded, one error line
    names the worker, and the runs count as missing (the sweep exits 1: rerun)."""
    from distributed import default_client

    def pretend() -> None:
        from hwbc_cli.results import provenance

        revision, packages = provenance.of_this_process()
        provenance.of_this_process = lambda: (revision, {**packages, "numpy": "9.9.9"})  # type: ignore[assignment]

    patched = []

    def notify(c) -> None:
        if c.workers and not patched:  # the check passed, nothing submitted yet
            patched.append(default_client().run(pretend))

    out = tmp_path / "out"
    with caplog.at_level(logging.ERROR, logger="hwbc_cli"):
        res = run_sweep(
            load_sweep(sweep_file(tmp_path, "[0.5, 1.0]")), out, workers=1, notify=notify, report=False
        )
    assert patched
    assert res.lost == 2 and res.counts.other_code == 2 and res.counts.done == 0, res.counts
    assert list(out.glob("points/*/*/run.json")) == [] and res.table.empty
    said = [r.getMessage() for r in caplog.records if "other code" in r.getMessage()]
    assert len(said) == 1 and "numpy 9.9.9" in said[0] and "rerun with workers of the same code" in said[0], (
        said
    )


def _checkout(d: Path) -> Path:
    """A git checkout of this tree's sources (as they are now), committed: a clean tree to edit."""
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("hwbc_cli", "robots", "scenarios"):
        shutil.copytree(ROOT / name, d / name, ignore=skip)
    shutil.copy(ROOT / "pyproject.toml", d)
    git = ["git", "-C", str(d), "-c", "user.name=t", "-c", "user.email=t@t"]
    for cmd in (["init", "-q"], ["add", "."], ["commit", "-q", "-m", "clean"]):
        subprocess.run([*git, *cmd], check=True, capture_output=True)
    return d


def _ids(clone: Path, f: Path) -> list[str]:
    env = {**os.environ, "PYTHONPATH": str(clone)}
    r = subprocess.run([*HWBC, "sweep", str(f), "--dry-run", "--out", str(clone / "o")], cwd=clone, env=env,
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return [line.split()[0] for line in r.stdout.splitlines() if line.startswith("  ")]


def test_point_ids_follow_the_uncommitted_edit_not_the_dirty_label(tmp_path):
    """DIRTY of the review: a checkout edited once, then again (both `-dirty`): the second edit gives
    other point ids, so a resume reruns what the first edit recorded; undoing it gives the first
    edit's ids back (a resume of the same code still reuses); a new untracked module counts too."""
    assert sys.executable
    clone = _checkout(tmp_path / "clone")
    f = sweep_file(tmp_path, "[0.5, 1.0]")
    metrics = clone / "hwbc_cli" / "results" / "metrics.py"
    original = metrics.read_text()
    clean = _ids(clone, f)
    metrics.write_text(original + "\n# edit 1\n")
    first = _ids(clone, f)
    metrics.write_text(original + "\n# edit 2\n")
    second = _ids(clone, f)
    metrics.write_text(original + "\n# edit 1\n")
    again = _ids(clone, f)
    (clone / "hwbc_cli" / "extra.py").write_text("X = 1\n")
    untracked = _ids(clone, f)
    assert len(clean) == 2 and len(set(clean + first + second + untracked)) == 8, (clean, first, second)
    assert again == first
