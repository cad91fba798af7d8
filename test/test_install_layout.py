"""
The colcon install layout that ``ros2 run`` relies on, and the installed executables.

There is no ``ros2`` CLI here, so these tests check what it would look for (the ament index
marker, ``share/<pkg>/package.xml``, executables under ``lib/<pkg>/``) and run the installed
executables directly, observing them from an rclpy node.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

from afr_testing import (
    colcon_build, EXECUTABLES, node_names, PACKAGE, REPO_ROOT, ros_env, topic_publishers,
    wait_for,
)
import pytest

REQUIRED_EXEC_DEPENDS = {
    'rclpy', 'sensor_msgs', 'std_msgs', 'trajectory_msgs', 'rosgraph_msgs', 'diagnostic_msgs',
    'std_srvs', 'builtin_interfaces', 'ament_index_python', 'python3-numpy', 'python3-yaml',
    'python3-matplotlib',
}
REQUIRED_TEST_DEPENDS = {'ament_flake8', 'ament_pep257', 'python3-pytest'}


@pytest.fixture(scope='module')
def copied_prefix(tmp_path_factory) -> Path:
    """Return the prefix of a plain (non-symlink) colcon install into a temporary dir."""
    return colcon_build(tmp_path_factory.mktemp('layout'), symlink_install=False)


def test_package_xml_lists_dependencies():
    root = ET.parse(REPO_ROOT / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == PACKAGE
    assert root.findtext('version') == '0.1.0'
    assert root.findtext('license') == 'Apache-2.0'
    assert root.find('maintainer') is not None and root.find('maintainer').get('email')
    assert (root.findtext('description') or '').strip()
    exec_deps = {e.text for e in root.findall('exec_depend')}
    test_deps = {e.text for e in root.findall('test_depend')}
    assert REQUIRED_EXEC_DEPENDS <= exec_deps, REQUIRED_EXEC_DEPENDS - exec_deps
    assert REQUIRED_TEST_DEPENDS <= test_deps, REQUIRED_TEST_DEPENDS - test_deps
    assert root.findtext('export/build_type') == 'ament_python'


def test_install_layout(copied_prefix):
    lib = copied_prefix / 'lib' / PACKAGE
    missing = [name for name in EXECUTABLES if not (lib / name).is_file()]
    assert not missing, f'executables missing under {lib}: {missing}'
    not_exec = [name for name in EXECUTABLES if not os.access(lib / name, os.X_OK)]
    assert not not_exec, f'not executable: {not_exec}'
    marker = copied_prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
    assert marker.is_file()
    assert (copied_prefix / 'share' / PACKAGE / 'package.xml').is_file()
    source = sorted(p.name for p in (REPO_ROOT / 'config' / 'scenarios').glob('*.yaml'))
    share_scenarios = copied_prefix / 'share' / PACKAGE / 'config' / 'scenarios'
    installed = sorted(p.name for p in share_scenarios.glob('*.yaml'))
    assert source, 'no scenario files under config/scenarios/'
    assert installed == source


def test_executables_use_the_building_interpreter(copied_prefix):
    """The scripts' shebang is the interpreter colcon ran setup.py with (the venv's)."""
    for name in EXECUTABLES:
        first = (copied_prefix / 'lib' / PACKAGE / name).read_text().splitlines()[0]
        assert first.startswith('#!'), f'{name}: no shebang'
        interpreter = Path(first[2:].split()[0])
        # resolved: a venv reached through a symlink is the same venv
        assert interpreter.parent.resolve() == (Path(sys.prefix) / 'bin').resolve(), \
            f'{name}: {first}'


def test_ament_index_finds_the_package(copied_prefix, domain_id):
    code = ('from ament_index_python.packages import get_package_share_directory, '
            'get_package_prefix; '
            f'print(get_package_prefix("{PACKAGE}")); '
            f'print(get_package_share_directory("{PACKAGE}"))')
    out = subprocess.run([sys.executable, '-c', code], env=ros_env(domain_id,
                         prefix=copied_prefix), capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    prefix, share = out.stdout.split()
    assert Path(prefix).resolve() == copied_prefix.resolve()
    assert Path(share).resolve() == (copied_prefix / 'share' / PACKAGE).resolve()


def test_simulate_help(copied_prefix, domain_id):
    exe = copied_prefix / 'lib' / PACKAGE / 'simulate'
    out = subprocess.run([str(exe), '--help'], env=ros_env(domain_id, prefix=copied_prefix),
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert '--scenario' in out.stdout


@pytest.mark.ros
def test_installed_reference_node_on_graph(copied_prefix, domain_id, process_guard,
                                           ros_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    exe = copied_prefix / 'lib' / PACKAGE / 'reference'
    proc = process_guard.popen(
        [exe, '--ros-args', '-r', '__node:=layout_probe', '-p', 'rate_hz:=50.0'],
        env=ros_env(domain_id, prefix=copied_prefix))

    node = rclpy.create_node('layout_observer', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received = []
    node.create_subscription(JointTrajectory, '/reference', received.append, 10)

    def spin(timeout: float) -> None:
        executor.spin_once(timeout_sec=timeout)

    def alive_or_fail() -> None:
        if proc.poll() is not None:
            pytest.fail(f'reference exited with {proc.returncode}:\n'
                        f'{process_guard.output(proc)}')

    try:
        def on_graph() -> bool:
            alive_or_fail()
            return '/layout_probe' in node_names(node)
        assert wait_for(on_graph, timeout_s=30.0, interval_s=0.05, spin=spin), \
            f'/layout_probe never appeared; seen {sorted(node_names(node))}\n' \
            f'{process_guard.output(proc)}'

        def publishing() -> bool:
            alive_or_fail()
            return 'layout_probe' in topic_publishers(node, '/reference')
        assert wait_for(publishing, timeout_s=15.0, interval_s=0.05, spin=spin), \
            f'/reference publishers: {topic_publishers(node, "/reference")}'
        # in realtime mode the reference starts its clock at the first /joint_states
        state_pub = node.create_publisher(JointState, '/joint_states', 10)

        def got_reference() -> bool:
            alive_or_fail()
            state = JointState(name=['joint1'], position=[0.0], velocity=[0.0], effort=[0.0])
            state.header.stamp = node.get_clock().now().to_msg()
            state_pub.publish(state)
            return bool(received)
        assert wait_for(got_reference, timeout_s=15.0, interval_s=0.05, spin=spin), \
            'no message received on /reference'
        assert received[0].joint_names, 'JointTrajectory without joint_names'
        assert len(received[0].points) == 1
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()

    rc = process_guard.stop(proc, timeout_s=15.0)
    assert rc == 0, f'reference did not exit cleanly on SIGINT (rc={rc}):\n' \
        f'{process_guard.output(proc)}'
