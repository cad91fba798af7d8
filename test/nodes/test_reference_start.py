"""Realtime reference: t = 0 is held until the loop is closed (first applied effort)."""

from __future__ import annotations

import math
import time

from afr_testing import executable, REPO_ROOT, wait_for
import pytest

SCENARIO = REPO_ROOT / 'config' / 'scenarios' / 'fig6.yaml'   # sine, amplitude 1, T = 2 s


@pytest.mark.ros
def test_reference_holds_t0_until_the_first_applied_effort(process_guard, node_env,
                                                           ros_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    process_guard.popen([executable('reference'), '--ros-args', '--params-file',
                         str(SCENARIO), '-p', 'mode:=realtime'], env=node_env)
    node = rclpy.create_node('reference_start_test', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    samples = []
    node.create_subscription(JointTrajectory, '/reference',
                             lambda m: samples.append(tuple(m.points[0].positions)
                                                      + tuple(m.points[0].velocities)), 100)
    states = node.create_publisher(JointState, '/joint_states', 10)

    def spin_until(condition, what, timeout_s=30.0):
        assert wait_for(condition, timeout_s=timeout_s,
                        spin=lambda t: executor.spin_once(timeout_sec=t)), what

    def publish(effort):
        msg = JointState(name=['joint1'], position=[0.0], velocity=[0.0], effort=[effort])
        msg.header.stamp = node.get_clock().now().to_msg()
        states.publish(msg)

    spin_until(lambda: node.count_subscribers('/joint_states') >= 1, 'reference subscribed')
    start = time.monotonic()
    while time.monotonic() - start < 0.3 or len(samples) < 50:   # plant running, no command
        publish(0.0)
        executor.spin_once(timeout_sec=0.002)
    held = samples[-50:]
    assert all(s == (0.0, math.pi) for s in held), held[:3]   # sin(pi t), t = 0
    publish(5.0)                                               # the loop is closed
    mark = len(samples)
    spin_until(lambda: len(samples) > mark and samples[-1][0] > 0.05, 'reference running')
    x, v = samples[-1]             # sin(pi t), pi cos(pi t) at some t > 0
    assert x == pytest.approx(math.sin(math.acos(v / math.pi)), abs=1e-9)
    node.destroy_node()
