"""
The launcher's monitor pairs the messages of a step by publication sequence number.

No node runs: the test feeds serialized messages (as the middleware would hand them over)
into a :class:`Monitor` and checks the trace it assembles, in both timing modes, with a
message missing.
"""

from __future__ import annotations

from adaptive_friction_ros.core.scenarios import load_scenario
import pytest

STEPS = 5
DT_NS = 1_000_000


def _feed(monitor, *, skip_khat: int | None = None) -> None:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from adaptive_friction_ros.nodes import common

    def put(key: str, seq: int, msg) -> None:
        monitor.data[key].append(serialize_message(msg))
        monitor.seq[key].append(seq)

    for k in range(STEPS + 1):
        seq, stamp = k + 1, common.ns_to_stamp(k * DT_NS)
        state = JointState(name=['joint1'], position=[0.1 * k], velocity=[1.0 + k],
                           effort=[10.0 * k])
        state.header.stamp = stamp
        put('state', seq, state)
        put('truth', seq, common.array_msg([50.0]))
        ref = JointTrajectory(joint_names=['joint1'], points=[JointTrajectoryPoint(
            positions=[1.0], velocities=[0.0], accelerations=[0.0])])
        ref.header.stamp = stamp
        put('ref', seq, ref)
        if k != skip_khat:
            put('khat', seq, common.array_msg([float(k)]))
        put('cmd', seq, common.array_msg([-1.0 - k]))


@pytest.fixture
def make_monitor(domain_id, monkeypatch):
    """Return a factory of Monitors on the test's domain id (closed at teardown)."""
    pytest.importorskip('rclpy')
    from adaptive_friction_ros.nodes.monitor import Monitor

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
    trace = monitor.trace()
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
        monitor.trace()


@pytest.mark.ros
def test_realtime_missing_message_drops_its_row_only(make_monitor):
    monitor = make_monitor('realtime')
    _feed(monitor, skip_khat=2)
    trace = monitor.trace()
    kept = [k for k in range(STEPS) if k != 2]
    assert list(trace.khat[:, 0]) == [float(k) for k in kept]
    # realtime command = the effort applied over the step (reported with the next state)
    assert list(trace.u[:, 0]) == [10.0 * (k + 1) for k in kept]
    assert trace.meta['incomplete_rows_dropped'] == 1
