"""
RawTimeSource on a live graph: sim time from /clock's bytes, as rclpy's TimeSource gives it.

The /clock messages come from a separate node (rclpy's own serializer); the use_sim_time
change goes through the node's set_parameters service, as ``ros2 param set`` sends it.
"""

from __future__ import annotations

import time

from afr_testing import wait_for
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
    assert wait_for(condition, timeout_s=TIMEOUT_S, interval_s=0.01,
                    spin=lambda t: executor.spin_once(timeout_sec=t)), what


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


def one_process(domain_id, *names: str):
    """Yield (the named nodes, lockstep on sim time in one context; a helper; an executor)."""
    rclpy = pytest.importorskip('rclpy')
    from adaptive_friction_ros.launch.container import node_factories
    from rclpy.executors import SingleThreadedExecutor
    rclpy.init(args=['container', '--ros-args', '-p', 'mode:=lockstep', '-p',
                     'use_sim_time:=true'], domain_id=domain_id)
    factories = node_factories()
    nodes = [factories[name]() for name in names]
    # not on sim time: rclpy's own TimeSource raises on a tick before 0 (see below)
    helper = rclpy.create_node('clock_source', use_global_arguments=False)
    executor = SingleThreadedExecutor()
    for node in (*nodes, helper):
        executor.add_node(node)
    yield nodes, helper, executor
    executor.shutdown()
    for node in (helper, *nodes):
        try:
            node.destroy_node()
        except Exception:  # noqa: B902 - a test destroyed it already
            pass
    rclpy.try_shutdown()


@pytest.fixture
def composed(domain_id):
    """Return (estimator, controller: one process on sim time, a helper node, an executor)."""
    yield from one_process(domain_id, 'estimator', 'controller')


def set_use_sim_time(helper, executor, node, value: bool) -> None:
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    client = helper.create_client(SetParameters, f'{node.get_fully_qualified_name()}'
                                  '/set_parameters')
    assert client.wait_for_service(timeout_sec=TIMEOUT_S)
    future = client.call_async(SetParameters.Request(parameters=[Parameter(
        name='use_sim_time', value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                                  bool_value=value))]))
    executor.spin_until_future_complete(future, timeout_sec=TIMEOUT_S)
    assert future.result().results[0].successful
    helper.destroy_client(client)


def host_and_other(composed):
    """Return (the feed, the node holding its reader, the other node, helper, executor)."""
    (estimator, controller), helper, executor = composed
    feed = estimator._time_source.feed
    host = feed.host
    return feed, host, controller if host is estimator else estimator, helper, executor


def graph_readers(helper) -> list[str]:
    """Return the nodes reading /clock on the graph, but the helper."""
    return sorted(e.node_name for e in helper.get_subscriptions_info_by_topic('/clock')
                  if e.node_name != helper.get_name())


def tick(pub, executor, nodes, ns: int) -> None:
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    pub.publish(Clock(clock=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))
    spin_until(executor, lambda: all(n.get_clock().now().nanoseconds == ns for n in nodes),
               f'not every clock reached {ns} ns: '
               f'{[n.get_clock().now().nanoseconds for n in nodes]}')


@pytest.mark.ros
def test_nodes_of_one_process_share_one_clock_subscription(composed):
    nodes, helper, executor = composed
    estimator, controller = nodes
    readers = clock_subscriptions(estimator) + clock_subscriptions(controller)
    assert len(readers) == 1 and readers[0].raw
    assert estimator._time_source.feed is controller._time_source.feed
    pub = clock_publisher(helper)
    spin_until(executor, lambda: pub.get_subscription_count() >= 1, 'no /clock reader')
    # one reader on the graph for both
    host = estimator._time_source.feed.host
    assert host in nodes
    spin_until(executor, lambda: graph_readers(helper) == [host.get_name()],
               f'not one reader for both: {graph_readers(helper)}')
    for ns in (5_000_000_007, 6_999_999_999):
        tick(pub, executor, nodes, ns)


