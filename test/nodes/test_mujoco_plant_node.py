"""
The plant node on the MuJoCo backend, started by hand with a shipped scenario file.

The scenario names its MJCF relative to the package's config/ (``models/two_link.xml``);
the node runs in an empty working directory, so the file is found through the install.
A joint the MJCF does not have, or a missing MJCF, stops a node with one line and exit 2.
"""

from __future__ import annotations

from afr_graph import GraphProbe
from afr_testing import executable, node_names, one_error_line, REPO_ROOT, run_to_end
import pytest

SCENARIO = REPO_ROOT / 'config' / 'scenarios' / 'fig5_mujoco.yaml'


@pytest.mark.ros
def test_plant_node_runs_the_mjcf_of_a_scenario_file(ros_context, process_guard, node_env,
                                                     tmp_path):
    proc = process_guard.popen([executable('plant'), '--ros-args', '--params-file', SCENARIO,
                                '-p', 'autostart:=false'], env=node_env, cwd=tmp_path)
    probe = GraphProbe(ros_context)
    try:
        probe.wait(lambda: '/plant' in node_names(probe.node), 60.0,
                   'the plant did not come up:\n' + process_guard.output(proc))
        assert probe.get_values('/plant', 'backend') == ['mujoco']
        assert probe.get_values('/plant', 'model_file') == ['models/two_link.xml']
    finally:
        probe.close()
    assert process_guard.stop(proc) == 0, process_guard.output(proc)
    assert 'plant mujoco models/two_link.xml' in process_guard.output(proc)


@pytest.mark.ros
@pytest.mark.parametrize('node, extra, words', [
    ('plant', ['-p', 'joints:=[joint1, wrist]', '-p', 'command_joints:=[joint1, wrist]'],
     ["'wrist' is not a joint", 'joint1, joint2']),
    ('estimator', ['-p', 'model_file:=models/none.xml'], ['models/none.xml', 'no such MJCF']),
])
def test_a_bad_model_stops_a_node_with_one_line(process_guard, node_env, tmp_path, node,
                                                extra, words):
    code, output = run_to_end(process_guard, node_env,
                              [executable(node), '--ros-args', '--params-file', SCENARIO,
                               *extra], cwd=tmp_path)
    assert code == 2, output
    error = one_error_line(output)
    for word in words:
        assert word in error, error
