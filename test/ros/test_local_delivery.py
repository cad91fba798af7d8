"""
In-process delivery (adaptive_friction_ros.ros.local_delivery): order, echoes, outsiders.

The first tests drive :class:`LocalDelivery` with plain callables (the order and the echo
rule are plain logic); the last ones run the real estimator and controller nodes in one
rclpy context, as the container does, with a helper node as the outside world.
"""

from __future__ import annotations

import time

from adaptive_friction_ros.ros.local_delivery import ECHO_WINDOW, LocalDelivery
from afr_testing import wait_for
import pytest

TOPIC, OTHER = '/joint_states', '/friction_estimate'


class Log:
    """Callbacks that record what they got, in one shared list."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, bytes]] = []

    def reader(self, name: str, then=None):
        def on_bytes(data: bytes) -> None:
            self.calls.append((name, data))
            if then is not None:
                then(data)
        return on_bytes


def test_a_callbacks_publishes_are_delivered_after_it_in_order():
    bus, log = LocalDelivery(), Log()
    # the estimator's reader publishes an estimate for each state: it queues behind
    bus.reader(TOPIC, bytes, log.reader('estimator', lambda d: bus.publish(OTHER, bytes,
                                                                           b'k' + d)))
    bus.reader(TOPIC, bytes, log.reader('controller'))
    bus.reader(OTHER, bytes, log.reader('controller estimate'))

    def cycle() -> None:
        bus.publish(TOPIC, bytes, b's1')
        log.calls.append(('cycle end', b''))
    bus.run(cycle)
    assert log.calls == [('cycle end', b''), ('estimator', b's1'), ('controller', b's1'),
                         ('controller estimate', b'ks1')]
    assert bus.delivered == 3


def test_a_publish_outside_a_callback_is_delivered_at_once():
    bus, log = LocalDelivery(), Log()
    bus.reader(TOPIC, bytes, log.reader('a'))
    bus.publish(TOPIC, bytes, b'x')
    assert log.calls == [('a', b'x')]
    bus.publish(OTHER, bytes, b'nobody')      # no reader: nothing happens
    assert bus.delivered == 1


def test_only_readers_of_the_same_type_get_it():
    bus, log = LocalDelivery(), Log()
    bus.reader(TOPIC, bytes, log.reader('bytes'))
    bus.reader(TOPIC, str, log.reader('str'))
    bus.publish(TOPIC, bytes, b'x')
    assert log.calls == [('bytes', b'x')]


def test_the_middleware_copy_of_a_local_message_is_an_echo():
    bus = LocalDelivery()
    entry = bus.reader(TOPIC, bytes, lambda d: None)
    for data in (b'a', b'b', b'c'):
        bus.publish(TOPIC, bytes, data)
    assert entry.is_echo(b'a')                 # in order
    assert not entry.is_echo(b'z')             # an outside message
    assert entry.is_echo(b'c')                 # b was dropped on the way (latest wins)
    assert list(entry.pending) == [] and entry.echoes == 2
    assert not entry.is_echo(b'b')             # gone with the older ones: now an outsider


def test_equal_payloads_are_matched_one_for_one():
    bus = LocalDelivery()
    entry = bus.reader(OTHER, bytes, lambda d: None)
    bus.publish(OTHER, bytes, b'same')
    bus.publish(OTHER, bytes, b'same')
    assert entry.is_echo(b'same') and entry.is_echo(b'same')
    assert not entry.is_echo(b'same')          # a third one came from elsewhere


def test_the_echo_window_is_bounded():
    bus = LocalDelivery()
    entry = bus.reader(TOPIC, bytes, lambda d: None)
    for i in range(ECHO_WINDOW + 10):          # copies that never come (best effort)
        bus.publish(TOPIC, bytes, str(i).encode())
    assert len(entry.pending) == ECHO_WINDOW
    assert not entry.is_echo(b'0')
    assert entry.is_echo(str(ECHO_WINDOW + 9).encode())


def test_a_removed_reader_gets_nothing_queued_for_it():
    bus, log = LocalDelivery(), Log()
    late = bus.reader(TOPIC, bytes, log.reader('late'))

    def cycle() -> None:
        bus.publish(TOPIC, bytes, b'x')
        bus.remove(late)                       # the reference drops its start reader
    bus.run(cycle)
    assert log.calls == []
    bus.publish(TOPIC, bytes, b'y')
    assert log.calls == []


def test_a_failing_callback_leaves_the_delivery_usable():
    bus, log = LocalDelivery(), Log()

    def fail(_data: bytes) -> None:
        raise RuntimeError('boom')
    bus.reader(TOPIC, bytes, fail)
    with pytest.raises(RuntimeError):
        bus.publish(TOPIC, bytes, b'x')
    bus.reader(OTHER, bytes, log.reader('b'))
    bus.publish(OTHER, bytes, b'y')            # not stuck "running"
    assert log.calls == [('b', b'y')]


def test_deferred_work_runs_after_the_drain_of_an_event_that_closes_a_cycle():
    bus, log = LocalDelivery(), Log()
    bus.closers = 1
    bus.reader('/effort_commands', bytes, log.reader('plant'))

    def other_event() -> None:
        bus.defer(lambda: log.calls.append(('slack', b'')))
        log.calls.append(('reference', b''))
    bus.run(other_event)
    assert log.calls == [('reference', b'')]   # no command in it: the work waits

    def closing_event() -> None:
        bus.publish('/effort_commands', bytes, b'u', closes_cycle=True)
        bus.defer(lambda: bus.publish('/effort_commands', bytes, b'late'))
    bus.run(closing_event)
    # one item per closed cycle, after the command's delivery; the second waits
    assert log.calls[1:] == [('plant', b'u'), ('slack', b'')]
    bus.run(lambda: bus.publish('/effort_commands', bytes, b'v', closes_cycle=True))
    # what deferred work publishes is delivered in the same event
    assert log.calls[3:] == [('plant', b'v'), ('plant', b'late')]


def test_deferred_work_without_a_closing_writer_runs_after_the_next_drain():
    bus, log = LocalDelivery(), Log()
    bus.reader(TOPIC, bytes, log.reader('estimator'))

    def cycle() -> None:
        bus.publish(TOPIC, bytes, b's')
        bus.defer(lambda: log.calls.append(('slack', b'')))
    bus.run(cycle)
    assert log.calls == [('estimator', b's'), ('slack', b'')]
    bus.defer(lambda: log.calls.append(('now', b'')))   # outside an event: at once
    assert log.calls[-1] == ('now', b'')


def test_enable_is_per_context():
    a, b = object(), object()
    try:
        bus = LocalDelivery.enable(a)
        assert LocalDelivery.enable(a) is bus and LocalDelivery.of(a) is bus
        assert LocalDelivery.of(b) is None
    finally:
        LocalDelivery.disable(a)
    assert LocalDelivery.of(a) is None


# -- the real nodes in one process -----------------------------------------------------------
TIMEOUT_S = 20.0


@pytest.fixture
def composed(domain_id):
    """Yield (estimator, controller, helper, executor): realtime, local delivery on."""
    rclpy = pytest.importorskip('rclpy')
    from adaptive_friction_ros.launch.container import node_factories
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.utilities import get_default_context
    rclpy.init(args=['container', '--ros-args', '-p', 'mode:=realtime'], domain_id=domain_id)
    context = get_default_context()
    LocalDelivery.enable(context)
    factories = node_factories()
    nodes = [factories['estimator'](), factories['controller']()]
    helper = rclpy.create_node('outside', use_global_arguments=False)
    executor = SingleThreadedExecutor()
    for node in (*nodes, helper):
        executor.add_node(node)
    yield (*nodes, helper, executor)
    executor.shutdown()
    for node in (helper, *nodes):
        node.destroy_node()
    rclpy.try_shutdown()
    LocalDelivery.disable(context)


def _publishers(helper):
    from adaptive_friction_ros.ros.qos import publisher_qos
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    qos = publisher_qos('realtime')
    return (helper.create_publisher(JointState, '/joint_states', qos),
            helper.create_publisher(Float64MultiArray, '/friction_estimate', qos))


def _state(stamp_ns: int):
    from sensor_msgs.msg import JointState
    msg = JointState(name=['joint1'], position=[0.0], velocity=[0.1], effort=[1.0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return msg


def _spin_until(executor, condition, what: str) -> None:
    """Spin one event at a time until ``condition()`` (the test fails with ``what``)."""
    assert wait_for(condition, timeout_s=TIMEOUT_S, interval_s=0.01,
                    spin=lambda t: executor.spin_once(timeout_sec=t)), what


def _wait_matched(executor, publisher, readers: int) -> None:
    _spin_until(executor, lambda: publisher.get_subscription_count() >= readers,
                'the nodes did not match the helper')


def _estimate_reader(node):
    return next(e for e in node._local_readers.values() if e.topic == '/friction_estimate')


@pytest.mark.ros
def test_the_estimate_reaches_the_controller_in_the_states_event(composed):
    estimator, controller, helper, executor = composed
    states, _ = _publishers(helper)
    _wait_matched(executor, states, 2)
    states.publish(_state(time.time_ns()))
    _spin_until(executor, lambda: estimator.writer.sent > 0, 'the estimator got no state')
    # the event that ran the estimator's state callback also ran the controller's
    # estimate callback; through the middleware alone it would be a later event
    assert controller._n_estimates == 1


@pytest.mark.ros
def test_each_estimate_is_taken_once_and_outside_ones_still_arrive(composed):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    estimator, controller, helper, executor = composed
    states, estimates = _publishers(helper)
    _wait_matched(executor, states, 2)
    _wait_matched(executor, estimates, 1)
    entry = _estimate_reader(controller)
    n = 20
    start = time.time_ns()
    for i in range(n):
        states.publish(_state(start + i * 1_000_000))
        _spin_until(executor, lambda: estimator.writer.sent == i + 1, f'state {i}')
    # the middleware's copies of the local estimates arrive (the reader keeps the latest
    # one: some are replaced on the way) and are dropped as echoes
    _spin_until(executor, lambda: not entry.pending, f'{len(entry.pending)} copies pending')
    assert controller._n_estimates == n
    echoes = entry.echoes
    assert 1 <= echoes <= n
    # an estimate from another node (a tool, a fault) is taken as before
    outside = Float64MultiArray(data=[7.5])
    outside.layout.dim = [MultiArrayDimension(label='joints', size=1, stride=1)]
    estimates.publish(outside)
    _spin_until(executor, lambda: controller._n_estimates == n + 1, 'the outside estimate')
    assert list(controller._khat) == [7.5]
    bad = Float64MultiArray(data=[float('nan')])
    bad.layout.dim = [MultiArrayDimension(label='joints', size=1, stride=1)]
    estimates.publish(bad)
    _spin_until(executor, lambda: controller.diagnostics.rejected_messages == 1,
                'the outside NaN estimate was not rejected')
    assert controller._n_estimates == n + 1 and entry.echoes == echoes


def _subscriptions(*nodes):
    """Return {(node name, topic): subscription} of the nodes' local readers."""
    return {(node.get_name(), sub.topic_name): sub
            for node in nodes for sub in node._local_readers}


