"""``--grid`` parsing: ranges, lists, products and the one-line errors (cli/grid.py)."""

from __future__ import annotations

from adaptive_friction_ros.cli.grid import GridError, MAX_RANGE, parse_axes, parse_axis, settings
import pytest


def test_range_includes_stop_on_the_grid():
    axis = parse_axis('estimator.k=10:100:30')
    assert axis.key == 'estimator.k'
    assert axis.values == (10.0, 40.0, 70.0, 100.0)


def test_range_stops_before_stop_off_the_grid():
    assert parse_axis('estimator.k=10:300:30').values == tuple(
        float(v) for v in (10, 40, 70, 100, 130, 160, 190, 220, 250, 280))


def test_range_values_have_no_accumulated_rounding():
    values = parse_axis('estimator.mu=0:1:0.1').values
    assert len(values) == 11
    assert values[3] == 0.30000000000000004       # 3 * 0.1, not 0.1 + 0.1 + 0.1
    assert values[-1] == 1.0


def test_single_value_range_and_lists():
    assert parse_axis('estimator.k=5:5:1').values == (5.0,)
    assert parse_axis('estimator.mu=0.5, 1,2').values == (0.5, 1.0, 2.0)
    assert parse_axis('estimator.shape=power,exponential').values == ('power', 'exponential')


def test_per_joint_values_in_brackets():
    assert parse_axis('estimator.k=[10,100], [150, 100.5]').values == ([10.0, 100.0],
                                                                       [150.0, 100.5])
    assert parse_axis('estimator.k=[10,100],7').values == ([10.0, 100.0], 7.0)


def test_product_order_last_key_fastest():
    axes = parse_axes(['estimator.k=1,2', 'estimator.shape=power,exponential'])
    assert settings(axes) == [
        {'estimator.k': 1.0, 'estimator.shape': 'power'},
        {'estimator.k': 1.0, 'estimator.shape': 'exponential'},
        {'estimator.k': 2.0, 'estimator.shape': 'power'},
        {'estimator.k': 2.0, 'estimator.shape': 'exponential'},
    ]
    assert settings([]) == [{}]


@pytest.mark.parametrize('option, needle', [
    ('estimator.k', 'expected key='),
    ('estimator.k=', 'empty grid'),
    ('k=1,2', 'section.param'),
    ('estimator.k=1,,2', 'empty value'),
    ('estimator.k=300:10:30', 'empty range'),
    ('estimator.k=10:300:0', 'step must be > 0'),
    ('estimator.k=10:300:-5', 'step must be > 0'),
    ('estimator.k=10:300', 'start:stop:step'),
    ('estimator.k=a:300:1', 'not a number'),
    ('estimator.k=0:nan:1', 'not a finite number'),
    (f'estimator.k=0:{MAX_RANGE}:1', 'more than'),
    ('estimator.k=[10,100', 'unbalanced brackets'),
    ('estimator.k=[10,x]', 'not a number'),
    ('estimator.k=[]', 'per-joint value'),
    ('estimator.k=[1,[2]]', 'per-joint value'),
])
def test_bad_options_are_one_line_errors(option, needle):
    with pytest.raises(GridError) as err:
        parse_axis(option)
    text = str(err.value)
    assert needle in text and '\n' not in text and text.startswith('--grid ')


def test_a_key_swept_twice_is_refused():
    with pytest.raises(GridError, match='swept twice'):
        parse_axes(['estimator.k=1,2', 'estimator.k=3'])
