"""Friction models: Coulomb, viscous and Stribeck forces, kc(t), kc(x) and stiction levels."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.params import validate_section
import pytest
from sim_plant.friction import FrictionModel, make_friction


def test_kinetic_force_is_coulomb_plus_viscous_plus_stribeck():
    """F = s kc + b v + s fs exp(-(v / vs)^2), per joint, typed from the module docstring."""
    fr = FrictionModel(kc=[50.0, 30.0], viscous=[2.0, 0.5], stribeck_excess=[10.0, 0.0],
                       stribeck_velocity=0.02)
    # v / vs = +-0.5: exp(-0.25); a cube or a plain doubling of the ratio would differ
    assert fr.kinetic(0, 1.0, 0.01, 50.0) == pytest.approx(
        50.0 + 0.02 + 10.0 * math.exp(-0.25), rel=1e-15)
    assert fr.kinetic(0, -1.0, -0.01, 50.0) == pytest.approx(
        -50.0 - 0.02 - 10.0 * math.exp(-0.25), rel=1e-15)
    # v / vs = 1.5: exp(-2.25); the level is the argument, not kc
    assert fr.kinetic(0, 1.0, 0.03, 40.0) == pytest.approx(
        40.0 + 0.06 + 10.0 * math.exp(-2.25), rel=1e-15)
    # joint 1 has no Stribeck excess: Coulomb and viscous only, its own coefficient
    assert fr.kinetic(1, -1.0, -0.01, 30.0) == pytest.approx(-30.0 - 0.005, rel=1e-15)
    # far above vs the excess has vanished
    assert fr.kinetic(0, 1.0, 2.0, 50.0) == pytest.approx(50.0 + 4.0, rel=1e-15)


def test_stribeck_velocity_defaults_to_10_mm_per_s():
    fr = FrictionModel(kc=[50.0], stribeck_excess=[10.0])
    assert fr.kinetic(0, 1.0, 0.005, 50.0) == pytest.approx(
        50.0 + 10.0 * math.exp(-0.25), rel=1e-15)


def test_without_viscous_and_stribeck_terms_the_force_is_coulomb_only():
    fr = FrictionModel(kc=[50.0, 20.0])
    assert fr.kinetic(0, 1.0, 3.0, 50.0) == 50.0
    assert fr.kinetic(1, -1.0, -7.0, 20.0) == -20.0
    assert fr.static_level(1, 0.0, 0.0) == 20.0


def test_time_periodic_level_switches_amplitude_after_the_switch_time():
    """kc(t) = kc + a sin(w t), a = a1 up to and including t_switch, a2 after it."""
    fr = FrictionModel(kc=[20.0, 60.0], law='time_periodic', time_amplitudes=(3.0, 7.0),
                       time_switch=1.5, time_omega=2.0)
    assert fr.level(0, 1.0, 0.4) == pytest.approx(20.0 + 3.0 * math.sin(2.0), rel=1e-15)
    assert fr.level(0, 1.5, 0.4) == pytest.approx(20.0 + 3.0 * math.sin(3.0), rel=1e-15)
    assert fr.level(0, 2.0, 0.4) == pytest.approx(20.0 + 7.0 * math.sin(4.0), rel=1e-15)
    assert fr.level(1, 2.0, 0.4) == pytest.approx(60.0 + 7.0 * math.sin(4.0), rel=1e-15)
    assert fr.true_kc(1.0, [0.4, -3.0]) == [
        pytest.approx(20.0 + 3.0 * math.sin(2.0), rel=1e-15),
        pytest.approx(60.0 + 3.0 * math.sin(2.0), rel=1e-15)]


def test_time_periodic_defaults_are_the_papers_fig6():
    """kc(t) = kc + 5 sin(pi t) for t <= 4 s, kc + 25 sin(pi t) after."""
    fr = FrictionModel(kc=[50.0], law='time_periodic')
    assert fr.level(0, 0.25, 0.0) == pytest.approx(50.0 + 5.0 * math.sin(0.25 * math.pi))
    assert fr.level(0, 3.75, 0.0) == pytest.approx(50.0 + 5.0 * math.sin(3.75 * math.pi))
    assert fr.level(0, 4.25, 0.0) == pytest.approx(50.0 + 25.0 * math.sin(4.25 * math.pi))


def test_position_periodic_level_follows_the_harmonics_and_the_period():
    """kc(x) = kc + sum_j b_j sin(2 pi j x / L), independent of t."""
    fr = FrictionModel(kc=[40.0, 10.0], law='position_periodic',
                       position_harmonics=(4.0, -1.5), position_period=0.5)

    def want(kc, x):
        return kc + 4.0 * math.sin(2.0 * math.pi * x / 0.5) \
            - 1.5 * math.sin(4.0 * math.pi * x / 0.5)
    for x in (0.1, 0.3, -0.7):
        assert fr.level(0, 123.0, x) == pytest.approx(want(40.0, x), rel=1e-14)
    assert fr.true_kc(5.0, [0.1, 0.3]) == [
        pytest.approx(want(40.0, 0.1), rel=1e-14), pytest.approx(want(10.0, 0.3), rel=1e-14)]


def test_static_level_is_the_level_at_the_position_plus_the_stribeck_excess():
    fr = FrictionModel(kc=[50.0, 80.0], law='position_periodic', stribeck_excess=[0.0, 10.0])
    x = 0.2
    kx = 5 * math.sin(2 * math.pi * x) + 2 * math.sin(4 * math.pi * x) \
        + math.sin(6 * math.pi * x)
    assert fr.static_level(1, 0.0, x) == pytest.approx(80.0 + kx + 10.0, rel=1e-14)
    assert fr.static_level(0, 0.0, x) == pytest.approx(50.0 + kx, rel=1e-14)


def test_closed_form_and_position_dependence_flags():
    assert FrictionModel(kc=[1.0, 2.0], viscous=[0.0, 0.0],
                         stribeck_excess=[0.0, 0.0]).is_plain_coulomb
    assert not FrictionModel(kc=[1.0, 2.0], viscous=[0.0, 0.5]).is_plain_coulomb
    assert not FrictionModel(kc=[1.0, 2.0], stribeck_excess=[0.0, 3.0]).is_plain_coulomb
    assert not FrictionModel(kc=[1.0], law='time_periodic').is_plain_coulomb
    assert not FrictionModel(kc=[1.0], law='position_periodic').is_plain_coulomb
    assert FrictionModel(kc=[1.0], law='position_periodic').depends_on_position
    assert not FrictionModel(kc=[1.0], law='time_periodic').depends_on_position
    assert not FrictionModel(kc=[1.0]).depends_on_position


def test_make_friction_reads_every_plant_parameter():
    base = {'joints': ['a', 'b'], 'kc': [20.0, 60.0], 'viscous': [0.5, 1.5],
            'stribeck_excess': [3.0, 4.0], 'stribeck_velocity': 0.2}
    timed = make_friction(validate_section('plant', dict(
        base, friction_law='time_periodic', kc_time_amplitudes=[3.0, 7.0],
        kc_time_switch=1.5, kc_time_omega=2.0)))
    assert timed.level(1, 1.5, 0.0) == pytest.approx(60.0 + 3.0 * math.sin(3.0), rel=1e-15)
    assert timed.level(1, 1.6, 0.0) == pytest.approx(60.0 + 7.0 * math.sin(3.2), rel=1e-15)
    # v / vs = 0.5: Coulomb + viscous + Stribeck of joint 1
    assert timed.kinetic(1, 1.0, 0.1, 60.0) == pytest.approx(
        60.0 + 0.15 + 4.0 * math.exp(-0.25), rel=1e-15)
    assert timed.static_level(0, 1.0, 0.0) == pytest.approx(
        20.0 + 3.0 * math.sin(2.0) + 3.0, rel=1e-15)
    placed = make_friction(validate_section('plant', dict(
        base, friction_law='position_periodic', kc_position_harmonics=[4.0, -1.5],
        kc_position_period=0.5)))
    x = 0.1
    assert placed.level(0, 0.0, x) == pytest.approx(
        20.0 + 4.0 * math.sin(0.4 * math.pi) - 1.5 * math.sin(0.8 * math.pi), rel=1e-14)
