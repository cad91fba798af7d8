"""
``analyze BAG --estimate``: friction estimated offline from recorded joint states.

The bags are written from offline runs (bag/from_trace.py: the messages a lockstep graph
records); the truth the estimate is scored against is the plant's kc, which the estimator
never sees (the test changes the truth topic and the estimate stays the same).
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json

from adaptive_friction_ros.bag import BagWriter, DEFAULT_TOPICS, typestore
from adaptive_friction_ros.bag.from_trace import write_trace_bag
from adaptive_friction_ros.cli.analyze import main
from adaptive_friction_ros.cli.estimate import settling_times
from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np
import pytest

ROBOT = {'joint1': 'shoulder', 'joint2': 'elbow'}


@functools.lru_cache(maxsize=None)
def _trace(name: str):
    scenario = load_scenario(name)
    return scenario, simulate(scenario)


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('estimate_bags')
    out = {}
    for name in ('fig3a', 'fig5'):
        scenario, trace = _trace(name)
        limit = scenario.params['plant']['effort_limit']
        out[name] = write_trace_bag(trace, root / name, effort_limit=limit)
    scenario, trace = _trace('fig5')
    limit = scenario.params['plant']['effort_limit']
    out['robot'] = write_trace_bag(trace, root / 'robot', effort_limit=limit, names=ROBOT,
                                   state_order=['wrist', 'elbow', 'gripper', 'shoulder'],
                                   extra=['wrist', 'gripper'])
    out['extra'] = write_trace_bag(trace, root / 'extra', effort_limit=limit,
                                   state_order=['joint3', 'joint2', 'joint1'], extra=['joint3'])
    scenario, trace = _trace('fig3a')
    wrong = dataclasses.replace(trace, kc=np.asarray(trace.kc) * 2.0)
    out['wrong_truth'] = write_trace_bag(wrong, root / 'wrong_truth',
                                         effort_limit=scenario.params['plant']['effort_limit'])
    return out


def _run(capsys, *args):
    code = main([str(a) for a in args] + ['--quiet'])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _estimate(capsys, bag, out, *args):
    code, stdout, stderr = _run(capsys, bag, '--estimate', '--out', out, *args)
    assert code == 0, stderr
    summary = json.loads((out / 'estimate.json').read_text())
    khat = np.load(out / 'estimate_khat.npz')['khat']
    return summary, khat, stdout


def _final_errors(summary):
    return np.array([row['error_pct'] for row in summary['settings']])


def test_fig3a_bag_gives_kc_within_1_percent(bags, capsys, tmp_path):
    summary, khat, stdout = _estimate(capsys, bags['fig3a'], tmp_path / 'a')
    assert summary['scenario'] == 'fig3a' and summary['joints'] == ['joint1']
    assert summary['kc_final'] == [50.0] and summary['states'] == 10000
    assert abs(summary['settings'][0]['khat_final'][0] - 50.0) < 0.5
    # the scenario's own gains replay the loop's estimate: metrics.json's settling time
    metrics = compute_metrics(_trace('fig3a')[1], source='offline', mode='offline')
    assert summary['settings'][0]['settling_s'] == metrics['khat_settling_time_s']
    assert 'error' in stdout and 'fig3a: 10000 states' in stdout
    for name in ('estimate.json', 'estimate.csv', 'estimate_khat.npz', 'estimate_khat.png'):
        assert (tmp_path / 'a' / name).is_file()
    assert (tmp_path / 'a' / 'estimate_khat.png').read_bytes()[:4] == b'\x89PNG'


def test_fig3a_grid_over_gains_and_shapes(bags, capsys, tmp_path):
    summary, khat, _ = _estimate(capsys, bags['fig3a'], tmp_path / 'g',
                                 '--grid', 'estimator.k=50:300:50',
                                 '--grid', 'estimator.shape=exponential,log_sigmoid,power')
    assert len(summary['settings']) == 18 and khat.shape == (18, 10000, 1)
    assert summary['methods'] == {'batch': 18}
    assert summary['swept'] == ['estimator.k', 'estimator.shape']
    assert summary['settings'][1]['values'] == {'estimator.k': 50.0,
                                                'estimator.shape': 'log_sigmoid'}
    assert np.all(np.abs(_final_errors(summary)) < 1.0)
    with open(tmp_path / 'g' / 'estimate.csv') as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 18 and rows[2]['estimator.shape'] == 'power'
    assert float(rows[5]['khat_final_joint1']) == summary['settings'][5]['khat_final'][0]
    spread = khat[:, -1000:, 0].std(axis=1)
    np.testing.assert_allclose([r['khat_spread'][0] for r in summary['settings']], spread)


def test_loop_and_batch_agree_from_the_command_line(bags, capsys, tmp_path):
    grid = ('--grid', 'estimator.k=20,200', '--grid', 'estimator.mu=0.5,2')
    _, batched, _ = _estimate(capsys, bags['fig3a'], tmp_path / 'b', *grid)
    summary, looped, _ = _estimate(capsys, bags['fig3a'], tmp_path / 'l', '--loop', *grid)
    assert summary['methods'] == {'loop': 4}
    np.testing.assert_allclose(batched, looped, rtol=1e-12, atol=1e-9)


def test_fig5_bag_with_named_gains_within_1_percent(bags, capsys, tmp_path):
    # the paper's gains k = (10, 100) are slow on joint 1 (EQUATIONS.md 3: ~445 at 10 s);
    # k = (150, 100) is fig5_fast's first-joint gain
    summary, _, _ = _estimate(capsys, bags['fig5'], tmp_path / 'f', '--set',
                              'estimator.k=[150, 100]')
    assert summary['kc_final'] == [500.0, 100.0]
    assert np.all(np.abs(_final_errors(summary)) < 1.0), summary['settings']
    paper, _, _ = _estimate(capsys, bags['fig5'], tmp_path / 'p')
    assert abs(paper['settings'][0]['error_pct'][0]) > 5.0     # the paper's gains: too slow


def test_robot_names_extra_joints_other_order_same_result(bags, capsys, tmp_path):
    args = ('--set', 'estimator.k=[150, 100]', '--grid', 'estimator.mu=0.5,1')
    plain, khat, _ = _estimate(capsys, bags['fig5'], tmp_path / 'p', *args)
    robot, khat_robot, stdout = _estimate(capsys, bags['robot'], tmp_path / 'r', *args,
                                          '--scenario', 'fig5', '--joints', 'shoulder,elbow')
    assert robot['joints'] == ['shoulder', 'elbow']
    assert robot['bag_joint_names'] == ['wrist', 'elbow', 'gripper', 'shoulder']
    assert 'shoulder: khat_final' in stdout
    np.testing.assert_array_equal(khat_robot, khat)
    assert robot['kc_final'] == plain['kc_final'] == [500.0, 100.0]
    extra, khat_extra, _ = _estimate(capsys, bags['extra'], tmp_path / 'e', *args)
    np.testing.assert_array_equal(khat_extra, khat)
    # the joints swapped: another result (the names are what picks them)
    _, khat_swapped, _ = _estimate(capsys, bags['robot'], tmp_path / 's', *args,
                                   '--scenario', 'fig5', '--joints', 'elbow,shoulder')
    assert not np.allclose(khat_swapped, khat)


def test_the_truth_only_scores(bags, capsys, tmp_path):
    right, khat, _ = _estimate(capsys, bags['fig3a'], tmp_path / 'r')
    wrong, khat_wrong, _ = _estimate(capsys, bags['wrong_truth'], tmp_path / 'w')
    np.testing.assert_array_equal(khat_wrong, khat)
    assert wrong['kc_final'] == [100.0]
    assert wrong['settings'][0]['error_pct'][0] == pytest.approx(-50.0, abs=0.5)


def test_settling_times_by_hand():
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    truth = np.full((5, 1), 100.0)
    khat = np.array([[0.0, 96.0, 106.0, 104.0, 100.0],      # settles at 0.3 s
                     [96.0, 97.0, 98.0, 99.0, 100.0],       # inside from the start
                     [0.0, 100.0, 100.0, 100.0, 94.0]])[:, :, None]  # leaves at the end
    assert settling_times(t, khat, truth) == [[0.3], [0.0], [None]]


def _bag_without_effort(path):
    ts = typestore()
    T = ts.types
    with BagWriter(path, custom_data={'scenario': 'fig3a'}) as w:
        w.add_topic('/joint_states', DEFAULT_TOPICS['/joint_states'])
        for k in range(5):
            msg = T['sensor_msgs/msg/JointState'](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
                    sec=0, nanosec=k * 1_000_000), frame_id=''), name=['joint1'],
                position=np.zeros(1), velocity=np.ones(1), effort=np.zeros(0))
            w.write('/joint_states', ts.serialize_cdr(msg, 'sensor_msgs/msg/JointState'),
                    k * 1_000_000)
    return path


@pytest.mark.parametrize('args, needle', [
    (('--set', 'estimator.nonsense=1'), 'unknown parameter'),
    (('--grid', 'estimator.k='), 'empty grid'),
    (('--grid', 'estimator.k=-10:100:10'), 'estimator.k'),
    (('--grid', 'estimator.k=300:10:10'), 'empty grid'),
    (('--set', 'plant.kc=[50]'), 'only estimator parameters'),
    (('--scenario', 'no_such_scenario'), 'unknown scenario'),
    (('--scenario', 'fig5'), 'joint2 not in joint_states'),
    (('--joints', 'joint1,joint1'), 'distinct joint names'),
    (('--scenario', 'fig6'), 'needs the reference'),
])
def test_bad_input_is_one_line_exit_2(bags, capsys, tmp_path, args, needle):
    code, stdout, stderr = _run(capsys, bags['fig3a'], '--estimate', '--out', tmp_path, *args)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, stderr
    assert lines[0].startswith('analyze: error:') and needle in lines[0], lines[0]
    assert 'Traceback' not in stderr + stdout


def test_a_bag_naming_an_unknown_scenario(capsys, tmp_path):
    scenario, trace = _trace('fig3a')
    bag = write_trace_bag(dataclasses.replace(trace, scenario='my_robot'), tmp_path / 'bag',
                          effort_limit=[0.0])
    code, _, stderr = _run(capsys, bag, '--estimate', '--out', tmp_path / 'o')
    assert code == 2 and stderr.count('\n') == 1 and 'give --scenario' in stderr, stderr
    code, _, stderr = _run(capsys, bag, '--estimate', '--scenario', 'fig3a', '--out',
                           tmp_path / 'o', '--no-plots')
    assert code == 0, stderr


def test_bag_without_effort_is_one_line_exit_2(capsys, tmp_path):
    bag = _bag_without_effort(tmp_path / 'noeffort')
    code, _, stderr = _run(capsys, bag, '--estimate', '--out', tmp_path / 'o')
    assert code == 2 and stderr.count('\n') == 1, stderr
    assert 'no effort' in stderr and 'joint1' in stderr


def test_estimate_options_need_estimate(bags, capsys, tmp_path):
    code, _, stderr = _run(capsys, bags['fig3a'], '--out', tmp_path, '--grid', 'estimator.k=1')
    assert code == 2 and stderr.count('\n') == 1 and 'need --estimate' in stderr
