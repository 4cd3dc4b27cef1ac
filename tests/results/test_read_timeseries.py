"""read_timeseries streams the file (never holds it whole) and reads only the columns asked for
(issue 29, item 14), with the same values and types as a whole read; a last line cut short by a
killed writer is dropped wherever the cut falls (in a number, in a label, in the header)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import hwbc, short_scenario

from hwbc_cli.results.store import summary_columns
from hwbc_cli.results.timeseries import read_timeseries


@pytest.fixture(scope="module")
def series(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("series")
    assert (
        hwbc("run", str(short_scenario(tmp)), "--variant", "hro", "--out", str(tmp / "o"), "-q").returncode
        == 0
    )
    return tmp / "o" / "com_step" / "hro" / "timeseries.csv"


def _whole_read(data: bytes) -> pd.DataFrame:  # what read_timeseries did before: the whole lines, in memory
    return pd.read_csv(io.BytesIO(data[: data.rfind(b"\n") + 1]))


def test_a_cut_file_reads_as_its_whole_lines(series, tmp_path):
    data = series.read_bytes()
    header = data.index(b"\n")
    line = data.index(b"\n", header + 1)
    cuts = [header + 1 + 7, line - 3, line - (line - header) // 2, len(data) - 1, len(data) - 40]
    for cut in cuts:
        cut_file = tmp_path / "cut.csv"
        cut_file.write_bytes(data[:cut])
        pd.testing.assert_frame_equal(read_timeseries(cut_file), _whole_read(data[:cut]))
    cut_file.write_bytes(data[: header // 2])  # inside the header: no whole line
    with pytest.raises(pd.errors.EmptyDataError):
        read_timeseries(cut_file)


def test_the_columns_read_are_those_of_a_whole_read(series):
    from hwbc_cli.experiment.scenario import load_scenario

    full = read_timeseries(series)
    needed = summary_columns(load_scenario(Path(__file__).parents[2] / "scenarios" / "com_step.yaml"))
    part = read_timeseries(series, needed)
    assert list(part.columns) == [c for c in full.columns if c in needed]
    assert len(part.columns) < len(full.columns) / 10
    pd.testing.assert_frame_equal(part, full[list(part.columns)])
    assert np.isfinite(part["com_pos_err"]).all()
