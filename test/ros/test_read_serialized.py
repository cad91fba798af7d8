"""
read_serialized on rclpy's own serializer: the nodes' raw inputs read as rclpy reads them.

Each message is serialized by rclpy (what a publisher on the graph sends) and read back
both by rclpy's deserialiser and by :func:`read_serialized`; every field the nodes use must
agree, and the input checks (JointOrder, read_array) must give the same result or the same
rejection on either.  Types without a CDR reader go through rclpy; bytes that deserialise
as neither are rejected as ``malformed``.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.ros.messages import (CDR_READERS, InputRejected, JointOrder,
                                                read_array, read_serialized, REASONS,
                                                SerializedReader)
from hypothesis import given, settings, strategies as st
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
float_lists = st.lists(floats, max_size=4)
joint_names = st.lists(st.sampled_from(['joint1', 'joint2', 'wrist', 'j\u00e9']), max_size=4)


def outcome(check, *args, **kwargs):
    """Return what an input check gives: its value, or the reason it rejects."""
    try:
        value = check(*args, **kwargs)
    except InputRejected as exc:
        return ('rejected', exc.reason)
    return repr(value)       # repr: NaN compares equal to NaN


@settings(max_examples=120, deadline=None)
@given(names=joint_names, pos=float_lists, vel=float_lists, eff=float_lists,
       frame=st.text(max_size=6), sec=st.integers(0, 2**31 - 1),
       nanosec=st.integers(0, 999_999_999))
def test_joint_state_reads_as_rclpy(names, pos, vel, eff, frame, sec, nanosec):
    msg = JointState(name=names, position=pos, velocity=vel, effort=eff)
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    data = serialize_message(msg)
    fast, slow = read_serialized(data, JointState), deserialize_message(data, JointState)
    assert type(fast) is not JointState           # the CDR view, not rclpy's message
    assert (fast.header.stamp.sec, fast.header.stamp.nanosec) == (sec, nanosec)
    order = JointOrder(['joint2', 'joint1'])
    assert outcome(order.joint_state, fast, need_effort=True) == \
        outcome(order.joint_state, slow, need_effort=True)


@settings(max_examples=80, deadline=None)
@given(names=joint_names, points=st.lists(st.tuples(float_lists, float_lists, float_lists),
                                          max_size=2))
def test_joint_trajectory_reads_as_rclpy(names, points):
    msg = JointTrajectory(joint_names=names, points=[
        JointTrajectoryPoint(positions=p, velocities=v, accelerations=a) for p, v, a in points])
    data = serialize_message(msg)
    fast = read_serialized(data, JointTrajectory)
    slow = deserialize_message(data, JointTrajectory)
    order = JointOrder(['joint1'])
    assert outcome(order.trajectory_point, fast) == outcome(order.trajectory_point, slow)


@settings(max_examples=80, deadline=None)
@given(values=float_lists,
       dims=st.lists(st.tuples(st.sampled_from(['', 'joints', 'rows']), st.integers(0, 5)),
                     max_size=2))
def test_float64_multi_array_reads_as_rclpy(values, dims):
    msg = Float64MultiArray(data=values)
    msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=size)
                      for label, size in dims]
    data = serialize_message(msg)
    fast = read_serialized(data, Float64MultiArray)
    slow = deserialize_message(data, Float64MultiArray)
    for n in (1, 2, 3):
        assert outcome(read_array, fast, n) == outcome(read_array, slow, n)


@settings(max_examples=60, deadline=None)
@given(names=joint_names, frame=st.text(max_size=6),
       rows=st.lists(st.tuples(st.integers(0, 2**31 - 1), float_lists, float_lists,
                               float_lists), min_size=1, max_size=5))
def test_a_subscriptions_reader_checks_a_stream_as_rclpy_does(names, frame, rows):
    """A SerializedReader (its layout kept) gives each input check rclpy's outcome."""
    n = len(names)
    reads = {JointState: SerializedReader(JointState),
             JointTrajectory: SerializedReader(JointTrajectory),
             Float64MultiArray: SerializedReader(Float64MultiArray)}
    order = JointOrder(['joint2', 'joint1'])
    for sec, pos, vel, eff in rows:
        pos = (pos + [0.25] * n)[:n]                # a stream of one layout, mostly
        state = JointState(name=names, position=pos, velocity=pos, effort=eff)
        state.header.frame_id, state.header.stamp.sec = frame, sec
        ref = JointTrajectory(joint_names=names, points=[
            JointTrajectoryPoint(positions=pos, velocities=vel, accelerations=eff)])
        khat = Float64MultiArray(data=pos)
        for msg, check in ((state, lambda m: order.joint_state(m, need_effort=True)),
                           (ref, order.trajectory_point), (khat, lambda m: read_array(m, 2))):
            data = serialize_message(msg)
            fast = reads[type(msg)](data)
            assert type(fast) is not type(msg)
            assert outcome(check, fast) == outcome(check, deserialize_message(data, type(msg)))
    assert reads[Float64MultiArray].layout.hits == len(rows) - 1    # n values every time


