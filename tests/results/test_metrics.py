"""Errors and summaries on synthetic series with known answers."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hwbc_cli.experiment.quantities import PER_RUN, QUANTITIES, position_error, rotation_error
from hwbc_cli.results.metrics import SUMMARY_COLUMNS, summarize

TOL = 1e-12
DT = 1e-3


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula (independent of the code under test)."""
    k = axis / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def series(t: np.ndarray, **columns: np.ndarray) -> pd.DataFrame:
    return pd.DataFrame({"t": t, **columns})


def test_position_error_is_euclidean_per_row():
    x = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    assert np.allclose(position_error(x, np.zeros(3)), [3.0, 0.0, 5.0], atol=TOL)
    assert position_error(np.array([1.0, 1.0, 1.0]), np.array([1.0, 1.0, 0.0])) == pytest.approx(1.0)


def test_rotation_error_of_identity_is_zero():
    assert rotation_error(np.eye(3), np.eye(3)) == 0.0
    R = rotation(np.array([0.3, -0.2, 0.9]), 1.1)
    assert rotation_error(R, R) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("angle", [1e-9, 1e-4, 0.3, 1.0, 2.5, math.pi - 1e-4, math.pi - 1e-9, math.pi])
def test_rotation_error_recovers_angle_about_random_axis(angle):
    rng = np.random.default_rng(7)
    axes = rng.normal(size=(20, 3))
    R_d = np.stack([rotation(rng.normal(size=3), rng.uniform(0, 3)) for _ in range(20)])
    R = np.einsum("nij,njk->nik", R_d, np.stack([rotation(a, angle) for a in axes]))  # R_dᵀ R = Exp(angle·a)
    assert np.allclose(rotation_error(R, R_d), angle, atol=1e-12, rtol=0)


def test_rotation_error_is_symmetric_in_direction():
    R = rotation(np.array([1.0, 1.0, 0.0]), 0.7)
    assert rotation_error(R, np.eye(3)) == pytest.approx(rotation_error(np.eye(3), R), abs=TOL)
    assert rotation_error(R, np.eye(3)) == pytest.approx(0.7, abs=TOL)


def test_summary_of_constant_error():
    t = np.arange(-1.0, 5.0 + DT / 2, DT)
    e = np.where(t >= 0, 0.02, 10.0)  # the settling phase (t < 0) must be ignored
    out = summarize(series(t, com_pos_err=e), "s", "hro", ["com_pos_err"], 1.0)
    assert tuple(out.columns) == SUMMARY_COLUMNS and len(out) == 1
    row = out.iloc[0]
    assert (row.scenario, row.variant, row.quantity, row.unit) == ("s", "hro", "com_pos_err", "m")
    assert row.peak == pytest.approx(0.02, abs=TOL) and row.rms == pytest.approx(0.02, abs=TOL)
    assert row.steady_state == pytest.approx(0.02, abs=TOL)


def test_sine_rms_is_amplitude_over_root_two_and_peak_is_amplitude():
    A, f = 0.3, 2.0
    t = np.arange(0.0, 10.0, DT)  # whole periods
    e = A * np.sin(2 * np.pi * f * t + 0.1)
    row = summarize(series(t, hand_r_rot_err=e), "s", "v", ["hand_r_rot_err"], 1.0).iloc[0]
    assert row.unit == "rad"
    assert row.rms == pytest.approx(A / math.sqrt(2), rel=1e-6)
    assert row.peak == pytest.approx(A, rel=1e-5)
    assert abs(row.steady_state) < 1e-3  # mean of a sine over whole periods


def test_steady_state_of_decaying_exponential_is_mean_over_last_window():
    t = np.arange(0.0, 8.0 + DT / 2, DT)
    e = 0.01 + 0.05 * np.exp(-t / 0.5)
    row = summarize(series(t, com_rot_err=e), "s", "v", ["com_rot_err"], 2.0).iloc[0]
    exact = 0.01 + 0.05 * 0.5 * (math.exp(-6.0 / 0.5) - math.exp(-8.0 / 0.5)) / 2.0
    assert row.steady_state == pytest.approx(exact, rel=1e-4)
    assert row.peak == pytest.approx(0.06, abs=TOL)


def test_summary_has_one_row_per_quantity_and_rejects_unknown():
    t = np.arange(0.0, 1.0, DT)
    curves = [q for q in QUANTITIES if q not in PER_RUN]  # per-run ones: test_push_metrics.py
    df = series(t, **{q: np.full_like(t, i + 1.0) for i, q in enumerate(curves)})
    out = summarize(df, "s", "v", curves, 0.5)
    assert list(out.quantity) == curves and list(out.peak) == [float(i + 1) for i in range(len(curves))]
    with pytest.raises(ValueError, match="unknown quantity"):
        summarize(df, "s", "v", ["hand_pos_err"], 0.5)
    with pytest.raises(ValueError, match="no column"):
        summarize(df.drop(columns="com_pos_err"), "s", "v", ["com_pos_err"], 0.5)


def test_summary_without_rows_after_zero_is_nan():
    row = summarize(
        series(np.array([-0.2, -0.1]), com_pos_err=np.array([1.0, 2.0])), "s", "v", ["com_pos_err"], 1.0
    ).iloc[0]
    assert math.isnan(row.peak) and math.isnan(row.rms) and math.isnan(row.steady_state)
