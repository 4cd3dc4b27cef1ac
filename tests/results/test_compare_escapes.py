"""Text from a results folder reaches the terminal with its control characters escaped (issue 29,
security item 4): claim text or a reason holding ESC sequences (clear screen, window title) is shown as
`\\u001b...` in every format; JSON stays JSON and gives the original text back."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from helpers import ROOT, hwbc

from hwbc_cli.errors import printable

HOSTILE = "\x1b]0;PWNED\x07\x1b[2J\x9b31m\u202eclaim"
RAW = ("\x1b", "\x07", "\x9b", "\u202e")


def _hostile_copy(tmp_path: Path) -> Path:
    root = tmp_path / "r"
    shutil.copytree(ROOT / "results" / "com_step", root / "com_step",
                    ignore=lambda d, names: [n for n in names if not (Path(d, n).is_dir() or n in ("summary.csv", "run.json"))])  # fmt: skip
    for run in (root / "com_step").glob("*/run.json"):
        info = json.loads(run.read_text())
        info["scenario"]["claims"][0]["text"] = HOSTILE
        run.write_text(json.dumps(info, indent=2, ensure_ascii=False) + "\n")
    return root


@pytest.mark.parametrize("fmt", ["table", "md", "csv", "json"])
def test_compare_escapes_control_characters_from_results(tmp_path, fmt):
    root = _hostile_copy(tmp_path)
    res = hwbc("compare", str(root), "--format", fmt, "--check")
    assert res.returncode in (0, 1), res.stderr
    out = res.stdout + res.stderr
    assert not any(c in out for c in RAW), repr(out[:400])
    assert "\\u001b]0;PWNED\\u0007" in out  # shown, escaped
    if fmt == "json":
        doc = json.loads(res.stdout)
        texts = [v for row in doc["claims"] for v in row.values() if isinstance(v, str)]
        assert HOSTILE in texts  # the original text, decoded


def test_printable_keeps_newlines_tabs_and_text():
    assert printable("a\tb\nc [m] é ∞") == "a\tb\nc [m] é ∞"
    assert printable("\x00\x1f\x7f\x85") == "\\u0000\\u001f\\u007f\\u0085"
