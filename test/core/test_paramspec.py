"""One parameter's contract: range text, type checks, ranges, arrays and exact messages."""

from __future__ import annotations

import math
import re

from adaptive_friction_ros.core.paramspec import KINDS, ParameterError, ParamSpec, validate_value
import pytest


def _refused(spec: ParamSpec, value, message: str, **kw) -> ParameterError:
    """Assert that ``value`` is refused with exactly ``message``; return the error."""
    with pytest.raises(ParameterError, match='^' + re.escape(message) + '$') as info:
        validate_value(spec, value, **kw)
    return info.value


FLOAT = ParamSpec('x', 'float', 2.0, 'A float.', 1.0, 10.0)
POSITIVE = ParamSpec('p', 'float', 1.0, 'A positive float.', 0.0, 1e6, positive=True)
INT = ParamSpec('n', 'int', 3, 'An int.', 1, 10)
BOOL = ParamSpec('b', 'bool', True, 'A bool.')
CHOICE = ParamSpec('c', 'str', 'a', 'A choice.', choices=('a', 'b'))
TEXT = ParamSpec('s', 'str', '', 'Any text.')
PER_JOINT = ParamSpec('k', 'float[]', [1.0], 'Per joint.', 0.0, 100.0, per_joint=True)
PAIR = ParamSpec('l', 'float[]', [1.0, 2.0], 'Two entries.', 0.0, 100.0, length=2)
FREE = ParamSpec('h', 'float[]', [1.0], 'Any length.', -5.0, 5.0)
NAMES = ParamSpec('j', 'str[]', ['a'], 'Names per joint.', per_joint=True, choices=('a', 'b'))


def test_parameter_error_is_a_value_error_with_key_and_reason():
    exc = ParameterError('plant.kc[1]', 'NaN is not allowed')
    assert isinstance(exc, ValueError)
    assert str(exc) == 'plant.kc[1]: NaN is not allowed'
    assert exc.key == 'plant.kc[1]' and exc.reason == 'NaN is not allowed'
    assert KINDS == ('float', 'int', 'bool', 'str', 'float[]', 'str[]')


@pytest.mark.parametrize('spec,text', [
    (CHOICE, 'one of a, b'),
    (ParamSpec('c', 'str', 'x', 'One choice.', choices=('x',)), 'one of x'),
    (TEXT, ''),
    (BOOL, ''),
    (FLOAT, '[1, 10]'),
    (POSITIVE, '(0, 1e+06]'),
    (ParamSpec('m', 'float', 0.0, 'Below only.', maximum=2.5), '[-inf, 2.5]'),
    (ParamSpec('m', 'float', 0.0, 'Above only.', minimum=-0.125), '[-0.125, inf]'),
    (ParamSpec('m', 'float', 1.0, 'Positive above 0.', minimum=0.0, positive=True), '(0, inf]'),
    (ParamSpec('m', 'int', 0, 'Big.', 0, 2**62), '[0, 4.61169e+18]'),
    (ParamSpec('m', 'float[]', [0.0], 'Negative.', -1e6, -0.5), '[-1e+06, -0.5]'),
])
def test_range_text(spec, text):
    assert spec.range_text() == text


def test_float_accepts_the_range_ends_and_returns_a_float():
    for value, expected in ((1, 1.0), (1.0, 1.0), (10, 10.0), (2.5, 2.5), (5, 5.0)):
        out = validate_value(FLOAT, value)
        assert out == expected and type(out) is float
    assert validate_value(ParamSpec('m', 'float', 0.0, 'Free.'), -math.inf) == -math.inf
    assert validate_value(ParamSpec('m', 'float', 0.0, 'Free.'), 1e300) == 1e300


@pytest.mark.parametrize('value,message', [
    (True, 'x: expected a number, got True'),
    (False, 'x: expected a number, got False'),
    ('3', "x: expected a number, got '3'"),
    (None, 'x: expected a number, got None'),
    ([2.0], 'x: expected a number, got [2.0]'),
    (math.nan, 'x: NaN is not allowed'),
    (0.5, 'x: 0.5 is below the range [1, 10]'),
    (-math.inf, 'x: -inf is below the range [1, 10]'),
    (10.25, 'x: 10.25 is above the range [1, 10]'),
    (math.inf, 'x: inf is above the range [1, 10]'),
    (12345678.0, 'x: 1.23457e+07 is above the range [1, 10]'),
])
def test_float_refusals(value, message):
    _refused(FLOAT, value, message)


