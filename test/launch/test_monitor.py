"""
The launcher's monitor assembles the rows of a run (core.alignment's rule).

No node runs: the test feeds serialized messages with their message info (as the
middleware hands them over) into a :class:`Monitor` and checks the trace it assembles, in
both timing modes, with a message missing.  Lockstep pairs by publication sequence number;
realtime takes per row the last message that arrived before the next state.
"""

from __future__ import annotations

from adaptive_friction_ros.core.scenarios import load_scenario
import pytest

STEPS = 5
DT_NS = 1_000_000


def _feed(monitor, *, skip_khat: int | None = None, khat_until: int = STEPS + 1) -> None:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from adaptive_friction_ros.ros.messages import ns_to_stamp

    def put(key: str, seq: int, msg, arrival_ns: int) -> None:
        monitor.observed.add(key, serialize_message(msg), {
            'publication_sequence_number': seq, 'received_timestamp': arrival_ns,
            'source_timestamp': arrival_ns})

    for k in range(STEPS + 1):
        seq, stamp, t = k + 1, ns_to_stamp(k * DT_NS), 10 * k * DT_NS
        state = JointState(name=['joint1'], position=[0.1 * k], velocity=[1.0 + k],
                           effort=[10.0 * k])
        state.header.stamp = stamp
        put('state', seq, state, t)
        put('truth', seq, Float64MultiArray(data=[50.0]), t + 1)
        ref = JointTrajectory(joint_names=['joint1'], points=[JointTrajectoryPoint(
            positions=[1.0], velocities=[0.0], accelerations=[0.0])])
        ref.header.stamp = stamp
        put('ref', seq, ref, t + 2)
        if k != skip_khat and k < khat_until:
            put('khat', seq, Float64MultiArray(data=[float(k)]), t + 3)
        put('cmd', seq, Float64MultiArray(data=[-1.0 - k]), t + 4)


@pytest.fixture
def make_monitor(domain_id, monkeypatch):
    """Return a factory of Monitors on the test's domain id (closed at teardown)."""
    pytest.importorskip('rclpy')
    from adaptive_friction_ros.launch.monitor import Monitor

    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id))
    made = []

    def make(mode: str):
        monitor = Monitor(load_scenario('fig3a', duration=STEPS * 1e-3), mode=mode)
        made.append(monitor)
        return monitor
    yield make
    for monitor in made:
        monitor.close()


@pytest.mark.ros
def test_lockstep_rows_pair_by_sequence_number(make_monitor):
    monitor = make_monitor('lockstep')
    _feed(monitor)
    trace = monitor.observed.trace()
    assert trace.n_steps == STEPS
    assert list(trace.khat[:, 0]) == [float(k) for k in range(STEPS)]
    assert list(trace.u[:, 0]) == [-1.0 - k for k in range(STEPS)]
    assert list(trace.x[:, 0]) == [0.1 * k for k in range(STEPS)]
    assert list(trace.t) == [k * 1e-3 for k in range(STEPS)]


@pytest.mark.ros
def test_lockstep_missing_message_is_an_error(make_monitor):
    monitor = make_monitor('lockstep')
    _feed(monitor, skip_khat=2)
    with pytest.raises(RuntimeError, match='incomplete'):
        monitor.observed.trace()


@pytest.mark.ros
def test_realtime_rows_take_the_latest_message_before_the_next_state(make_monitor):
    monitor = make_monitor('realtime')
    _feed(monitor, skip_khat=2)
    trace = monitor.observed.trace()
    assert trace.n_steps == STEPS
    # the estimate of step 2 never came: the row keeps the one in effect (step 1's), as the
    # controller (latest wins) did
    assert list(trace.khat[:, 0]) == [0.0, 1.0, 1.0, 3.0, 4.0]
    assert list(trace.u[:, 0]) == [-1.0 - k for k in range(STEPS)]
    assert trace.meta['incomplete_rows_dropped'] == 0


@pytest.mark.ros
def test_realtime_rows_before_the_first_estimate_are_dropped(make_monitor):
    monitor = make_monitor('realtime')
    _feed(monitor, skip_khat=0)
    trace = monitor.observed.trace()
    assert list(trace.khat[:, 0]) == [1.0, 2.0, 3.0, 4.0]
    assert list(trace.x[:, 0]) == [0.1 * k for k in range(1, STEPS)]
    assert trace.meta['incomplete_rows_dropped'] == 1


