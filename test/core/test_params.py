"""Parameter tables: defaults, broadcasting, and errors that name the key."""

from __future__ import annotations

import math
import re

from adaptive_friction_ros.core.params import (
    _fixed, _float_or_text, check_section, LOOP_SECTIONS, ParameterError, ParamSpec,
    parse_override, SECTIONS, spec_for, validate_section)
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


RECORDER_NAMES = 'mode, output, topics, scenario, metadata, flush_interval, executor'


def _refused(message: str, func, *args, **kw) -> ParameterError:
    """Assert that ``func(*args, **kw)`` raises exactly ``message``; return the error."""
    with pytest.raises(ParameterError, match='^' + re.escape(message) + '$') as info:
        func(*args, **kw)
    return info.value


def test_sections_and_their_order():
    assert LOOP_SECTIONS == ('plant', 'reference', 'estimator', 'controller')
    assert list(SECTIONS) == ['plant', 'reference', 'estimator', 'controller', 'recorder']
    assert [s.name for s in SECTIONS['recorder']] == RECORDER_NAMES.split(', ')
    assert [s.name for s in SECTIONS['reference']] == [
        'joints', 'rate_hz', 'shape', 'amplitude', 'period', 'offset', 'mode', 'executor']


def test_spec_for_unknown_section_and_parameter():
    _refused('robot: unknown section; known: plant, reference, estimator, controller, '
             'recorder', spec_for, 'robot', 'k')
    err = _refused(f'recorder.bogus: unknown parameter; known: {RECORDER_NAMES}',
                   spec_for, 'recorder', 'bogus')
    assert err.key == 'recorder.bogus'
    _refused('reference.k: unknown parameter; known: joints, rate_hz, shape, amplitude, '
             'period, offset, mode, executor', spec_for, 'reference', 'k')
    spec = spec_for('recorder', 'flush_interval')
    assert (spec.name, spec.kind, spec.default, spec.positive) == (
        'flush_interval', 'float', 1.0, True)


def test_the_estimator_has_its_own_effort_limit_description():
    assert spec_for('estimator', 'effort_limit').description.startswith(
        'The command saturation of the controller (its effort_limit)')
    assert spec_for('controller', 'effort_limit').description == (
        'Command saturation |u| <= limit per joint; 0 = no limit.')
    assert spec_for('plant', 'effort_limit').description == (
        'Actuator saturation |u| <= limit per joint; 0 = no limit.')


def test_only_the_plant_fixes_its_model():
    assert spec_for('plant', 'model').read_only
    assert not spec_for('estimator', 'model').read_only
    assert not spec_for('controller', 'model').read_only
    for section in SECTIONS:
        if section != 'recorder':
            assert spec_for(section, 'joints').read_only and spec_for(section, 'rate_hz').read_only


def test_fixed_makes_only_the_named_parameters_read_only():
    specs = (ParamSpec('a', 'float', 1.0, 'A.', 0.0, 2.0), ParamSpec('b', 'int', 2, 'B.'),
             ParamSpec('c', 'bool', True, 'C.'))
    out = _fixed(specs, 'a', 'c')
    assert type(out) is tuple
    assert out == (ParamSpec('a', 'float', 1.0, 'A.', 0.0, 2.0, read_only=True),
                   ParamSpec('b', 'int', 2, 'B.'),
                   ParamSpec('c', 'bool', True, 'C.', read_only=True))
    assert out[1] is specs[1]
    assert _fixed(specs) == specs
    assert _fixed(specs, 'b')[1] == ParamSpec('b', 'int', 2, 'B.', read_only=True)
    assert not any(s.read_only for s in specs)


def test_reference_defaults_and_broadcast():
    assert validate_section('reference', {}) == {
        'joints': ['joint1'], 'rate_hz': 1000.0, 'shape': ['square'], 'amplitude': [1.0],
        'period': [2.0], 'offset': [0.0], 'mode': 'realtime', 'executor': 'events'}
    out = validate_section('reference', {'joints': ['a', 'b', 'c'], 'amplitude': [1, 2, 3],
                                         'shape': 'sine', 'mode': 'lockstep'})
    assert out == {
        'joints': ['a', 'b', 'c'], 'rate_hz': 1000.0, 'shape': ['sine'] * 3,
        'amplitude': [1.0, 2.0, 3.0], 'period': [2.0] * 3, 'offset': [0.0] * 3,
        'mode': 'lockstep', 'executor': 'events'}
    assert validate_section('recorder', {}) == {
        'mode': 'auto', 'output': '', 'topics': [
            'joint_states', 'reference', 'friction_estimate', 'effort_commands', '/clock',
            'plant/friction_truth', '/diagnostics'],
        'scenario': '', 'metadata': '', 'flush_interval': 1.0, 'executor': 'events'}