def test_a_type_without_a_reader_goes_through_rclpy():
    from std_msgs.msg import String
    assert String not in CDR_READERS
    got = read_serialized(serialize_message(String(data='hello')), String)
    assert isinstance(got, String) and got.data == 'hello'


@settings(max_examples=50, deadline=None)
@given(sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 2**32 - 1))
def test_clock_reads_as_rclpy(sec, nanosec):
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    got = read_serialized(serialize_message(msg), Clock)
    assert not isinstance(got, Clock)                  # the CDR reader's view
    assert (got.clock.sec, got.clock.nanosec) == (sec, nanosec)


@pytest.mark.parametrize('msg_type', sorted(CDR_READERS, key=lambda t: t.__name__))
@pytest.mark.parametrize('data', [b'', b'\x00\x01\x00\x00' + b'\xff' * 7,
                                  b'\x07\x07\x00\x00' + bytes(40)])
def test_bytes_neither_reads_are_malformed(msg_type, data):
    assert 'malformed' in REASONS
    with pytest.raises(InputRejected) as info:
        read_serialized(data, msg_type)
    assert info.value.reason == 'malformed'


def test_the_view_keeps_nan_and_infinity_for_the_checks_to_reject():
    msg = Float64MultiArray(data=[math.nan, math.inf])
    view = read_serialized(serialize_message(msg), Float64MultiArray)
    assert math.isnan(view.data[0]) and view.data[1] == math.inf
    with pytest.raises(InputRejected, match='non_finite'):
        read_array(view, 2)


@settings(max_examples=60, deadline=None)
@given(names=joint_names, stamp=st.integers(0, 2**40), data=st.data())
def test_rclpy_reads_what_the_writers_write(names, stamp, data):
    from adaptive_friction_ros.core.cdr_writer import (Float64MultiArrayWriter,
                                                       JointStateWriter, JointTrajectoryWriter)
    n = len(names)
    rows = [data.draw(st.lists(floats, min_size=n, max_size=n)) for _ in range(3)]
    sec, nanosec = divmod(stamp, 1_000_000_000)
    js = deserialize_message(JointStateWriter(names).pack(stamp, *rows), JointState)
    assert list(js.name) == names and (js.header.stamp.sec, js.header.stamp.nanosec) == (
        sec, nanosec) and js.header.frame_id == ''
    assert repr(list(js.position)) == repr(rows[0]) and repr(list(js.effort)) == repr(rows[2])
    tr = deserialize_message(JointTrajectoryWriter(names).pack(stamp, *rows), JointTrajectory)
    assert list(tr.joint_names) == names and len(tr.points) == 1
    point = tr.points[0]
    assert repr(list(point.velocities)) == repr(rows[1]) and list(point.effort) == []
    assert repr(list(point.accelerations)) == repr(rows[2])
    fa = deserialize_message(Float64MultiArrayWriter(n).pack(rows[0]), Float64MultiArray)
    assert [(d.label, d.size, d.stride) for d in fa.layout.dim] == [('joints', n, n)]
    assert repr(list(fa.data)) == repr(rows[0])
