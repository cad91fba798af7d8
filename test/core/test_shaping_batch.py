"""The chord slopes over arrays equal the scalar shapes' chords (core/shaping_batch.py)."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.shaping import make_shaping
from adaptive_friction_ros.core.shaping_batch import chord
import numpy as np
import pytest

pytestmark = pytest.mark.filterwarnings('ignore::RuntimeWarning')  # branches not taken

CASES = [('power', 10.0, 2.0), ('power', 3.0, 1.0), ('power', 2.0, 0.5),
         ('exponential', 135.0, 1.0), ('exponential', 5.0, 400.0),
         ('log_sigmoid', 270.0, 1.0), ('log_sigmoid', 2.0, 300.0)]


def _pairs():
    rng = np.random.default_rng(7)
    a = np.abs(rng.normal(0.0, 1.0, 400))
    b = np.abs(a + rng.normal(0.0, 1e-3, 400))
    s0 = np.concatenate([a, a, [0.0, 0.0, 0.3, 0.0, 5.0, 1e-9, 1e-300, 1e3]])
    s1 = np.concatenate([b, a[::-1], [0.0, 0.7, 0.3, 1e-12, 0.0, 2e-9, 1e3, 1e-300]])
    return s0, s1


@pytest.mark.parametrize('name, k, mu', CASES)
def test_chord_equals_the_scalar_shape(name, k, mu):
    s0, s1 = _pairs()
    shape = make_shaping(name, k, mu)
    expected = np.array([shape.chord(float(a), float(b)) for a, b in zip(s0, s1)])
    got = chord(name, k, mu, s0, s1)
    finite = np.isfinite(expected)
    assert np.array_equal(finite, np.isfinite(got))
    assert np.array_equal(expected[~finite], got[~finite])
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-13, atol=0.0)


def test_exponential_chord_of_a_large_slow_down_is_the_plain_difference():
    # -mu ds > 700: expm1 would overflow; both forms give the finite difference quotient
    k, mu, s0, s1 = 2.0, 400.0, 3.0, 0.5
    expected = (-k * math.exp(-mu * s1) + k * math.exp(-mu * s0)) / (s1 - s0)
    assert chord('exponential', k, mu, np.array([s0]), np.array([s1]))[0] == \
        pytest.approx(expected, rel=1e-15)


def test_unknown_shape():
    with pytest.raises(ValueError, match='unknown shape'):
        chord('cubic', 1.0, 1.0, np.zeros(1), np.zeros(1))