@pytest.mark.ros
def test_the_shared_clock_subscription_moves_when_its_node_leaves_sim_time(composed):
    feed, host, other, helper, executor = host_and_other(composed)
    assert clock_subscriptions(host) and not clock_subscriptions(other)
    pub = clock_publisher(helper)
    spin_until(executor, lambda: pub.get_subscription_count() >= 1, 'no /clock reader')
    tick(pub, executor, [host, other], 3_000_000_000)
    set_use_sim_time(helper, executor, host, False)
    assert feed.host is other
    assert not clock_subscriptions(host) and len(clock_subscriptions(other)) == 1
    assert abs(host.get_clock().now().nanoseconds - time.time_ns()) < 1_000_000_000
    spin_until(executor, lambda: graph_readers(helper) == [other.get_name()],
               'the reader did not move')
    tick(pub, executor, [other], 4_000_000_000)
    assert abs(host.get_clock().now().nanoseconds - time.time_ns()) < 1_000_000_000
    set_use_sim_time(helper, executor, host, True)               # joins again
    assert feed.members == [other._time_source, host._time_source]
    tick(pub, executor, [host, other], 5_000_000_000)


@pytest.mark.ros
def test_the_shared_clock_survives_its_host_node_destroyed(composed):
    feed, host, other, helper, executor = host_and_other(composed)
    pub = clock_publisher(helper)
    executor.remove_node(host)
    host.destroy_node()
    assert feed.host is other and len(clock_subscriptions(other)) == 1
    spin_until(executor, lambda: graph_readers(helper) == [other.get_name()],
               'no /clock reader')
    tick(pub, executor, [other], 7_000_000_000)


@pytest.mark.ros
def test_nodes_on_a_feed_are_destroyed_cleanly_after_shutdown(composed):
    import rclpy
    nodes, helper, executor = composed
    feed = nodes[0]._time_source.feed
    executor.shutdown()
    rclpy.shutdown()                      # then the nodes: the feed must not move its reader
    for node in nodes:
        node.destroy_node()
    assert feed.members == [] and feed.subscription is None


@pytest.mark.ros
def test_a_bad_clock_payload_is_counted_by_every_node_of_the_feed(composed):
    nodes, helper, executor = composed
    pub = clock_publisher(helper)
    spin_until(executor, lambda: pub.get_subscription_count() >= 1, 'no /clock reader')
    tick(pub, executor, nodes, 3_000_000_000)
    pub.publish(b'\x00\x01\x00\x00\x09\x00')
    spin_until(executor, lambda: all(n.diagnostics.rejected.get(('/clock', 'malformed')) == 1
                                     for n in nodes),
               f'not counted by both: {[n.diagnostics.rejected for n in nodes]}')
    tick(pub, executor, nodes, 4_000_000_000)


@pytest.mark.ros
def test_a_node_remapping_clock_elsewhere_has_a_feed_of_its_own(domain_id):
    rclpy = pytest.importorskip('rclpy')
    from adaptive_friction_ros.nodes.controller import ControllerNode
    from adaptive_friction_ros.nodes.estimator import EstimatorNode
    from rclpy.executors import SingleThreadedExecutor
    rclpy.init(args=['container', '--ros-args', '-p', 'mode:=lockstep', '-p',
                     'use_sim_time:=true', '-r', 'controller:/clock:=/other_clock'],
               domain_id=domain_id)
    try:
        estimator, controller = EstimatorNode(), ControllerNode()
        helper = rclpy.create_node('clock_source')
        assert estimator._time_source.feed is not controller._time_source.feed
        assert controller._time_source.feed.topic == '/other_clock'
        assert [s.topic_name for s in clock_subscriptions(estimator)] == ['/clock']
        executor = SingleThreadedExecutor()
        for node in (estimator, controller, helper):
            executor.add_node(node)
        from adaptive_friction_ros.ros.qos import clock_qos
        from rosgraph_msgs.msg import Clock
        other = helper.create_publisher(Clock, '/other_clock', clock_qos())
        main = clock_publisher(helper)
        spin_until(executor, lambda: other.get_subscription_count() == 1
                   and graph_readers(helper) == ['estimator'], 'a /clock reader is missing')
        tick(main, executor, [estimator], 2_000_000_000)
        tick(other, executor, [controller], 9_000_000_000)
        assert estimator.get_clock().now().nanoseconds == 2_000_000_000
        executor.shutdown()
        for node in (helper, controller, estimator):
            node.destroy_node()
    finally:
        rclpy.try_shutdown()


