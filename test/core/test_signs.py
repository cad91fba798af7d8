"""The shared sign and saturation rules: sgn(0) = 0, a limit of 0 means no limit."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.signs import saturate, sgn


def test_sgn():
    assert [sgn(x) for x in (2.5, -1e-300, 0.0, -0.0, math.nan)] == [1.0, -1.0, 0.0, 0.0, 0.0]


def test_saturate_clips_in_place_and_reports_it():
    values = [0.8, -2.0, 7.0, 3.0]
    assert saturate(values, [0.5, 0.25, 0.0, 3.0]) is True
    # below-1 limits clip to +-lim by the sign of the value; 0 = no limit; |u| = lim is kept
    assert values == [0.5, -0.25, 7.0, 3.0]
    values = [3.0, -1.0]
    assert saturate(values, [3.0, 1.0]) is False and values == [3.0, -1.0]
    assert saturate([], []) is False


def test_dead_zone_zeroes_speeds_strictly_below_the_threshold_per_joint():
    from adaptive_friction_ros.core.signs import dead_zone
    got = dead_zone([0.02, -0.029, 0.03, -0.5], [0.03, 0.03, 0.03, 0.6])
    assert got == [0.0, 0.0, 0.03, 0.0]
    assert dead_zone([0.01, -0.01], [0.0, 0.0]) == [0.01, -0.01]     # v_eps 0: no dead zone
    assert dead_zone([], []) == []
