"""`hwbc push-limit` refuses options the bisection cannot use with one line and exit 2, before any
run (issue 29: --tol 0, --tol -1 and --first -5 gave a ValueError traceback)."""

from __future__ import annotations

import json

import pytest
from helpers import hwbc

from hwbc_cli.pushlimit import bisect_threshold


@pytest.mark.parametrize(
    "option, says",
    [
        (["--tol", "0"], "--tol: 0 N·s must be > 0 and finite"),
        (["--tol", "-1"], "--tol: -1 N·s must be > 0 and finite"),
        (["--tol", "nan"], "--tol: nan N·s must be > 0 and finite"),
        (["--first", "-5"], "--first: -5 N·s must be > 0 and <= 1000"),
        (["--first", "0"], "--first: 0 N·s must be > 0 and <= 1000"),
        (["--rel-tol", "5"], "--rel-tol: 5 must be >= 0 and < 1"),
        (["--rel-tol", "-0.1"], "--rel-tol: -0.1 must be >= 0 and < 1"),
    ],
    ids=lambda x: "=".join(x) if isinstance(x, list) else "",
)
def test_an_unusable_bisection_option_is_one_line_and_exit_2(tmp_path, option, says):
    out = tmp_path / "pl"
    res = hwbc("push-limit", "--variant", "hro", "--direction", "forward", "--out", str(out), *option)
    assert res.returncode == 2, res.stderr
    assert res.stderr == f"error: {says}" + res.stderr.split(says, 1)[1] and len(res.stderr.splitlines()) == 1
    assert not out.exists()  # nothing ran


def test_bisect_threshold_names_what_it_needs():
    with pytest.raises(ValueError, match=r"0 < abs_tol < inf and 0 <= rel_tol < 1, got first 16, abs_tol 0"):
        bisect_threshold(lambda x: True, 16.0, abs_tol=0.0)


def test_push_limit_runs_from_any_folder(tmp_path):
    """The default scenario is the checkout's scenarios/push_recovery.yaml wherever the command runs
    (it was a path relative to the current folder: outside the checkout, 'no such file')."""
    res = hwbc("push-limit", "--variant", "hro", "--direction", "forward", "--first", "8", "--tol", "4",
               "--rel-tol", "0.2", "--out", str(tmp_path / "pl"), cwd=tmp_path)  # fmt: skip
    assert res.returncode == 0, res.stderr
    (record,) = json.loads((tmp_path / "pl" / "push_limit.json").read_text())
    assert record["variant"] == "hro" and record["survived"] >= 8.0 and record["failed"] > record["survived"]
