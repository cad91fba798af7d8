"""
Two launchers in one ROS domain: namespaces keep them apart, and a clash is refused.

Two runs, fig3a (kc = 50) and fig3e (kc = 500), are started 1 s apart on the same domain id.
Under ``--namespace /r1`` and ``/r2`` both finish with their own kc and estimate in
metrics.json (and, in lockstep, each is still equal to ``simulate``: the clocks are apart).
Without namespaces the second is refused at once with one line and exit code 2, and the
first is unaffected.
"""

from __future__ import annotations

import json

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.core.trace import Trace
from adaptive_friction_ros.simulator import simulate
from afr_testing import wait_for
import numpy as np
import pytest


def _metrics(out):
    return json.loads((out / 'metrics.json').read_text())


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('mode, duration, graph', [
    ('lockstep', 2.0, ()), ('realtime', 3.0, ()),
    ('lockstep', 2.0, ('--compose',))],     # each container's stream tap in its namespace
    ids=['lockstep', 'realtime', 'lockstep-composed'])
def test_two_namespaces_run_side_by_side(launcher, tmp_path, mode, duration, graph):
    runs = {}
    for ns, scenario in (('/r1', 'fig3a'), ('/r2', 'fig3e')):
        out = tmp_path / ns.strip('/')
        runs[ns] = (scenario, out, launcher.start(
            '--scenario', scenario, '--mode', mode, '--duration', duration,
            '--namespace', ns, '--out', out, '--no-plots', *graph))
        if ns == '/r1':   # the second starts 1 s later, while the first comes up
            assert not wait_for(lambda: runs['/r1'][2].poll() is not None, timeout_s=1.0)
    for ns, (scenario, out, proc) in runs.items():
        code, output = launcher.finish(proc)
        assert code == 0, output
        assert f'namespace {ns}' in output, output
        m = _metrics(out)
        kc = load_scenario(scenario).params['plant']['kc'][0]
        assert m['scenario'] == scenario and m['kc_final'] == [kc], m
        assert abs(m['khat_final'][0] - kc) < 0.05 * kc, m
        if mode == 'lockstep':
            got = Trace.load(out / 'trace.npz')
            want = simulate(load_scenario(scenario, duration=duration))
            assert float(np.max(np.abs(got.khat - want.khat))) <= 1e-9
            assert float(np.max(np.abs(got.x - want.x))) <= 1e-9


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('mode', ['realtime', 'lockstep'])
def test_a_second_graph_in_the_same_namespace_is_refused(launcher, tmp_path, mode):
    first_out, second_out = tmp_path / 'first', tmp_path / 'second'
    first = launcher.start('--scenario', 'fig3a', '--mode', mode, '--duration', '3',
                           '--out', first_out, '--no-plots')
    assert not wait_for(lambda: first.poll() is not None, timeout_s=1.0)
    code, output = launcher.run('--scenario', 'fig3e', '--mode', mode, '--duration', '3',
                                '--out', second_out, '--no-plots', timeout_s=60.0)
    assert code == 2, output
    errors = [ln for ln in output.splitlines() if 'error' in ln]
    assert len(errors) == 1 and 'namespace /' in errors[0], output
    assert not (second_out / 'logs').exists(), 'the refused launcher started nodes'
    code, output = launcher.finish(first)
    assert code == 0, output
    m = _metrics(first_out)
    assert m['kc_final'] == [50.0] and abs(m['khat_final'][0] - 50.0) < 2.5, m


@pytest.mark.ros
@pytest.mark.slow
def test_nodes_started_by_hand_in_the_namespace_are_refused(launcher, process_guard,
                                                            node_env, tmp_path):
    from afr_testing import executable
    stray = process_guard.popen([executable('plant'), '--ros-args', '-r', '__ns:=/lab'],
                                env=node_env)
    code, output = launcher.run('--scenario', 'fig3a', '--namespace', '/lab', '--duration',
                                '1', '--out', tmp_path / 'out', '--no-plots', timeout_s=60.0)
    assert code == 2, output
    assert 'node /lab/plant' in output, output
    assert stray.poll() is None, 'the launcher touched a process it did not start'
    process_guard.stop(stray)


@pytest.mark.ros
def test_a_typo_in_a_params_file_names_that_file(launcher, tmp_path):
    extra = tmp_path / 'typo.yaml'
    extra.write_text('estimator:\n  ros__parameters:\n    kk: [60.0]\n')
    code, output = launcher.run('--scenario', 'fig3a', '--params', extra, '--duration', '1',
                                '--out', tmp_path / 'out', timeout_s=60.0)
    assert code == 2, output
    assert f'{extra}: estimator.kk: unknown parameter' in output, output
    assert 'fig3a.yaml' not in output, output
