"""Integer-nanosecond step times: the period of a rate, the one conversion, step times."""

from __future__ import annotations

from adaptive_friction_ros.core.timebase import NS_PER_S, period_ns, seconds, step_time_ns
import pytest


def test_period_of_a_rate_in_nanoseconds():
    assert period_ns(1000.0) == 1_000_000
    assert period_ns(0.5) == 2 * NS_PER_S          # rates below 1 Hz are allowed
    assert period_ns(3.0) == 333_333_333            # rounded to the nearest ns
    assert period_ns(1e9) == 1 and period_ns(3e9) == 1   # at least 1 ns


@pytest.mark.parametrize('rate', [0.0, -5.0, float('nan')])
def test_a_rate_must_be_positive(rate):
    with pytest.raises(ValueError, match=rf'^rate_hz must be > 0, got {rate!r}$'):
        period_ns(rate)


def test_step_times_and_seconds():
    assert step_time_ns(3, 1_000_000) == 3_000_000
    assert isinstance(step_time_ns(3, 1_000_000), int)
    assert seconds(step_time_ns(1500, 1_000_000)) == 1.5