def test_validate_section_joint_count():
    # an explicit joint count overrides the length of joints (a node checks its arrays
    # against the joints it was started with)
    out = validate_section('controller', {'g1': 5.0, 'joints': ['a', 'b']}, n_joints=3)
    assert out['g1'] == [5.0] * 3 and out['joints'] == ['a', 'b']
    assert validate_section('controller', {'g1': 5.0}, n_joints=2)['g2'] == [20.0, 20.0]
    _refused('controller.kp: has 2 entries for 3 joints', validate_section, 'controller',
             {'kp': [1.0, 2.0]}, n_joints=3)
    _refused('controller.kp: has 2 entries for 1 joints', validate_section, 'controller',
             {'kp': [1.0, 2.0]})
    assert validate_section('recorder', {'mode': 'lockstep'}, n_joints=2)['mode'] == 'lockstep'


def test_validate_section_messages():
    _refused(f'recorder.bogus: unknown parameter; known: {RECORDER_NAMES}',
             validate_section, 'recorder', {'output': 'x', 'bogus': 1})
    _refused('recorder.joints: unknown parameter; known: ' + RECORDER_NAMES,
             validate_section, 'recorder', {'joints': ['a']})
    _refused('plant.joints: joint names must be unique', validate_section, 'plant',
             {'joints': ['a', 'b', 'a']})
    _refused('plant.joints[1]: expected a string, got 2', validate_section, 'plant',
             {'joints': ['a', 2]})
    _refused('plant.joints: must not be empty', validate_section, 'plant', {'joints': []})
    _refused('plant.mass: must be > 0 (range (0, 1e+06])', validate_section, 'plant',
             {'mass': 0.0})
    _refused('plant.model: expected a string, got 2', validate_section, 'plant', {'model': 2})
    _refused("plant.model: 'three_link' is not one of single_mass, two_link",
             validate_section, 'plant', {'model': 'three_link'})
    _refused('plant.kc[1]: -1 is below the range [0, 1e+06]', validate_section, 'plant',
             {'joints': ['a', 'b'], 'kc': [1.0, -1.0]})
    _refused('plant.substeps: 0 is below the range [1, 10000]', validate_section, 'plant',
             {'substeps': 0})
    _refused('recorder.flush_interval: 61 is above the range (0, 60]', validate_section,
             'recorder', {'flush_interval': 61})


def _two_link(section):
    return validate_section(section, {'joints': ['s', 'e'], 'model': 'two_link'})


def test_check_section_two_link_needs_two_joints():
    for section in ('plant', 'estimator', 'controller'):
        assert check_section(section, _two_link(section)) is None
        _refused(f'{section}.model: two_link needs exactly 2 joints, got 1', check_section,
                 section, validate_section(section, {'model': 'two_link'}))
        _refused(f'{section}.model: two_link needs exactly 2 joints, got 3', check_section,
                 section, validate_section(section, {'model': 'two_link',
                                                     'joints': ['a', 'b', 'c']}))
        assert check_section(section, validate_section(section, {'joints': ['a', 'b', 'c']})) \
            is None
    # sections without a model or a law
    assert check_section('reference', validate_section('reference', {'joints': ['a']})) is None
    assert check_section('recorder', validate_section('recorder', {})) is None


def _table(**values):
    return validate_section('estimator', {'law': 'state_periodic', 'position_period': 0.0,
                                          **values})


def test_check_section_plain_state_table_needs_a_range():
    _refused('estimator.position_max: 1 must be above position_min 1', check_section,
             'estimator', _table(position_min=1.0, position_max=1.0))
    _refused('estimator.position_max: -1.5 must be above position_min 0.25', check_section,
             'estimator', _table(position_min=0.25, position_max=-1.5))
    assert check_section('estimator', _table(position_min=1.0, position_max=1.0 + 1e-9)) is None
    # a periodic table ignores the range; so does every other law
    for values in ({'position_period': 0.5}, {'position_period': 1e-9}, {'law': 'lyapunov'},
                   {'law': 'periodic'}):
        assert check_section('estimator', _table(position_min=1.0, position_max=-1.0,
                                                 **values)) is None
    # the same values in the controller's section are not its rule
    ctrl = dict(validate_section('controller', {}), law='state_periodic', position_period=0.0,
                position_min=1.0, position_max=-1.0)
    assert check_section('controller', ctrl) is None


