"""
``container``: the graph's nodes composed in one process (``launcher --compose`` runs it).

What a user meets running it by hand: ``--help``, one-line errors for an unknown node, a
scenario that does not exist and nodes that ask for different executors; and a composed
realtime graph that moves with ``-r __ns:=``, runs the same nodes, topics and services as
the separate executables (one process), converges, and stops cleanly on Ctrl-C, in
realtime and in the middle of a lockstep run.  (The
lockstep equality with ``simulate`` on every executor is in test_lockstep.py.)
"""

from __future__ import annotations

import json
import signal
import subprocess

from afr_graph import GraphProbe
from afr_testing import (executable, node_names, one_error_line, REPO_ROOT, run_to_end,
                         tagged_pids)
import pytest

LOOP_NODES = ('plant', 'reference', 'estimator', 'controller')


@pytest.mark.ros
def test_help_lists_the_nodes_and_starts_nothing(process_guard, node_env):
    code, output = run_to_end(process_guard, node_env, [executable('container'), '--help'])
    assert code == 0, output
    assert output.startswith('usage: container'), output
    for name in LOOP_NODES + ('recorder',):
        assert name in output
    assert '--scenario' in output and '--ros-args' in output and 'executor' in output
    assert '--no-local-delivery' in output
    assert '[INFO]' not in output, 'the container started nodes'


@pytest.mark.ros
@pytest.mark.parametrize('args, words', [
    (['--nodes', 'plant,planet'], ['unknown node', 'planet', 'known: plant']),
    (['--nodes', 'plant,plant'], ['named twice']),
    (['--scenario', 'no_such_scenario'], ['no_such_scenario']),
    (['--frobnicate'], ['unknown argument', '--frobnicate']),
    (['--observe', '/no/such/dir/streams.npz'], ['--observe', 'does not exist']),
])
def test_bad_arguments_stop_with_one_line(process_guard, node_env, args, words):
    code, output = run_to_end(process_guard, node_env, [executable('container'), *args])
    assert code == 2, output
    error = one_error_line(output)
    for word in words:
        assert word in error, error


@pytest.mark.ros
def test_nodes_with_different_executors_are_refused(process_guard, node_env, tmp_path):
    params = tmp_path / 'executors.yaml'
    params.write_text('/**/controller:\n  ros__parameters:\n    executor: single\n')
    code, output = run_to_end(process_guard, node_env, [
        executable('container'), '--scenario', 'fig3a', '--ros-args', '--params-file', params])
    assert code == 2, output
    error = one_error_line(output)
    assert 'executor' in error and '/controller: single' in error and 'events' in error, error


@pytest.mark.ros
@pytest.mark.slow
def test_composed_graph_in_a_namespace_runs_and_stops(process_guard, node_env, ros_context):
    scenario = REPO_ROOT / 'config' / 'scenarios' / 'fig3a.yaml'
    proc = process_guard.popen([str(executable('container')), '--scenario', str(scenario),
                                '--ros-args', '-r', '__ns:=/composed7'], env=node_env)
    probe = GraphProbe(ros_context, namespace='/composed7',
                       listen=('friction_estimate', 'effort_commands'))
    try:
        want = {f'/composed7/{n}' for n in LOOP_NODES}
        probe.wait(lambda: want <= set(node_names(probe.node)), 30.0,
                   f'composed nodes not on the graph: {node_names(probe.node)}')
        # one process holds every node (the tagged processes are the container only)
        assert len(tagged_pids(process_guard.tag)) == 1
        # the loop runs on its own (realtime, autostart) and the estimate converges to kc
        probe.wait(lambda: len(probe.estimates) > 200 and len(probe.commands) > 200, 30.0,
                   'no estimates / commands from the composed graph')
        probe.wait(lambda: abs(probe.estimates[-1][0] - 50.0) < 2.5, 30.0,
                   f'khat did not converge: {probe.estimates[-1:]}')
        assert '/composed7/plant/start' in dict(probe.node.get_service_names_and_types())
    finally:
        probe.close()
    proc.send_signal(signal.SIGINT)
    code = proc.wait(timeout=20)
    output = process_guard.output(proc)
    assert code == 0, output
    for name in LOOP_NODES:   # every node closed and said what it sent
        assert f'[{name}]: sent on exit' in output.replace('[composed7.', '['), output
    assert 'Traceback' not in output, output


