"""References: carrying a sample to another time by its own derivatives (sample_at)."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.references import (
    make_reference, Reference, sample_at, square_half_period)
import pytest


def _sine() -> Reference:
    return Reference(shape=['sine'], amplitude=[1.0], period=[2.0], offset=[0.3])


@pytest.mark.parametrize('dt', [1e-3, -1e-3, 5e-4, 2e-3])
def test_sample_at_is_the_reference_to_third_order(dt):
    """For xd = c + sin(pi t): the Taylor step of order 2 errs by |xd'''| dt^3 / 6 at most."""
    ref, t = _sine(), 0.37
    pos, vel, _ = sample_at(ref.sample(t), dt)
    want_pos, want_vel, _ = ref.sample(t + dt)
    w = math.pi
    assert abs(pos[0] - want_pos[0]) <= w ** 3 * abs(dt) ** 3 / 6 + 1e-15
    assert abs(vel[0] - want_vel[0]) <= w ** 3 * dt * dt / 2 + 1e-15
    # and it is much better than holding the sample (the error it removes, vd dt)
    assert abs(pos[0] - want_pos[0]) < 1e-3 * abs(ref.sample(t)[0][0] - want_pos[0])


def test_sample_at_zero_is_the_sample_itself():
    sample = _sine().sample(0.1)
    assert sample_at(sample, 0.0) is sample     # lockstep: bit-identical, no new lists


def test_sample_at_a_square_wave_holds_the_level():
    ref = Reference(shape=['square'], amplitude=[1.0], period=[2.0], offset=[0.0])
    assert sample_at(ref.sample(0.2), 0.003) == ([1.0], [0.0], [0.0])


def test_square_wave_levels_over_several_periods():
    """+A on [0, p/2) of every period, -A on [p/2, p), around the offset."""
    ref = Reference(shape=['square'], amplitude=[1.5], period=[2.0], offset=[0.25])
    for t, want in ((0.0, 1.75), (0.999, 1.75), (1.0, -1.25), (1.999, -1.25), (2.2, 1.75),
                    (2.4, 1.75), (3.2, -1.25), (4.4, 1.75), (5.0, -1.25)):
        assert ref.sample(t) == ([want], [0.0], [0.0]), t


def test_sine_and_constant_samples_written_out():
    """Sine: c + A sin(w t), A w cos(w t), -A w^2 sin(w t) with w = 2 pi / p; constant: c."""
    ref = Reference(shape=['sine', 'constant'], amplitude=[1.5, 9.0], period=[0.8, 1.0],
                    offset=[0.3, 0.7])
    t, w = 0.37, 2.0 * math.pi / 0.8
    pos, vel, acc = ref.sample(t)
    assert pos[0] == pytest.approx(0.3 + 1.5 * math.sin(w * t), rel=1e-14)
    assert vel[0] == pytest.approx(1.5 * w * math.cos(w * t), rel=1e-14)
    assert acc[0] == pytest.approx(-1.5 * w * w * math.sin(w * t), rel=1e-14)
    assert (pos[1], vel[1], acc[1]) == (0.7, 0.0, 0.0)


def test_square_half_period_is_half_the_shortest_period():
    assert square_half_period({'shape': ['square', 'square'], 'period': [3.0, 2.0]}) == 1.0
    assert square_half_period({'shape': ['square', 'sine'], 'period': [2.0, 2.0]}) is None
    assert square_half_period({}) is None
    # no shapes listed (a trace's meta without its reference section): not known square
    assert square_half_period({'period': [4.0]}) is None
    assert square_half_period({'shape': [], 'period': [4.0]}) is None
    assert square_half_period({'shape': ['square'], 'period': [4.0]}) == 2.0


def test_make_reference_reads_its_section():
    ref = make_reference({'shape': ['sine'], 'amplitude': [2.0], 'period': [4.0],
                          'offset': [-1.0]})
    (pos,), (vel,), (acc,) = ref.sample(1.0)      # a quarter period: sin = 1, cos = 0
    assert pos == pytest.approx(1.0, abs=1e-15) and vel == pytest.approx(0.0, abs=1e-14)
    assert acc == pytest.approx(-2.0 * (math.pi / 2.0) ** 2, rel=1e-14)