def test_positive_excludes_zero_only_from_a_range_starting_at_zero():
    _refused(POSITIVE, 0.0, 'p: must be > 0 (range (0, 1e+06])')
    _refused(POSITIVE, 0, 'p: must be > 0 (range (0, 1e+06])')
    _refused(POSITIVE, -1.0, 'p: -1 is below the range (0, 1e+06]')
    _refused(POSITIVE, 2e6, 'p: 2e+06 is above the range (0, 1e+06]')
    assert validate_value(POSITIVE, 1e-300) == 1e-300
    assert validate_value(POSITIVE, 0.5) == 0.5
    assert validate_value(POSITIVE, 1e6) == 1e6
    # positive with another lower end: the range decides alone
    shifted = ParamSpec('q', 'float', 1.0, 'Shifted.', -1.0, 1.0, positive=True)
    assert validate_value(shifted, 0.0) == 0.0
    assert validate_value(shifted, -1.0) == -1.0
    _refused(shifted, -1.5, 'q: -1.5 is below the range (-1, 1]')


def test_key_names_the_error_and_defaults_to_the_name():
    _refused(FLOAT, 0.0, 'plant.mass: 0 is below the range [1, 10]', key='plant.mass')
    _refused(FLOAT, 0.0, 'x: 0 is below the range [1, 10]', key=None)
    _refused(FLOAT, 0.0, 'x: 0 is below the range [1, 10]', key='')
    err = _refused(CHOICE, 'z', "estimator.law: 'z' is not one of a, b", key='estimator.law')
    assert err.key == 'estimator.law' and err.reason == "'z' is not one of a, b"


def test_int_accepts_integral_values_and_returns_an_int():
    for value, expected in ((4, 4), (4.0, 4), (1, 1), (10.0, 10), (7.0, 7)):
        out = validate_value(INT, value)
        assert out == expected and type(out) is int
    big = ParamSpec('m', 'int', 0, 'Big.', 0, 2**62)
    assert validate_value(big, 2**62) == 2**62
    assert type(validate_value(big, 2**62)) is int


@pytest.mark.parametrize('value,message', [
    (True, 'n: expected an integer, got True'),
    (False, 'n: expected an integer, got False'),
    (2.5, 'n: expected an integer, got 2.5'),
    (math.nan, 'n: expected an integer, got nan'),
    (math.inf, 'n: expected an integer, got inf'),
    ('3', "n: expected an integer, got '3'"),
    (None, 'n: expected an integer, got None'),
    (0, 'n: 0 is below the range [1, 10]'),
    (0.0, 'n: 0 is below the range [1, 10]'),
    (11, 'n: 11 is above the range [1, 10]'),
    (11.0, 'n: 11 is above the range [1, 10]'),
])
def test_int_refusals(value, message):
    _refused(INT, value, message)


def test_bool():
    assert validate_value(BOOL, True) is True
    assert validate_value(BOOL, False) is False
    _refused(BOOL, 1, 'b: expected true or false, got 1')
    _refused(BOOL, 0, 'b: expected true or false, got 0')
    _refused(BOOL, 'yes', "b: expected true or false, got 'yes'")
    _refused(BOOL, None, 'b: expected true or false, got None')


def test_strings_and_choices():
    assert validate_value(CHOICE, 'a') == 'a'
    assert validate_value(CHOICE, 'b') == 'b'
    assert validate_value(TEXT, '') == ''
    assert validate_value(TEXT, 'any text') == 'any text'
    _refused(CHOICE, 'c', "c: 'c' is not one of a, b")
    _refused(CHOICE, 'A', "c: 'A' is not one of a, b")
    _refused(CHOICE, '', "c: '' is not one of a, b")
    _refused(CHOICE, 1, 'c: expected a string, got 1')
    _refused(TEXT, None, 's: expected a string, got None')
    _refused(TEXT, ['a'], "s: expected a string, got ['a']")


