"""
What a user meets running a node executable by hand (issue findings 3-7).

``--help`` prints usage and starts nothing; unknown parameters (``-p`` or a params file),
params files that do not exist or do not parse, and ``use_sim_time`` in realtime stop the
node with one line and exit code 2; scenario files apply inside a namespace.
"""

from __future__ import annotations


from afr_graph import bool_value, GraphProbe
from afr_testing import executable, node_names, one_error_line, REPO_ROOT, run_to_end
import pytest

NODES = ('plant', 'reference', 'estimator', 'controller', 'recorder')


@pytest.mark.ros
@pytest.mark.parametrize('node', NODES)
def test_help_prints_usage_and_starts_nothing(process_guard, node_env, tmp_path, node):
    cwd = tmp_path / 'cwd'
    cwd.mkdir()
    code, output = run_to_end(process_guard, node_env, [executable(node), '--help'], cwd=cwd)
    assert code == 0, output
    assert output.startswith(f'usage: {node}'), output
    assert '--ros-args' in output and 'parameters' in output
    assert 'joints' in output or node == 'recorder'
    assert 'output' in output or node != 'recorder'
    assert not list(cwd.iterdir()), 'the node wrote files (the recorder a bag?)'
    assert '[INFO]' not in output, 'the node started'


@pytest.mark.ros
@pytest.mark.parametrize('node', ('estimator', 'plant', 'recorder'))
def test_unknown_parameter_on_the_command_line(process_guard, node_env, tmp_path, node):
    code, output = run_to_end(process_guard, node_env,
                              [executable(node), '--ros-args', '-p', 'bad_param:=1'], cwd=tmp_path)
    assert code == 2, output
    error = one_error_line(output)
    assert 'bad_param' in error and 'unknown parameter' in error, error


@pytest.mark.ros
def test_unknown_parameter_in_a_params_file(process_guard, node_env, tmp_path):
    params = tmp_path / 'typo.yaml'
    params.write_text('/**/estimator:\n  ros__parameters:\n    kk: [135.0]\n')
    code, output = run_to_end(process_guard, node_env,
                              [executable('estimator'), '--ros-args', '--params-file', params])
    assert code == 2, output
    error = one_error_line(output)
    assert 'kk' in error and 'unknown parameter' in error, error


@pytest.mark.ros
@pytest.mark.parametrize('content, words', [
    (None, ['no such file']),
    ('/**/plant:\n  ros__parameters: {kc: [50.0\n', ['cannot parse']),
    ('- just\n- a list\n', ['expected a mapping']),
])
def test_bad_params_file(process_guard, node_env, tmp_path, content, words):
    params = tmp_path / 'params.yaml'
    if content is not None:
        params.write_text(content)
    code, output = run_to_end(process_guard, node_env,
                              [executable('plant'), '--ros-args', '--params-file', params])
    assert code == 2, output
    error = one_error_line(output)
    assert str(params) in error, error
    for word in words:
        assert word in error, error


@pytest.mark.ros
def test_use_sim_time_in_realtime_is_refused(process_guard, node_env):
    code, output = run_to_end(process_guard, node_env, [executable('controller'), '--ros-args',
                                                        '-p', 'use_sim_time:=true'])
    assert code == 2, output
    error = one_error_line(output)
    assert 'use_sim_time' in error and 'lockstep' in error, error


@pytest.mark.ros
def test_scenario_file_applies_inside_a_namespace(ros_context, process_guard, node_env):
    scenario = REPO_ROOT / 'config' / 'scenarios' / 'fig3e.yaml'
    proc = process_guard.popen([executable('plant'), '--ros-args', '--params-file', scenario,
                                '-p', 'autostart:=false', '-r', '__ns:=/robot1'],
                               env=node_env)
    probe = GraphProbe(ros_context)
    try:
        probe.wait(lambda: '/robot1/plant' in node_names(probe.node), 60.0,
                   'the plant did not come up:\n' + process_guard.output(proc))
        assert probe.get_values('/robot1/plant', 'kc') == [[500.0]]
        # and sim time cannot be switched on at run time in realtime either
        result = probe.set_param('/robot1/plant', bool_value('use_sim_time', True))
        assert not result.successful and 'lockstep' in result.reason, result.reason
    finally:
        probe.close()
    assert process_guard.stop(proc) == 0, process_guard.output(proc)


@pytest.mark.ros
def test_every_shipped_scenario_file_is_a_params_file_rcl_takes(ros_context):
    """
    Each file under config/scenarios/ goes to a node as ``--ros-args --params-file``.

    rcl refuses YAML aliases (the fig5 files had ``&id001`` anchors, so a node given one by
    hand stopped with "Will not support aliasing"); the launcher's run files never had them.
    """
    import rclpy
    from rclpy.context import Context
    files = sorted((REPO_ROOT / 'config' / 'scenarios').glob('*.yaml'))
    assert len(files) >= 20
    for path in files:
        context = Context()
        try:
            rclpy.init(args=['plant', '--ros-args', '--params-file', str(path)],
                       context=context, domain_id=0)
        except Exception as exc:  # noqa: B902 - rcl's own error type varies
            pytest.fail(f'{path.name}: {exc}')
        finally:
            if context.ok():
                rclpy.shutdown(context=context)