@pytest.mark.ros
@pytest.mark.slow
def test_ctrl_c_stops_a_lockstep_graph_while_it_runs(process_guard, node_env, ros_context,
                                                     tmp_path):
    """
    A composed lockstep graph stops on Ctrl-C in the middle of its run.

    Each of its callbacks publishes the next message, so the executor's queue never runs
    dry; the EventsExecutor checks its spin timeout only then, and the container used to
    spin on at 100 % CPU until SIGKILL.
    """
    params = tmp_path / 'lockstep.yaml'
    params.write_text('/**:\n  ros__parameters:\n    mode: lockstep\n    use_sim_time: true\n'
                      '/**/plant:\n  ros__parameters:\n    autostart: true\n')
    proc = process_guard.popen([str(executable('container')), '--scenario', 'fig3e',
                                '--ros-args', '--params-file', str(params)], env=node_env)
    probe = GraphProbe(ros_context, listen=('diagnostics',))

    def plant_cycles() -> int:
        reports = probe.diagnostics.get('/plant', [])
        return int(reports[-1][1]['cycles']) if reports else 0
    try:   # the chain runs: the plant reports its steps
        probe.wait(lambda: plant_cycles() > 1000, 60.0,
                   f'the lockstep graph did not run: {sorted(probe.diagnostics)}')
    finally:
        probe.close()
    proc.send_signal(signal.SIGINT)
    try:
        code = proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        pytest.fail('the container did not stop within 20 s of SIGINT')
    output = process_guard.output(proc)
    assert code == 0, output
    for name in LOOP_NODES:
        assert f'[{name}]: sent on exit' in output, output
    assert 'Traceback' not in output, output


@pytest.mark.ros
@pytest.mark.slow
def test_launcher_waits_for_nodes_started_elsewhere(process_guard, node_env, launcher,
                                                    tmp_path):
    # estimator and controller "on another machine": started first, by hand
    remote = process_guard.popen([str(executable('container')), '--scenario', 'fig3a',
                                  '--nodes', 'estimator,controller'], env=node_env)
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', 'fig3a', '--mode', 'realtime', '--duration',
                                '3', '--compose', '--external', 'estimator,controller',
                                '--out', out, '--no-plots')
    assert code == 0, output + process_guard.output(remote)[-2000:]
    assert 'started elsewhere: estimator, controller' in output, output
    metrics = json.loads((out / 'metrics.json').read_text())
    assert abs(metrics['khat_final'][0] - 50.0) <= 2.5, metrics['khat_final']
    graph = json.loads((out / 'graph.json').read_text())
    assert set(graph['cpu_share']) == {'container', 'launcher'}, graph['cpu_share']
    # the launcher's container held plant and reference only; the remote one still runs
    log = (out / 'logs' / 'container.log').read_text()
    assert '[plant]' in log and '[estimator]' not in log, log[-2000:]
    assert remote.poll() is None


@pytest.mark.ros
@pytest.mark.parametrize('external, word', [('plant', 'plant must be started'),
                                            ('planet', 'unknown node')])
def test_bad_external_nodes_are_refused(launcher, tmp_path, external, word):
    code, output = launcher.run('--scenario', 'fig3a', '--mode', 'realtime', '--external',
                                external, '--out', tmp_path / 'out', '--no-plots')
    assert code == 2, output
    assert word in output, output


@pytest.mark.ros
def test_plant_start_is_refused_until_a_controller_is_matched(process_guard, node_env,
                                                              ros_context):
    from std_srvs.srv import Trigger
    scenario = REPO_ROOT / 'config' / 'scenarios' / 'fig3a.yaml'
    process_guard.popen([str(executable('plant')), '--ros-args', '--params-file',
                         str(scenario), '-p', 'autostart:=false'], env=node_env)
    probe = GraphProbe(ros_context, listen=())
    try:
        answer = probe.call(Trigger, '/plant/start', Trigger.Request())
        assert not answer.success and answer.message.startswith('not started: no '), answer
        # a controller appears (its publisher is what the plant waits for)
        process_guard.popen([str(executable('controller')), '--ros-args', '--params-file',
                             str(scenario)], env=node_env)
        probe.wait(lambda: probe.node.count_publishers('/effort_commands') >= 1, 30.0,
                   'no controller')
        for _ in range(50):
            answer = probe.call(Trigger, '/plant/start', Trigger.Request())
            if answer.success:
                break
            probe.spin(0.1)
        assert answer.success, answer.message
        assert not probe.call(Trigger, '/plant/start', Trigger.Request()).success
    finally:
        probe.close()