def test_arrays_come_back_as_lists_of_checked_entries():
    assert validate_value(FREE, 3) == [3.0] and type(validate_value(FREE, 3)[0]) is float
    assert validate_value(FREE, (1, -2.5)) == [1.0, -2.5]
    assert validate_value(FREE, [5, -5, 0]) == [5.0, -5.0, 0.0]
    assert validate_value(NAMES, 'b') == ['b']
    assert validate_value(NAMES, ('a', 'b')) == ['a', 'b']
    assert type(validate_value(FREE, (1.0,))) is list
    _refused(FREE, [], 'h: must not be empty')
    _refused(FREE, (), 'h: must not be empty')
    _refused(NAMES, [], 'j: must not be empty')
    _refused(FREE, [1.0, 'x'], "h[1]: expected a number, got 'x'")
    _refused(FREE, [1.0, 2.0, math.nan], 'h[2]: NaN is not allowed')
    _refused(FREE, [-6.0], 'h[0]: -6 is below the range [-5, 5]')
    _refused(FREE, [0.0, 5.5], 'h[1]: 5.5 is above the range [-5, 5]')
    _refused(FREE, [1.0, True], 'h[1]: expected a number, got True')
    _refused(NAMES, ['a', 'c'], "j[1]: 'c' is not one of a, b")
    _refused(NAMES, ['a', 2], 'j[1]: expected a string, got 2')
    _refused(FREE, [9.0], 'plant.kc[0]: 9 is above the range [-5, 5]', key='plant.kc')
    _refused(FREE, 'x', "h[0]: expected a number, got 'x'")


def test_per_joint_arrays_broadcast_a_single_value_to_the_joints():
    assert validate_value(PER_JOINT, 2.0, n_joints=2) == [2.0, 2.0]
    assert validate_value(PER_JOINT, [2.0], n_joints=3) == [2.0, 2.0, 2.0]
    assert validate_value(PER_JOINT, [2.0], n_joints=1) == [2.0]
    assert validate_value(PER_JOINT, [1.0, 2.0], n_joints=2) == [1.0, 2.0]
    assert validate_value(NAMES, 'b', n_joints=2) == ['b', 'b']
    # without a joint count the entries are kept as given
    assert validate_value(PER_JOINT, [1.0, 2.0, 3.0]) == [1.0, 2.0, 3.0]
    assert validate_value(PER_JOINT, [4.0]) == [4.0]
    _refused(PER_JOINT, [1.0, 2.0], 'k: has 2 entries for 3 joints', n_joints=3)
    _refused(PER_JOINT, [1.0, 2.0], 'k: has 2 entries for 1 joints', n_joints=1)
    _refused(PER_JOINT, [1.0, 2.0, 3.0], 'estimator.k: has 3 entries for 2 joints',
             key='estimator.k', n_joints=2)
    # the entries are checked before the count
    _refused(PER_JOINT, [1.0, -1.0, 2.0], 'k[1]: -1 is below the range [0, 100]', n_joints=2)


def test_fixed_length_arrays_ignore_the_joint_count():
    assert validate_value(PAIR, [3.0, 4.0]) == [3.0, 4.0]
    assert validate_value(PAIR, [3.0, 4.0], n_joints=1) == [3.0, 4.0]
    assert validate_value(PAIR, [3.0, 4.0], n_joints=3) == [3.0, 4.0]
    _refused(PAIR, [1.0, 2.0, 3.0], 'l: needs exactly 2 entries, got 3')
    _refused(PAIR, 1.0, 'l: needs exactly 2 entries, got 1', n_joints=2)
    _refused(PAIR, [1.0], 'plant.link_masses: needs exactly 2 entries, got 1',
             key='plant.link_masses', n_joints=1)
    # neither per joint nor of fixed length: any length, never broadcast
    assert validate_value(FREE, [1.0], n_joints=3) == [1.0]
    assert validate_value(FREE, [1.0, 2.0, 3.0, 4.0], n_joints=2) == [1.0, 2.0, 3.0, 4.0]


def test_an_unknown_kind_is_a_programming_error():
    with pytest.raises(AssertionError, match='^unknown kind complex$'):
        validate_value(ParamSpec('z', 'complex', 0j, 'Not a kind.'), 1j)


def test_spec_defaults():
    spec = ParamSpec('a', 'float', 0.0, 'Bare.')
    assert (spec.minimum, spec.maximum, spec.choices, spec.per_joint, spec.positive,
            spec.length, spec.read_only) == (None, None, None, False, False, None, False)
    with pytest.raises(AttributeError):
        spec.name = 'b'  # frozen
