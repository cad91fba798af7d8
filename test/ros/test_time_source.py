"""
RawTimeSource on a live graph: sim time from /clock's bytes, as rclpy's TimeSource gives it.

The /clock messages come from a separate node (rclpy's own serializer); the use_sim_time
change goes through the node's set_parameters service, as ``ros2 param set`` sends it.
"""

from __future__ import annotations

import time

import pytest

TIMEOUT_S = 10.0


@pytest.fixture
def graph(domain_id):
    """Return (estimator node on sim time, a helper node, an executor spinning both)."""
    rclpy = pytest.importorskip('rclpy')
    from adaptive_friction_ros.nodes.estimator import EstimatorNode
    from rclpy.executors import SingleThreadedExecutor
    rclpy.init(args=['estimator', '--ros-args', '-p', 'mode:=lockstep', '-p',
                     'use_sim_time:=true'], domain_id=domain_id)
    node = EstimatorNode()
    helper = rclpy.create_node('clock_source')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.add_node(helper)
    yield node, helper, executor
    executor.shutdown()
    helper.destroy_node()
    node.destroy_node()
    rclpy.try_shutdown()


def spin_until(executor, condition, what: str) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        assert time.monotonic() < deadline, what
        executor.spin_once(timeout_sec=0.01)


def clock_publisher(helper):
    from adaptive_friction_ros.ros.qos import clock_qos
    from rosgraph_msgs.msg import Clock
    return helper.create_publisher(Clock, '/clock', clock_qos())


def clock_subscriptions(node) -> list:
    return [s for s in node.subscriptions if s.topic_name == '/clock']


@pytest.mark.ros
def test_sim_time_follows_clock_messages(graph):
    from adaptive_friction_ros.ros.time_source import RawTimeSource
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    node, helper, executor = graph
    assert type(node._time_source) is RawTimeSource
    subs = clock_subscriptions(node)
    assert len(subs) == 1 and subs[0].raw        # rclpy's deserialising one is gone
    pub = clock_publisher(helper)
    spin_until(executor, lambda: pub.get_subscription_count() >= 1, 'no /clock reader')
    for sec, nanosec in ((5, 7), (6, 999_999_999), (2**31 - 1, 1)):
        pub.publish(Clock(clock=Time(sec=sec, nanosec=nanosec)))
        want = sec * 1_000_000_000 + nanosec
        spin_until(executor, lambda: node.get_clock().now().nanoseconds == want,
                   f'clock never reached {want} ns (at {node.get_clock().now()})')
        assert node.now_ns() == want


@pytest.mark.ros
def test_a_clock_payload_that_does_not_read_is_counted_and_skipped(graph):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    node, helper, executor = graph
    pub = clock_publisher(helper)
    spin_until(executor, lambda: pub.get_subscription_count() >= 1, 'no /clock reader')
    pub.publish(Clock(clock=Time(sec=3, nanosec=0)))
    spin_until(executor, lambda: node.get_clock().now().nanoseconds == 3_000_000_000,
               'first clock not taken')
    pub.publish(b'\x00\x01\x00\x00\x09\x00')           # cut inside sec
    spin_until(executor, lambda: node.diagnostics.rejected.get(('/clock', 'malformed')) == 1,
               f'not counted: {node.diagnostics.rejected}')
    assert node.get_clock().now().nanoseconds == 3_000_000_000
    pub.publish(Clock(clock=Time(sec=4, nanosec=0)))
    spin_until(executor, lambda: node.get_clock().now().nanoseconds == 4_000_000_000,
               'the clock stopped after a bad payload')


@pytest.mark.ros
def test_use_sim_time_false_through_the_parameter_service(graph):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    node, helper, executor = graph
    client = helper.create_client(SetParameters, f'{node.get_fully_qualified_name()}'
                                  '/set_parameters')
    assert client.wait_for_service(timeout_sec=TIMEOUT_S)
    request = SetParameters.Request(parameters=[Parameter(
        name='use_sim_time', value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                                  bool_value=False))])
    future = client.call_async(request)
    executor.spin_until_future_complete(future, timeout_sec=TIMEOUT_S)
    assert future.result().results[0].successful
    assert clock_subscriptions(node) == []
    now = node.get_clock().now().nanoseconds
    assert abs(now - time.time_ns()) < 1_000_000_000    # system time again
