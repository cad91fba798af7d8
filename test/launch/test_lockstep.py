"""
Lockstep ROS runs reproduce the offline simulator to rounding.

``launcher --mode lockstep`` runs the installed nodes; its trace must equal
``simulate(load_scenario(name, duration=...))`` on every column (same core objects, same
order of operations, one message per topic and step).
"""

from __future__ import annotations

import json
import re

from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.core.trace import Trace
from adaptive_friction_ros.simulator import simulate
from afr_testing import REPO_ROOT
import numpy as np
import pytest

TOLERANCE = 1e-9


def want_metrics(trace: Trace) -> dict:
    """Return the offline run's metrics (what `simulate` writes to metrics.json)."""
    return compute_metrics(trace, source='offline', mode='offline')


COLUMNS = ('t', 'x', 'v', 'xd', 'vd', 'ad', 'khat', 'kc', 'u')


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('name, duration, graph', [
    ('fig3e', 3.0, ()),   # single mass, exponential estimator, starts stuck
    ('fig5', 1.0, ()),    # two-link arm, coupled estimator, computed torque
    ('fig6', 2.0, ()),    # periodic adaptive law (needs /reference), kc(t)
    ('fig8', 2.0, ()),    # state-periodic law (memory over position), kc(x)
    ('fig3e_noisy', 1.0, ()),   # sensor model on: seeded velocity noise, dead zones
    # the same nodes composed in one process, on each executor
    ('fig3e', 3.0, ('--compose',)),
    ('fig5', 1.0, ('--compose', '--executor', 'single')),
    ('fig8', 2.0, ('--compose',)),
    ('fig3a_encoder', 1.0, ('--compose',)),   # encoder counts, difference velocity
    ('fig5_encoder', 1.0, ('--compose',)),    # the arm through rotary encoders
    ('fig5_mujoco', 1.0, ()),   # MuJoCo plant, M and V + G from the MJCF
    ('fig3a_mujoco', 1.0, ('--compose',)),
])
def test_lockstep_equals_simulate(launcher, tmp_path, name, duration, graph):
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', name, '--mode', 'lockstep', '--duration',
                                duration, '--out', out, '--no-plots', *graph)
    assert code == 0, output
    speed = re.search(r'lockstep speed (\d+) steps/s \(the graph alone, first to last '
                      r'state: (\d+)\)', output)
    assert speed, output
    # the graph's own span lies within the launcher's run: never slower than the run
    wall, own = int(speed.group(1)), int(speed.group(2))
    assert own >= wall > 0, output
    assert json.loads((out / 'graph.json').read_text())['graph_steps_per_s'] == \
        pytest.approx(own, abs=0.5)
    got = Trace.load(out / 'trace.npz')
    want = simulate(load_scenario(name, duration=duration))
    assert got.n_steps == want.n_steps == int(round(duration * 1000))
    assert got.joints == want.joints
    for column in COLUMNS:
        a, b = getattr(got, column), getattr(want, column)
        assert a.shape == b.shape, column
        diff = float(np.max(np.abs(a - b)))
        assert diff <= TOLERANCE, f'{name}: {column} differs from simulate by {diff:g}'
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['source'] == 'launcher' and metrics['mode'] == 'lockstep'
    assert metrics['scenario'] == name and 'timing' not in metrics
    assert metrics['joints'] == want.joints
    processes = json.loads((out / 'graph.json').read_text())['cpu_share']
    want_processes = {'container'} if graph else {'plant', 'reference', 'estimator',
                                                  'controller'}
    assert set(processes) == want_processes | {'launcher'}, processes


@pytest.mark.ros
@pytest.mark.slow
def test_params_file_is_layered_over_the_scenario(launcher, tmp_path):
    extra = tmp_path / 'gains.yaml'
    extra.write_text('estimator:\n  ros__parameters:\n    k: [60.0]\n'
                     'controller:\n  ros__parameters:\n    g1: [150.0]\n')
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', 'fig3e', '--mode', 'lockstep', '--duration',
                                '0.5', '--params', extra, '--out', out, '--no-plots')
    assert code == 0, output
    got = Trace.load(out / 'trace.npz')
    want = simulate(load_scenario('fig3e', duration=0.5, extra_files=[extra]))
    base = simulate(load_scenario('fig3e', duration=0.5))
    assert float(np.max(np.abs(got.khat - want.khat))) <= TOLERANCE
    assert float(np.max(np.abs(got.u - want.u))) <= TOLERANCE
    assert float(np.max(np.abs(got.khat - base.khat))) > 1.0, 'the params file had no effect'


@pytest.mark.ros
@pytest.mark.slow
def test_plant_joints_in_another_order_give_the_same_per_joint_metrics(launcher, tmp_path):
    """The plant lists [elbow, wrist], every other node [wrist, elbow]: same run, by name."""
    data = REPO_ROOT / 'test' / 'data'
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', data / 'two_masses.yaml', '--params',
                                data / 'plant_joints_reversed.yaml', '--mode', 'lockstep',
                                '--duration', '1.0', '--out', out, '--no-plots')
    assert code == 0, output
    got = Trace.load(out / 'trace.npz')
    want = simulate(load_scenario(data / 'two_masses.yaml', duration=1.0))   # one order
    assert got.joints == want.joints == ['wrist', 'elbow']
    for column in COLUMNS:
        diff = float(np.max(np.abs(getattr(got, column) - getattr(want, column))))
        assert diff <= TOLERANCE, f'{column} differs from simulate by {diff:g}'
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['joints'] == ['wrist', 'elbow']
    assert metrics['kc_final'] == [50.0, 20.0]
    for key in ('rms_error', 'khat_final', 'effort_rms', 'khat_settling_time_s'):
        assert metrics[key] == pytest.approx(want_metrics(want)[key], abs=1e-9), key
