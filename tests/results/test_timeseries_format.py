"""The time series writer's compiled number formatter writes exactly what Python's "%.9g" writes,
and the file is byte for byte what pandas' to_csv(float_format="%.9g") makes of the same rows."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hwbc_cli.experiment.loop import LABELS
from hwbc_cli.results.timeseries import _POW10, _SCRATCH, FLOAT_FORMAT, TimeseriesWriter, format_g9

# edges of the layout (fixed-point from 1e-4 up to 1e9, then the exponent), of the rounding (a 10th
# digit at exactly 5: half to even; carries into a new power of ten), and of the formatter's range
EDGES = [
    0.0, -0.0, 1.0, -1.0, 0.5, 0.1, 1 / 3, 2.5, 1.005, 123.456, 1e-4, 9.9999999995e-5, 0.000099999999949,
    1e-5, 99999999.95, 123456789.0, 999999999.4, 999999999.5, 1e9, 1234567890.0, 1000000005.0,
    1000000015.0, 9999999995.0, 100000000.5, 2.0**-20, 1e16, 1e-290, 1e290, 1e-300, 1e300, 5e-324,
    1.7976931348623157e308, math.inf, -math.inf,
]  # fmt: skip


def _samples(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([
        np.array(EDGES),
        rng.normal(size=n) * 10.0 ** rng.uniform(-30, 30, size=n),
        rng.uniform(-1, 1, size=n),
        np.array([round(v, int(d)) for v, d in zip(rng.normal(size=n), rng.integers(0, 12, size=n), strict=True)]),
        rng.integers(-(10**12), 10**12, size=n).astype(float),
        rng.integers(0, 10**10, size=n) * 10.0 ** rng.integers(-15, 5, size=n),
        np.frombuffer(rng.bytes(8 * n), dtype=np.float64),  # every exponent, NaNs among them
    ])  # fmt: skip


def test_the_compiled_formatter_writes_what_python_writes():
    out = np.empty(3 + _SCRATCH + 9, dtype=np.uint8)
    left = 0
    for x in _samples(20000).tolist():
        end = format_g9(out, 3, x, _POW10)
        if x != x:
            assert end == 3  # NaN: an empty field
            continue
        if end < 0:  # left to Python: a near-tie or outside the range
            left += 1
            continue
        assert bytes(out[3:end]).decode() == FLOAT_FORMAT % x, x
    # what it leaves: the ties among the edges and |x| outside [1e-290, 1e290] (random bytes, ~1/15)
    assert 0 < left < 2500, left


def test_the_file_is_what_pandas_writes(tmp_path):
    """Rows with NaN, ±inf, −0, ties and numbers outside the kernel's range (Python's path), and
    labels that need quoting: the same bytes as pandas."""
    x = _samples(400, seed=1)
    cols = 24
    block = x[: len(x) // cols * cols].reshape(-1, cols)
    block[3, 5] = np.nan
    labels = [
        ("SOLVED" if i % 3 else "HARD_OPTIMAL", "" if i % 4 else 'int,"com"') for i in range(len(block))
    ]
    names = [f"c{j}" for j in range(cols)] + list(LABELS)
    w = TimeseriesWriter(tmp_path / "ts.csv")
    w.open(names)
    w.write(block[:50], labels[:50])
    w.write(block[50:], labels[50:])
    w.close()
    assert w.rows == len(block)
    df = pd.DataFrame(block, columns=names[:cols])
    for j, name in enumerate(LABELS):
        df[name] = [lab[j] for lab in labels]
    expected = df.to_csv(index=False, float_format=FLOAT_FORMAT, lineterminator="\n")
    assert (tmp_path / "ts.csv").read_text() == expected
