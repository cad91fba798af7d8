"""Shaping functions g: value, true derivative and chord slope (EQUATIONS.md section 2)."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.shaping import (
    ExponentialShaping, LogSigmoidShaping, make_shaping, PowerShaping, SHAPES)
import pytest

CASES = [('power', 10.0, 2.0), ('power', 3.0, 1.0), ('power', 2.0, 0.5), ('power', 4.0, 3.0),
         ('exponential', 135.0, 1.0), ('exponential', 10.0, 2.5),
         ('log_sigmoid', 270.0, 1.0), ('log_sigmoid', 5.0, 0.3)]
SPEEDS = [0.01, 0.1, 0.5, 1.0, 2.0, 7.5]


def _formula(name: str, k: float, mu: float, s: float) -> tuple[float, float]:
    """Return (g, g') from the table of EQUATIONS.md section 2."""
    if name == 'power':
        return k * s ** mu, k * mu * s ** (mu - 1.0)
    if name == 'exponential':
        return -k * math.exp(-mu * s), k * mu * math.exp(-mu * s)
    q = math.exp(-mu * s)
    return -k * math.log(1.0 + q), k * mu * q / (1.0 + q)


@pytest.mark.parametrize('name,k,mu', CASES)
def test_value_and_slope_match_the_table(name, k, mu):
    g = make_shaping(name, k, mu)
    for s in SPEEDS:
        value, slope = _formula(name, k, mu, s)
        assert g.value(s) == pytest.approx(value, rel=1e-13)
        assert g.slope(s) == pytest.approx(slope, rel=1e-13)


@pytest.mark.parametrize('name,k,mu', CASES)
def test_slope_is_the_numeric_derivative(name, k, mu):
    g = make_shaping(name, k, mu)
    for s in SPEEDS:
        h = 1e-5 * s
        numeric = (g.value(s + h) - g.value(s - h)) / (2.0 * h)
        assert g.slope(s) == pytest.approx(numeric, rel=1e-7)
        assert g.slope(s) > 0.0


@pytest.mark.parametrize('name,k,mu', CASES)
def test_chord_is_the_difference_quotient(name, k, mu):
    g = make_shaping(name, k, mu)
    for s0 in [0.0] + SPEEDS:
        for s1 in SPEEDS:
            if s1 == s0:
                continue
            quotient = (g.value(s1) - g.value(s0)) / (s1 - s0)
            assert g.chord(s0, s1) == pytest.approx(quotient, rel=1e-11)
            # the chord is symmetric in its two speeds
            assert g.chord(s1, s0) == pytest.approx(g.chord(s0, s1), rel=1e-13)


@pytest.mark.parametrize('name,k,mu', CASES)
def test_chord_tends_to_the_slope(name, k, mu):
    g = make_shaping(name, k, mu)
    for s in SPEEDS:
        errors = [abs(g.chord(s, s + d) - g.slope(s)) for d in (1e-1 * s, 1e-2 * s, 1e-3 * s)]
        # first-order convergence: each tenfold shrink cuts the error about tenfold
        if errors[0] > 1e-12 * g.slope(s):
            assert errors[1] < 0.2 * errors[0]
            assert errors[2] < 0.2 * errors[1]
        assert g.chord(s, s) == g.slope(s)


@pytest.mark.parametrize('name,k,mu', CASES)
def test_chord_has_no_cancellation_for_tiny_intervals(name, k, mu):
    g = make_shaping(name, k, mu)
    for s in SPEEDS:
        for d in (1e-9, 1e-12, 1e-14):
            s1 = s + d * s
            ds = s1 - s  # exact (Sterbenz): the interval the chord really spans
            # the chord equals g' at the midpoint up to O(g''' ds^2), i.e. to rounding here;
            # a naive difference quotient would be off by ~eps / d (up to 1e-2)
            mid = g.slope(s + 0.5 * ds)
            assert g.chord(s, s1) == pytest.approx(mid, rel=1e-12)
            assert g.chord(s1, s) == pytest.approx(mid, rel=1e-12)
    naive = (g.value(1.0 + 1e-12) - g.value(1.0)) / 1e-12
    if name != 'power' or mu != 1.0:
        assert abs(naive - g.slope(1.0)) > 1e-6 * g.slope(1.0)  # what the chord avoids


def test_slope_at_rest():
    """g'(0): k mu (exponential), k mu / 2 (log-sigmoid), 0 for Friedland-Park mu > 1."""
    assert ExponentialShaping(135.0, 1.0).slope(0.0) == 135.0
    assert LogSigmoidShaping(270.0, 1.0).slope(0.0) == 135.0
    assert PowerShaping(10.0, 2.0).slope(0.0) == 0.0
    assert PowerShaping(10.0, 1.0).slope(0.0) == 10.0
    assert PowerShaping(10.0, 0.5).slope(0.0) == math.inf
    # chord from rest: g(s1) - g(0) over s1
    assert PowerShaping(10.0, 2.0).chord(0.0, 0.3) == pytest.approx(3.0, rel=1e-15)


def test_log_sigmoid_slope_is_bounded_and_falls_with_speed():
    g = LogSigmoidShaping(270.0, 1.0)
    slopes = [g.slope(s) for s in (0.0, 0.1, 1.0, 10.0)]
    assert all(a > b for a, b in zip(slopes, slopes[1:]))
    assert slopes[0] <= 270.0 / 2.0


def test_factory_and_bad_gains():
    assert set(SHAPES) == {'power', 'exponential', 'log_sigmoid'}
    assert isinstance(make_shaping('exponential', 1.0, 1.0), ExponentialShaping)
    with pytest.raises(ValueError, match='unknown shape'):
        make_shaping('cubic', 1.0, 1.0)
    for k, mu in ((0.0, 1.0), (1.0, 0.0), (-1.0, 1.0), (math.nan, 1.0)):
        with pytest.raises(ValueError):
            make_shaping('power', k, mu)


@pytest.mark.parametrize('name,k,mu', CASES)
def test_chord_of_a_huge_slow_down_is_finite_and_exact(name, k, mu):
    # a diverging loop (thousands of m/s) must not crash the estimator: e^(mu ds) overflows,
    # and so does (s1 / s0)^mu from a speed of next to nothing
    g = make_shaping(name, k, mu)
    for s0, s1 in ((800.0 / mu, 0.0), (5000.0, 0.5), (1e6, 2.0), (1e-300, 1e3)):
        chord = g.chord(s0, s1)
        assert math.isfinite(chord)
        values = [k * s ** mu if name == 'power' else _formula(name, k, mu, s)[0]
                  for s in (s0, s1)]
        assert chord == pytest.approx((values[1] - values[0]) / (s1 - s0), rel=1e-9)
        assert g.chord(s1, s0) == pytest.approx(chord, rel=1e-12)


def test_error_messages_and_repr():
    with pytest.raises(ValueError, match="^unknown shape 'cubic'; known: power, exponential, "
                                         'log_sigmoid$'):
        make_shaping('cubic', 1.0, 1.0)
    with pytest.raises(ValueError, match=r'^power: k and mu must be > 0, got k=0\.0, mu=1\.0$'):
        make_shaping('power', 0.0, 1.0)
    assert repr(make_shaping('log_sigmoid', 270.0, 0.5)) == 'LogSigmoidShaping(k=270, mu=0.5)'


@pytest.mark.parametrize('name,k,mu', CASES + [('exponential', 1e3, 800.0)])
def test_chord_function_is_the_chord_to_the_bit(name, k, mu):
    g = make_shaping(name, k, mu)
    fast = g.chord_function()
    speeds = [0.0, 1e-300, 1e-9, 0.3, 1.0, 2.0, 1e3] + SPEEDS
    for s0 in speeds:
        for s1 in speeds:       # equal speeds, tiny steps, a huge slow-down (mu ds > 700)
            want = g.chord(s0, s1)
            got = fast(s0, s1)
            assert got == want or (math.isnan(got) and math.isnan(want)), (s0, s1, got, want)
