"""References: carrying a sample to another time by its own derivatives (sample_at)."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.references import Reference, sample_at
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
