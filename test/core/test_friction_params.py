"""
adaptive_friction_ros/core/friction_params.py: a Coulomb level below zero is refused.

Expected bounds from the laws themselves: kc(t) = kc + a sin(w t) is lowest at kc - a;
a single harmonic b sin(2 pi x / L) is lowest at -|b| (x = 3 L / 4, one of the 4096
points); the paper's harmonics (5, 2, 1) reach about -6.30 (a grid of 10^6 points here).
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.friction_params import check_friction_rules, \
    lowest_harmonic_sum
from adaptive_friction_ros.core.params import ParameterError, validate_section
from adaptive_friction_ros.core.scenarios import load_scenario, ScenarioError
import numpy as np
import pytest


def _plant(**values):
    return validate_section('plant', dict({'joints': ['a', 'b']}, **values))


def test_an_amplitude_above_the_smallest_kc_is_refused_with_its_key():
    values = _plant(kc=[50.0, 20.0], friction_law='time_periodic',
                    kc_time_amplitudes=[5.0, 25.0])
    with pytest.raises(ParameterError, match=r'kc 20 - a 25') as caught:
        check_friction_rules('plant', values)
    assert caught.value.key == 'plant.kc_time_amplitudes'
    # the bound itself is allowed (kc(t) touches 0), and so is any amplitude without a sine
    check_friction_rules('plant', _plant(kc=[50.0, 25.0], friction_law='time_periodic',
                                         kc_time_amplitudes=[5.0, 25.0]))
    check_friction_rules('plant', _plant(kc=[0.0], friction_law='time_periodic',
                                         kc_time_omega=0.0))


def test_other_laws_ignore_the_amplitudes_they_do_not_use():
    check_friction_rules('plant', _plant(kc=[0.0], friction_law='constant'))
    check_friction_rules('plant', _plant(kc=[1.0], friction_law='time_periodic',
                                         kc_time_amplitudes=[1.0, 0.5],
                                         kc_position_harmonics=[50.0]))
    check_friction_rules('plant', _plant(kc=[1.0], friction_law='position_periodic',
                                         kc_time_amplitudes=[50.0, 50.0],
                                         kc_position_harmonics=[1.0]))


def test_the_lowest_harmonic_sum_is_the_laws_minimum():
    assert lowest_harmonic_sum([5.0]) == pytest.approx(-5.0, abs=1e-12)
    assert lowest_harmonic_sum([-3.0]) == pytest.approx(-3.0, abs=1e-12)
    x = np.linspace(0.0, 1.0, 1_000_001)
    fine = np.min(sum(b * np.sin(2 * math.pi * (i + 1) * x)
                      for i, b in enumerate([5.0, 2.0, 1.0])))
    low = lowest_harmonic_sum([5.0, 2.0, 1.0])
    assert -6.31 < fine <= low < fine + 1e-4


def test_harmonics_that_take_kc_x_below_zero_are_refused():
    law = {'friction_law': 'position_periodic', 'kc_position_harmonics': [5.0, 2.0, 1.0]}
    check_friction_rules('plant', _plant(kc=[6.31], **law))
    with pytest.raises(ParameterError, match='least harmonic sum -6.3') as caught:
        check_friction_rules('plant', _plant(kc=[6.29, 50.0], **law))
    assert caught.value.key == 'plant.kc_position_harmonics'
    check_friction_rules('plant', _plant(kc=[5.0001], friction_law='position_periodic',
                                         kc_position_harmonics=[5.0]))
    with pytest.raises(ParameterError):
        check_friction_rules('plant', _plant(kc=[4.9999], friction_law='position_periodic',
                                             kc_position_harmonics=[5.0]))


def test_a_scenario_with_a_negative_level_is_a_one_line_error():
    with pytest.raises(ScenarioError, match='plant.kc_time_amplitudes') as caught:
        load_scenario('fig6', ['plant.kc=[20.0]'])
    assert '\n' not in str(caught.value)
    with pytest.raises(ScenarioError, match='plant.kc_position_harmonics'):
        load_scenario('fig8', ['plant.kc=[6.0]'])
    assert load_scenario('fig6').params['plant']['kc'] == [50.0]       # the paper's: allowed