@pytest.fixture
def lockstep_trio(domain_id):
    """Return (reference, estimator, controller in one process on sim time, helper, executor)."""
    yield from one_process(domain_id, 'reference', 'estimator', 'controller')


def reference_samples(helper):
    """Return the list the /reference stamps (ns) arrive in."""
    from adaptive_friction_ros.ros.qos import stream_qos
    from trajectory_msgs.msg import JointTrajectory
    stamps: list[int] = []
    helper.create_subscription(
        JointTrajectory, '/reference',
        lambda m: stamps.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec),
        stream_qos('lockstep'))
    return stamps


@pytest.mark.ros
def test_the_lockstep_reference_serves_the_feed_with_its_reliable_reader(lockstep_trio):
    from rclpy.qos import ReliabilityPolicy
    reference, estimator, controller = nodes = lockstep_trio[0]
    helper, executor = lockstep_trio[1:]
    feed = reference._time_source.feed
    assert feed is estimator._time_source.feed is controller._time_source.feed
    assert feed.subscription is None                       # no best-effort reader of its own
    readers = [s for n in nodes for s in clock_subscriptions(n)]
    assert len(readers) == 1 and readers[0] in clock_subscriptions(reference)
    assert readers[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE
    stamps = reference_samples(helper)
    pub = clock_publisher(helper)
    spin_until(executor, lambda: graph_readers(helper) == ['reference'],
               f'not one reader: {graph_readers(helper)}')
    for k, ns in enumerate((1_000_000, 2_000_000, 3_000_000)):
        tick(pub, executor, nodes, ns)                        # every clock follows
        spin_until(executor, lambda: len(stamps) == k + 1, f'no sample for tick {ns}')
    assert stamps == [1_000_000, 2_000_000, 3_000_000]      # one sample per tick


@pytest.mark.ros
def test_the_feed_reads_for_itself_again_when_the_reference_goes(lockstep_trio):
    reference, estimator, controller = lockstep_trio[0]
    helper, executor = lockstep_trio[1:]
    feed = estimator._time_source.feed
    executor.remove_node(reference)
    reference.destroy_node()
    assert feed.subscription is not None and feed.host in (estimator, controller)
    pub = clock_publisher(helper)
    spin_until(executor, lambda: graph_readers(helper) == [feed.host.get_name()],
               f'no reader of the feed: {graph_readers(helper)}')
    tick(pub, executor, [estimator, controller], 8_000_000_000)


@pytest.mark.ros
def test_a_bad_tick_through_the_reference_is_counted_once_by_each_node(lockstep_trio):
    nodes = lockstep_trio[0]
    helper, executor = lockstep_trio[1:]
    pub = clock_publisher(helper)
    spin_until(executor, lambda: graph_readers(helper) == ['reference'], 'no reader')
    tick(pub, executor, nodes, 1_000_000)
    pub.publish(b'\x00\x01\x00\x00\x09\x00')
    spin_until(executor, lambda: all(n.diagnostics.rejected.get(('/clock', 'malformed'))
                                     for n in nodes), 'not counted by every node')
    executor.spin_once(timeout_sec=0.05)
    assert [n.diagnostics.rejected[('/clock', 'malformed')] for n in nodes] == [1, 1, 1]
    tick(pub, executor, nodes, 2_000_000)


@pytest.mark.ros
def test_a_tick_before_time_zero_is_counted_and_stops_nothing(lockstep_trio):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    nodes = lockstep_trio[0]
    helper, executor = lockstep_trio[1:]
    stamps = reference_samples(helper)
    pub = clock_publisher(helper)
    spin_until(executor, lambda: graph_readers(helper) == ['reference'], 'no reader')
    tick(pub, executor, nodes, 1_000_000)
    pub.publish(Clock(clock=Time(sec=-3, nanosec=0)))    # int32 sec: a user can send it
    spin_until(executor, lambda: all(n.diagnostics.rejected.get(('/clock', 'malformed'))
                                     for n in nodes), 'not counted by every node')
    assert all(n.get_clock().now().nanoseconds == 1_000_000 for n in nodes)
    tick(pub, executor, nodes, 2_000_000)                # the graph goes on
    spin_until(executor, lambda: stamps == [1_000_000, 2_000_000],
               f'samples: {stamps}')