@pytest.mark.ros
@pytest.mark.xfail(strict=True, reason='known limitation: an outside state taken by the '
                   "estimator's event first reaches the controller after its estimate")
def test_a_state_from_another_process_is_commanded_in_the_estimators_event(composed):
    # A plant in another process: each of the two nodes' subscriptions takes its state in
    # its own event, in the middleware's order (on the SingleThreadedExecutor the
    # estimator's came first in 3 of 6 runs).  Then the estimate, handed over at once,
    # reaches the controller before its state, and the command waits for the next
    # estimate: a period late.  Handing an outside message to the topic's other local
    # readers first fixes the order, but the echo rule (equal bytes) then miscounts
    # repeated identical outside messages (test_faults' composed case); see the note of
    # bench/README.md, session 15.
    from rclpy.serialization import serialize_message
    estimator, controller, helper, executor = composed
    subscriptions = _subscriptions(estimator, controller)
    start = time.time_ns()
    subscriptions['controller', '/reference'].callback(serialize_message(_sample(start)))
    sent = []
    publish = controller.writer.publisher.publish
    controller.writer.publisher.publish = lambda data: (sent.append(data), publish(data))
    state = serialize_message(_state(start))
    subscriptions['estimator', '/joint_states'].callback(state)
    assert estimator.writer.sent == 1
    assert len(sent) == 1, 'the estimate came before its state: no command in its event'


