"""Parameter tables: defaults, broadcasting, and errors that name the key."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.params import (
    ParameterError, parse_override, SECTIONS, spec_for, validate_section)
import pytest


def test_every_section_validates_its_defaults():
    for section, specs in SECTIONS.items():
        out = validate_section(section, {})
        assert set(out) == {s.name for s in specs}
        for spec in specs:
            assert spec.description, f'{section}.{spec.name} has no description'


def test_per_joint_arrays_are_broadcast():
    out = validate_section('estimator', {'joints': ['a', 'b'], 'k': 12.0, 'shape': 'power'})
    assert out['k'] == [12.0, 12.0] and out['shape'] == ['power', 'power']
    assert out['khat_max'] == [1e4, 1e4]
    with pytest.raises(ParameterError, match=r'estimator\.k: has 3 entries for 2 joints'):
        validate_section('estimator', {'joints': ['a', 'b'], 'k': [1.0, 2.0, 3.0]})


@pytest.mark.parametrize('values,key,reason', [
    ({'kk': 1.0}, 'estimator.kk', 'unknown parameter'),
    ({'k': [-135.0]}, 'estimator.k[0]', 'below the range'),
    ({'k': [0.0]}, 'estimator.k[0]', 'must be > 0'),
    ({'k': [math.nan]}, 'estimator.k[0]', 'NaN'),
    ({'mu': math.nan}, 'estimator.mu[0]', 'NaN'),
    ({'gain_P': math.nan}, 'estimator.gain_P', 'NaN'),
    ({'k': ['abc']}, 'estimator.k[0]', 'expected a number'),
    ({'k': [True]}, 'estimator.k[0]', 'expected a number'),
    ({'shape': ['cubic']}, 'estimator.shape[0]', 'is not one of power, exponential'),
    ({'law': 'kalman'}, 'estimator.law', 'is not one of'),
    ({'coupled': 'yes'}, 'estimator.coupled', 'expected true or false'),
    ({'khat_max': [2e9]}, 'estimator.khat_max[0]', 'above the range'),
    ({'joints': ['a', 'a']}, 'estimator.joints', 'unique'),
    ({'joints': []}, 'estimator.joints', 'must not be empty'),
])
def test_bad_values_name_the_key(values, key, reason):
    with pytest.raises(ParameterError) as info:
        validate_section('estimator', values)
    assert info.value.key == key
    assert reason in info.value.reason
    assert '\n' not in str(info.value) and str(info.value).startswith(key + ': ')


def test_int_and_fixed_length_parameters():
    assert validate_section('plant', {'substeps': 4.0})['substeps'] == 4
    with pytest.raises(ParameterError, match='expected an integer'):
        validate_section('plant', {'substeps': 2.5})
    with pytest.raises(ParameterError, match='needs exactly 2 entries'):
        validate_section('plant', {'link_masses': [1.0, 2.0, 3.0]})


def test_parse_override():
    assert parse_override('estimator.k=100') == ('estimator', 'k', 100)
    assert parse_override('estimator.shape=[power]') == ('estimator', 'shape', ['power'])
    assert parse_override('controller.compensate=false') == ('controller', 'compensate', False)
    assert parse_override('estimator.law=fixed') == ('estimator', 'law', 'fixed')
    section, name, value = parse_override('estimator.gain_P=nan')
    assert math.isnan(value)
    for bad, key in (('estimator.k', 'estimator.k'), ('k=1', 'k=1'),
                     ('estimator.bogus=1', 'estimator.bogus'), ('robot.k=1', 'robot')):
        with pytest.raises(ParameterError) as info:
            parse_override(bad)
        assert info.value.key == key
    assert spec_for('plant', 'kc').per_joint


def test_estimator_shares_the_sliding_surface_gains_and_defaults_of_issue_9():
    """The section-4 laws use the controller's alpha, lambda and mass: the same specs."""
    for name in ('alpha', 'lambda', 'mass'):
        assert spec_for('estimator', name) == spec_for('controller', name), name
    assert spec_for('estimator', 'stuck_learning').default == 'raise_only'
    assert 'both' in spec_for('estimator', 'stuck_learning').choices
    projection = spec_for('estimator', 'memory_projection')
    assert projection.kind == 'bool' and projection.default is False