@pytest.mark.ros
def test_lockstep_progress_counts_only_the_messages_the_nodes_accept(make_monitor):
    """
    A rejected message (a fault injector's NaN estimate) fills the raw count, not a row.

    With the fifth estimate not yet in, the raw counts covered the run (STEPS + 1 estimates,
    one of them NaN) and the launcher took the trace a message early: "step ... is
    incomplete".  Progress now counts what the nodes would take.
    """
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray
    monitor = make_monitor('lockstep')
    _feed(monitor, khat_until=STEPS - 1)       # estimates of steps 0-3 of 0-4 arrived
    observed = monitor.observed
    assert observed.complete_rows() == STEPS - 1            # the raw count of khat
    bad = serialize_message(Float64MultiArray(data=[float('nan')]))
    observed.add('khat', bad, {'publication_sequence_number': 99, 'received_timestamp': 1,
                               'source_timestamp': 1})
    observed.add('khat', bad, {'publication_sequence_number': 100, 'received_timestamp': 2,
                               'source_timestamp': 2})
    assert min(observed.counts().values()) >= STEPS           # raw: the run looks complete
    assert observed.complete_rows() == STEPS - 1            # usable: one estimate short
    good = serialize_message(Float64MultiArray(data=[4.0]))
    observed.add('khat', good, {'publication_sequence_number': STEPS, 'received_timestamp': 3,
                                'source_timestamp': 3})
    assert observed.complete_rows() == STEPS
    assert observed.trace().n_steps == STEPS


@pytest.mark.ros
def test_lost_messages_are_counted_per_topic_from_sequence_numbers(make_monitor):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray
    monitor = make_monitor('realtime')
    _feed(monitor, skip_khat=2)                 # estimate 3 of 6 (seq 3) never arrived
    observed = monitor.observed
    # a restarted estimator numbers from 1 again: a new writer, not a loss
    for seq, arrival in ((1, 100 * DT_NS), (2, 101 * DT_NS), (5, 102 * DT_NS)):
        observed.add('khat', serialize_message(Float64MultiArray(data=[9.0])), {
            'publication_sequence_number': seq, 'received_timestamp': arrival,
            'source_timestamp': arrival})
    assert observed.lost() == {'/joint_states': 0, '/reference': 0, '/friction_estimate': 3,
                               '/effort_commands': 0, '/plant/friction_truth': 0}
    assert observed.trace().meta['lost_messages']['/friction_estimate'] == 3


@pytest.mark.ros
def test_the_monitor_reads_best_effort_in_realtime_and_reliable_in_lockstep(make_monitor):
    from rclpy.qos import ReliabilityPolicy
    for mode, want in (('realtime', ReliabilityPolicy.BEST_EFFORT),
                       ('lockstep', ReliabilityPolicy.RELIABLE)):
        monitor = make_monitor(mode)
        assert sorted(monitor.subs) == ['cmd', 'khat', 'ref', 'state', 'truth']
        assert {sub.qos_profile.reliability for sub in monitor.subs.values()} == {want}
        assert {sub.qos_profile.depth for sub in monitor.subs.values()} == {1000}


@pytest.mark.ros
def test_realtime_latency_pairs_a_command_with_the_state_published_before_it(make_monitor):
    """
    A composed graph commands a state before the monitor, in another process, hears it.

    States published 20 us after their stamps reach the monitor 400 us after them; each
    command goes out 200 us after its state's stamp and arrives 250 us after it.  The
    command built from a state is the first sent after the state was published: latency
    250 us every step.  Paired with the first command sent after the state reached the
    monitor, each state would take the next one: 1250 us.
    """
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from adaptive_friction_ros.ros.messages import ns_to_stamp
    monitor = make_monitor('realtime')
    observed = monitor.observed
    base = 1_000 * DT_NS
    for k in range(STEPS + 1):
        stamp = base + k * DT_NS
        state = JointState(name=['joint1'], position=[0.0], velocity=[0.0], effort=[1.0])
        state.header.stamp = ns_to_stamp(stamp)
        observed.add('state', serialize_message(state), {
            'publication_sequence_number': k + 1, 'received_timestamp': stamp + 400_000,
            'source_timestamp': stamp + 20_000})
        observed.add('cmd', serialize_message(Float64MultiArray(data=[1.0])), {
            'publication_sequence_number': k + 1, 'received_timestamp': stamp + 250_000,
            'source_timestamp': stamp + 200_000})
    timing = observed.timing()
    assert timing['latency_p50_us'] == pytest.approx(250.0)
    assert timing['latency_p99_us'] == pytest.approx(250.0)
    assert timing['control_rate_hz'] == pytest.approx(1000.0)


@pytest.mark.ros
def test_lockstep_speed_runs_from_the_first_to_the_last_state_published(make_monitor):
    """STEPS states published 250 us apart (arriving in another order): 4000 steps/s."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    monitor = make_monitor('lockstep')
    observed = monitor.observed
    assert observed.steps_per_s() is None
    data = serialize_message(JointState(name=['joint1'], position=[0.0], velocity=[0.0],
                                        effort=[0.0]))
    # one more state than the run has (the plant's last): left out
    for k in (1, 0, 2, 4, 3, STEPS):
        sent = 5_000_000 + k * 250_000 + (10**9 if k == STEPS else 0)
        observed.add('state', data, {'publication_sequence_number': k + 1,
                                     'received_timestamp': sent + 99, 'source_timestamp': sent})
    assert observed.steps_per_s() == pytest.approx(4000.0)