def test_parse_override_syntax_errors():
    usage = 'expected node.param=value, e.g. estimator.k=100'
    for text in ('estimator.k', 'k=1', 'k=1.5', 'k=estimator.k', 'k=a.b=c', '', '=1',
                 'estimator.k 1'):
        err = _refused(f'{text}: {usage}', parse_override, text)
        assert err.key == text
    _refused('robot: unknown section; known: plant, reference, estimator, controller, '
             'recorder', parse_override, 'robot.k=1')
    _refused('estimator.k.x: unknown parameter; known: ' + ', '.join(
        s.name for s in SECTIONS['estimator']), parse_override, 'estimator.k.x=1')
    _refused(f'recorder.k: unknown parameter; known: {RECORDER_NAMES}', parse_override,
             'recorder.k=1')


def test_parse_override_yaml_error_is_one_line():
    err = _refused("estimator.k: cannot parse '[1, 2': while parsing a flow sequence in "
                   '"<unicode string>", line 1, column 1: [1, 2 ^ expected \',\' or \']\', '
                   'but got \'<stream end>\' in "<unicode string>", line 1, column 6: [1, 2 ^',
                   parse_override, 'estimator.k=[1, 2')
    assert err.key == 'estimator.k'
    assert err.__cause__ is None and err.__suppress_context__
    assert '\n' not in str(_refused_any(parse_override, 'recorder.output="'))


def _refused_any(func, *args) -> ParameterError:
    with pytest.raises(ParameterError) as info:
        func(*args)
    return info.value


@pytest.mark.parametrize('text,expected', [
    # the name and the section are stripped, the value is YAML
    (' estimator.k =100', ('estimator', 'k', 100)),
    ('estimator.k= [1, 2.5] ', ('estimator', 'k', [1, 2.5])),
    ('estimator.law=a=b', ('estimator', 'law', 'a=b')),
    # strings: whatever YAML reads, a str parameter gets the text
    ('recorder.output=5', ('recorder', 'output', '5')),
    ('recorder.output= true ', ('recorder', 'output', 'true')),
    ('recorder.metadata={"a": 1}', ('recorder', 'metadata', '{"a": 1}')),
    ('recorder.output=', ('recorder', 'output', '')),
    ('recorder.output=  ', ('recorder', 'output', '')),
    ('recorder.output=out/run 1', ('recorder', 'output', 'out/run 1')),
    # floats: YAML 1.1 text that Python reads as a number
    ('estimator.gain_P=1e3', ('estimator', 'gain_P', 1000.0)),
    ('estimator.gain_P=-inf', ('estimator', 'gain_P', -math.inf)),
    ('estimator.gain_P=2.5', ('estimator', 'gain_P', 2.5)),
    ('estimator.gain_P=abc', ('estimator', 'gain_P', 'abc')),
    ('estimator.gain_P=', ('estimator', 'gain_P', '')),
    ('estimator.gain_P=  ', ('estimator', 'gain_P', '')),
    ('estimator.gain_P=[1e3]', ('estimator', 'gain_P', ['1e3'])),
    # float arrays, as one value or per entry
    ('estimator.k=1e3', ('estimator', 'k', 1000.0)),
    ('estimator.k=[1e3, 2, x, 3.5, true]', ('estimator', 'k', [1000.0, 2, 'x', 3.5, True])),
    ('estimator.k=x', ('estimator', 'k', 'x')),
    # other kinds keep what YAML reads
    ('plant.substeps=1e3', ('plant', 'substeps', '1e3')),
    ('plant.substeps=4', ('plant', 'substeps', 4)),
    ('controller.compensate=false', ('controller', 'compensate', False)),
    ('controller.compensate=1e3', ('controller', 'compensate', '1e3')),
    ('estimator.shape=[power, 1e3]', ('estimator', 'shape', ['power', '1e3'])),
    ('plant.joints=[a, b]', ('plant', 'joints', ['a', 'b'])),
])
def test_parse_override_values(text, expected):
    out = parse_override(text)
    assert out == expected
    assert [type(v) for v in out] == [type(v) for v in expected]
    if isinstance(out[2], list):
        assert [type(v) for v in out[2]] == [type(v) for v in expected[2]]


def test_parse_override_non_finite_floats_are_numbers():
    for text in ('estimator.gain_P=nan', 'estimator.gain_P=.nan', 'estimator.k=nan'):
        assert math.isnan(parse_override(text)[2])
    section, name, value = parse_override('estimator.k=[nan, inf, -1]')
    assert math.isnan(value[0]) and value[1:] == [math.inf, -1]
    assert parse_override('plant.kc_time_omega=inf') == ('plant', 'kc_time_omega', math.inf)
    # the range check then reports them (as the ROS layer would)
    _refused('estimator.k[0]: NaN is not allowed', validate_section, 'estimator',
             {'k': value})


def test_float_or_text():
    assert _float_or_text('1e-3') == 0.001 and type(_float_or_text('7')) is float
    assert _float_or_text(' 2 ') == 2.0
    assert _float_or_text('1,5') == '1,5'
    assert _float_or_text('') == ''
