"""
Bags written from offline traces (bag/from_trace.py) hold what the lockstep graph records.

Checked three ways: ``read_trace`` (the ``analyze`` reader) gives the trace back; the
applied effort is the command of the step before, clipped, worked out by hand; and a bag
recorded from the ROS graph (``launcher --record``, lockstep) carries the same joint states,
on which ``analyze --estimate`` finds kc within 1 %.
"""

from __future__ import annotations

import json

from adaptive_friction_ros.bag import BagError, read_trace
from adaptive_friction_ros.bag.from_trace import applied_effort, write_trace_bag
from adaptive_friction_ros.bag.joint_states import read_joint_states
from adaptive_friction_ros.cli.analyze import main
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np
import pytest


def test_applied_effort_is_the_last_command_clipped():
    u = np.array([[5.0, -1.0], [-30.0, 2.0], [7.0, 40.0]])
    np.testing.assert_array_equal(applied_effort(u, [10.0, 0.0]),
                                  [[0.0, 0.0], [5.0, -1.0], [-10.0, 2.0]])


def test_read_trace_gives_the_trace_back(tmp_path):
    scenario = load_scenario('fig3e', duration=0.5)
    trace = simulate(scenario)
    bag = write_trace_bag(trace, tmp_path / 'bag', effort_limit=[0.0])
    back, info = read_trace(bag)
    assert info['mode'] == 'lockstep' and back.n_steps == trace.n_steps == 500
    for column in ('t', 'x', 'v', 'xd', 'khat', 'kc', 'u'):
        assert np.array_equal(getattr(back, column), getattr(trace, column)), column


def test_a_sensor_model_is_refused(tmp_path):
    trace = simulate(load_scenario('fig3e', duration=0.01))
    with pytest.raises(BagError, match='sensor model'):
        write_trace_bag(trace, tmp_path / 'bag', effort_limit=[0.0], sensor=True)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('name, gains', [('fig3a', ()), ('fig5', ('estimator.k=[150, 100]',))])
def test_recorded_graph_bag_equals_the_offline_bag_and_estimates_kc(launcher, tmp_path, capsys,
                                                                    name, gains):
    recorded = tmp_path / 'recorded'
    code, output = launcher.run('--scenario', name, '--mode', 'lockstep', '--out',
                                tmp_path / 'run', '--record', recorded, '--no-plots')
    assert code == 0, output
    scenario = load_scenario(name)
    offline = write_trace_bag(simulate(scenario), tmp_path / 'offline',
                              effort_limit=scenario.params['plant']['effort_limit'])
    ros, off = read_joint_states(recorded), read_joint_states(offline)
    assert len(ros.stamps) == len(off.stamps) == 10000
    joints = scenario.joints
    for a, b in zip(ros.select(joints), off.select(joints)):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)
    out = tmp_path / 'estimate'
    args = [str(recorded), '--estimate', '--out', str(out), '--quiet']
    for item in gains:
        args += ['--set', item]
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((out / 'estimate.json').read_text())
    assert summary['kc_final'] == scenario.params['plant']['kc']
    errors = summary['settings'][0]['error_pct']
    assert all(abs(e) < 1.0 for e in errors), errors
