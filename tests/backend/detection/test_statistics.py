"""The no-fault statistics against independent references (scipy.stats, exact sums)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from backend.detection import DetectionError, FaultOrders, diagnose, get_bearing, shaft_rate_hz
from backend.detection.diagnosis import _families
from backend.detection.indicators import (
    comb_layout,
    comb_log_p,
    line_log_p,
    log_chi2_sf_even,
    log_tail_sum_median_ratio,
)


def exact_log_chi2_sf_even(x: float, j: int) -> float:
    """ln(exp(-x/2) sum_{i<j} (x/2)^i / i!) with Python's arbitrary-range integers and logs."""
    h = x / 2
    logs = [i * math.log(h) - math.lgamma(i + 1) for i in range(j)] if h > 0 else [0.0]
    top = max(logs)
    return top + math.log(sum(math.exp(v - top) for v in logs)) - h


def test_chi_square_tail_matches_scipy_where_scipy_does_not_underflow() -> None:
    """To 1e-10 relative or 1e-15 absolute in ln p (p near 1: scores of 1e-12)."""
    x = np.array([0.0, 0.5, 3.0, 12.0, 40.0, 150.0, 600.0])
    for j in (1, 2, 3, 6, 9):
        expected = stats.chi2.logsf(x, 2 * j)
        got = log_chi2_sf_even(x, np.full(x.shape, j))
        assert np.allclose(got, expected, rtol=1e-10, atol=1e-15)


def test_chi_square_tail_stays_exact_beyond_double_underflow() -> None:
    """Strong faults have p-values far below 1e-300: the tail continues in logs, with no jump
    where the computation switches from the incomplete gamma function to the series."""
    j = np.array([1, 3, 6, 6, 6, 9])
    x = np.array([1380.0, 1400.0, 1390.0, 1410.0, 5000.0, 20000.0])
    got = log_chi2_sf_even(x, j)
    expected = [exact_log_chi2_sf_even(float(v), int(k)) for v, k in zip(x, j, strict=True)]
    assert np.all(np.isfinite(got))
    assert np.allclose(got, expected, rtol=1e-12)


def test_tail_tables_follow_the_exact_tails_over_their_whole_range() -> None:
    """``line_log_p`` and ``comb_log_p`` (a near table, a far table, the exact function
    beyond) against the exact tails at random points from 0 to beyond the far tables: within
    1e-4 in ln p (2e-3 for the chi-square near table's first steps, where ln p bends most)."""
    rng = np.random.default_rng(7)
    ratio = np.concatenate((rng.uniform(0, 64, 4000), np.exp(rng.uniform(4.1, 24, 4000))))
    width = rng.integers(1, 7, ratio.size)
    for n in (41, 201):
        got = line_log_p(ratio, width, n)
        assert np.max(np.abs(got - log_tail_sum_median_ratio(ratio, width, n))) < 1e-4
    fisher = np.concatenate((rng.uniform(0, 512, 4000), rng.uniform(512, 2e4, 4000)))
    lines = rng.integers(1, 21, fisher.size)
    error = np.abs(comb_log_p(fisher, lines) - log_chi2_sf_even(fisher, lines))
    assert np.max(error[fisher > 4]) < 1e-4 and np.max(error) < 2e-3


def test_window_whose_sum_overflows_is_refused() -> None:
    bearing = get_bearing("axlebox-trb-130x240")
    x = np.full(25_600, 1e308)
    with pytest.raises(DetectionError, match="overflows double precision"):
        diagnose(x, 25_600.0, shaft_rate_hz(300.0, 0.46), bearing)


@pytest.mark.parametrize("shaft_hz", [10.0, 28.8])
@pytest.mark.parametrize("order", [2.0, 2.5, 3.0, 6.0, 9.9, 12.1, 15.0])
@pytest.mark.parametrize("fault", ["outer", "inner"])
def test_the_series_multiplicity_bounds_the_combs_one_line_enters(
    shaft_hz: float, order: float, fault: str
) -> None:
    """The series threshold is corrected for the combs one SES line of another origin can
    enter (``CombLayout.multiplicity``): for a line over one or two bins, anywhere, the
    combs whose line windows (2h bins for harmonic h) read it, each counted for the series
    it enters (4 for an inner-race sideband above the carrier: the pairs, the harmonics and
    either side), must not exceed it; with few combs (low speed, low order) the inner race's
    four series per comb count (the bound was the comb count alone until session 9)."""
    other = 1.222 * order if fault == "outer" else 0.818 * order
    orders = FaultOrders(order, other, 0.45, 2.0)
    if fault == "inner":
        orders = FaultOrders(other, order, 0.45, 2.0)
    layout = comb_layout(_families(orders, shaft_hz, 3), shaft_hz, 1.0, 0.02, 0.08, 2600)
    t = layout.table
    bins = np.arange(1, 2500)
    for f in (0, 1):
        cols = np.flatnonzero(t.family == f)
        pairs = t.pair_family[t.family[cols]]
        weight = np.where(pairs, 3.0 * (t.sideband[cols] > 0) + 1.0, 1.0)
        first = layout.start[:, cols, None]
        reads = (first <= bins + 1) & (bins < first + layout.width[cols, None])  # b or b + 1
        entered = (reads * weight[None, :, None]).sum(axis=(0, 1)).max()
        assert entered <= layout.multiplicity[f]