def _sample(stamp_ns: int):
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    msg = JointTrajectory(joint_names=['joint1'], points=[JointTrajectoryPoint(
        positions=[0.0], velocities=[0.0], accelerations=[0.0])])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return msg


@pytest.mark.ros
def test_a_due_report_waits_for_the_slack_after_the_command(composed):
    # the middleware's events played by hand (the state to the controller, then to the
    # estimator, whose estimate is handed over in its event), so the order is fixed
    from rclpy.serialization import serialize_message
    estimator, controller, helper, executor = composed
    for node in (estimator, controller):
        node.diagnostics._timer.cancel()       # the test plays the 1 Hz timers itself
    subscriptions = _subscriptions(estimator, controller)
    order: list[str] = []

    def spy(publisher, name: str) -> None:
        publish = publisher.publish
        publisher.publish = lambda data: (order.append(name), publish(data))
    spy(estimator.diagnostics._pub, 'estimator report')
    spy(controller.diagnostics._pub, 'controller report')
    spy(controller.writer.publisher, 'command')

    def cycle(stamp_ns: int) -> None:
        sample = serialize_message(_sample(stamp_ns))
        state = serialize_message(_state(stamp_ns))
        subscriptions['controller', '/reference'].callback(sample)
        subscriptions['controller', '/joint_states'].callback(state)
        subscriptions['estimator', '/joint_states'].callback(state)   # its event: the command
    start = time.time_ns()
    cycle(start)
    assert order == ['command']
    # both 1 Hz timers fire between two cycles: the reports wait
    estimator.diagnostics._on_timer()
    controller.diagnostics._on_timer()
    assert order == ['command']
    for i in (1, 2):
        order.clear()
        cycle(start + i * 1_000_000)
        # in the estimator's event: the command, then one report (one per closed cycle)
        assert order == ['command', ('estimator report', 'controller report')[i - 1]]
