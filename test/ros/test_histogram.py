"""WindowedHistogram: percentiles of the last N samples (what /diagnostics reports)."""

from __future__ import annotations

from adaptive_friction_ros.ros.histogram import WindowedHistogram
import numpy as np
import pytest


def _nearest_rank(values, q: float) -> float:
    """Return the q-th percentile by the nearest-rank rule, written out (no interpolation)."""
    ordered = sorted(values)
    rank = max(1, int(np.ceil(q / 100.0 * len(ordered))))
    return ordered[rank - 1]


@pytest.mark.parametrize('q', [50.0, 90.0, 99.0, 100.0])
def test_percentile_is_the_nearest_rank_to_within_one_bin(q):
    rng = np.random.default_rng(7)
    values = rng.gamma(2.0, 150.0, 5000)          # skewed, like wake-up lags in us
    hist = WindowedHistogram(window=10000, bin_width=1.0, limit=20000.0)
    for v in values:
        hist.add(float(v))
    want = _nearest_rank(values, q)
    got = hist.percentile(q)
    # reported as the upper edge of the sample's bin
    assert want <= got <= want + 1.0, (q, got, want)


def test_only_the_last_window_counts():
    hist = WindowedHistogram(window=100, bin_width=1.0, limit=1000.0)
    for _ in range(100):
        hist.add(900.0)                           # an old burst of large values ...
    for _ in range(100):
        hist.add(10.5)                            # ... pushed out by the window
    assert len(hist) == 100
    assert hist.percentile(100.0) == 11.0 and hist.percentile(50.0) == 11.0
    hist.add(500.0)
    assert hist.percentile(100.0) == 501.0 and hist.percentile(50.0) == 11.0


def test_values_beyond_the_limit_are_reported_as_they_were():
    hist = WindowedHistogram(window=10, bin_width=10.0, limit=100.0)
    for v in (5.0, 7.0, 3.0, 250000.0):
        hist.add(v)
    assert hist.percentile(100.0) == 250000.0     # an outlier is not clipped to the limit
    assert hist.percentile(50.0) == 10.0
    for _ in range(10):                           # the outlier leaves the window
        hist.add(1.0)
    assert hist.percentile(100.0) == 10.0


def test_empty_and_bad_arguments():
    hist = WindowedHistogram(window=4, bin_width=1.0, limit=10.0)
    assert hist.percentile(99.0) is None and len(hist) == 0
    with pytest.raises(ValueError):
        WindowedHistogram(window=0, bin_width=1.0, limit=10.0)
    with pytest.raises(ValueError):
        WindowedHistogram(window=4, bin_width=10.0, limit=5.0)


def test_several_percentiles_in_one_pass():
    rng = np.random.default_rng(11)
    values = np.concatenate([rng.gamma(2.0, 40.0, 3000), [30000.0, 25000.0]])   # 2 outliers
    rng.shuffle(values)
    hist = WindowedHistogram(window=4096, bin_width=1.0, limit=20000.0)
    for v in values:
        hist.add(float(v))
    qs = (99.99, 50.0, 99.0, 100.0, 10.0)             # any order, answered in that order
    got = hist.percentiles(*qs)
    for q, value in zip(qs[:3] + qs[4:], got[:3] + got[4:]):
        want = _nearest_rank(values, q)
        if want > 20000.0:
            assert value == max(values)               # the last bin reports its largest
        else:
            assert want <= value <= want + 1.0, (q, value, want)
    assert got[3] == 30000.0
    assert WindowedHistogram(window=4, bin_width=1.0, limit=10.0).percentiles(50.0, 99.0) == \
        [None, None]


def test_a_sample_that_leaves_the_window_leaves_its_bin():
    # old and new samples close together: a sample that still counted after the window
    # moved past it shows in every percentile below 100
    hist = WindowedHistogram(window=50, bin_width=1.0, limit=1000.0)
    for _ in range(50):
        hist.add(40.5)                            # bin 40 (block 0)
    for _ in range(50):
        hist.add(3.5)                             # bin 3 (block 0) pushes them all out
    assert hist.percentiles(1.0, 50.0, 100.0) == [4.0, 4.0, 4.0]
    for _ in range(25):
        hist.add(40.5)
    assert hist.percentiles(50.0, 51.0, 100.0) == [4.0, 41.0, 41.0]


def test_the_nearest_rank_of_a_low_percentile_and_of_one_sample():
    hist = WindowedHistogram(window=8, bin_width=1.0, limit=100.0)
    hist.add(7.2)
    assert hist.percentiles(0.0, 50.0, 100.0) == [8.0, 8.0, 8.0]
    hist.add(2.1)                                 # rank max(1, ceil(q n / 100)) of 2
    assert hist.percentiles(0.0, 50.0, 50.1, 100.0) == [3.0, 3.0, 8.0, 8.0]
    hist.add(-5.0)                                # below 0: counted in the first bin
    assert hist.percentile(0.0) == 1.0
