"""LoopNode.now_ns: the system clock in realtime (no sim time there), the ROS clock else."""

from __future__ import annotations

import time

import pytest


@pytest.fixture
def reference_node(domain_id):
    """Return a factory of ReferenceNode on the default context, with these parameters."""
    rclpy = pytest.importorskip('rclpy')
    from adaptive_friction_ros.nodes.reference import ReferenceNode
    made = []

    def make(*params: str):
        args = ['reference', '--ros-args'] + [a for p in params for a in ('-p', p)]
        rclpy.init(args=args, domain_id=domain_id)
        node = ReferenceNode()
        made.append(node)
        return node
    yield make
    for node in made:
        node.destroy_node()
    rclpy.try_shutdown()


@pytest.mark.ros
def test_realtime_now_is_the_ros_clock(reference_node):
    node = reference_node('mode:=realtime')
    before = node.get_clock().now().nanoseconds
    now = node.now_ns()
    after = node.get_clock().now().nanoseconds
    assert before <= now <= after
    assert abs(now - time.time_ns()) < 1_000_000_000


@pytest.mark.ros
def test_lockstep_now_is_sim_time(reference_node):
    node = reference_node('mode:=lockstep', 'use_sim_time:=true')
    assert node.now_ns() == node.get_clock().now().nanoseconds == 0   # no /clock yet
