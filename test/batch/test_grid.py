"""The sweep's axes and tables: ranges, lists, random draws, CSV rows (hand-worked values)."""

from __future__ import annotations

from adaptive_friction_ros.batch.grid import grid_runs, GridError, overrides, parse_axes, \
    parse_axis, random_runs
from adaptive_friction_ros.batch.table import flat_row, main_value
import pytest


def test_a_range_includes_its_end_when_a_step_lands_on_it():
    assert parse_axis('estimator.k=10:300:30').values == [10.0 + 30.0 * i for i in range(10)]
    assert parse_axis('estimator.mu=0.5:3:0.25').values == [0.5 + 0.25 * i for i in range(11)]
    assert parse_axis('estimator.mu=0.1:0.3:0.1').values == [0.1, 0.2, 0.3]
    assert parse_axis('plant.kc=5:5:1').values == [5.0]


def test_lists_hold_numbers_words_and_bracketed_arrays():
    assert parse_axis('estimator.shape=exponential,power').values == ['exponential', 'power']
    assert parse_axis('plant.kc=50,500').values == [50.0, 500.0]
    axis = parse_axis('estimator.k=[10, 100],[150, 100]')
    assert axis.values == ['[10, 100]', '[150, 100]']
    assert overrides([(axis.key, axis.values[1]), ('plant.kc', 50.0)]) == \
        ['estimator.k=[150, 100]', 'plant.kc=50.0']


def test_the_grid_is_the_product_with_the_first_axis_slowest():
    runs = grid_runs([parse_axis('estimator.k=1,2'), parse_axis('plant.kc=5,6,7')])
    assert [[v for _, v in run] for run in runs] == [
        [1.0, 5.0], [1.0, 6.0], [1.0, 7.0], [2.0, 5.0], [2.0, 6.0], [2.0, 7.0]]


def test_random_draws_are_seeded_within_the_range_and_from_the_list():
    axes = [parse_axis('estimator.k=10:20:5'), parse_axis('estimator.shape=power,exponential')]
    first, again = random_runs(axes, 50, 3), random_runs(axes, 50, 3)
    assert first == again
    assert first != random_runs(axes, 50, 4)
    assert all(10.0 <= run[0][1] <= 20.0 for run in first)
    assert {run[1][1] for run in first} == {'power', 'exponential'}
    assert len({run[0][1] for run in first}) == 50          # not the grid's three values


@pytest.mark.parametrize('text', ['estimator.k', 'estimator.k=', 'estimator.k=3:1:1',
                                  'estimator.k=1:3:-1', 'estimator.k=1:x:1', 'nope.k=1',
                                  'estimator.k=1,,2', 'estimator.k=1:2:3:4'])
def test_bad_axes_are_refused(text):
    with pytest.raises(GridError) as info:
        parse_axis(text)
    assert '\n' not in str(info.value)


def test_a_key_swept_twice_is_refused_by_name():
    with pytest.raises(GridError, match='^--grid: a key is swept twice: estimator.k$'):
        parse_axes(['estimator.k=1,2', 'plant.kc=5', 'estimator.k=3'])
    assert [a.key for a in parse_axes(['estimator.k=1,2', 'plant.kc=5'])] == ['estimator.k',
                                                                              'plant.kc']


def test_rows_flatten_per_joint_metrics_by_joint_name():
    metrics = {'scenario': 'fig5', 'source': 'offline', 'mode': 'offline', 'duration_s': 1.0,
               'joints': ['joint1', 'joint2'], 'rms_error': [0.1, 0.2],
               'khat_settling_time_s': [0.5, None]}
    row = flat_row(3, 'batch', [('estimator.k', 10.0)], metrics)
    assert row == {'run': 3, 'engine': 'batch', 'estimator.k': 10.0, 'converged': False,
                   'duration_s': 1.0, 'rms_error[joint1]': 0.1, 'rms_error[joint2]': 0.2,
                   'khat_settling_time_s[joint1]': 0.5, 'khat_settling_time_s[joint2]': None}
    assert main_value(metrics, 'rms_error') == 0.2
    assert main_value(metrics, 'khat_settling_time_s') is None
