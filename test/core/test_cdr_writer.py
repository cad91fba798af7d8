"""
The CDR writers against an independent serializer: byte for byte what rosbags writes.

rosbags' Jazzy type store pads with zeros, as the templates do, so the serialized bytes of
the same message must be identical, for random names (UTF-8 of several lengths, which move
every later field across alignment boundaries), joint counts 0-4, stamps and values (NaN
and infinities included: the writers do not judge values, the ArrayWriter above them does).
A template packed twice gives the second message, not a mix.  rclpy's deserialiser reads
them in test/ros/test_read_serialized.py.
"""

from __future__ import annotations

from adaptive_friction_ros.bag.types import typestore
from adaptive_friction_ros.core import cdr
from adaptive_friction_ros.core.cdr_writer import (ClockWriter, diagnostic_array,
                                                   Float64MultiArrayWriter,
                                                   JointStateWriter, JointTrajectoryWriter)
from hypothesis import given, settings, strategies as st
import numpy as np

TS = typestore()
T = TS.types
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


def header(stamp_ns: int):
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
        sec=sec, nanosec=nanosec), frame_id='')


def rosbags(msg, name: str) -> bytes:
    return bytes(TS.serialize_cdr(msg, name))


def arr(values) -> np.ndarray:
    return np.array(values, dtype=np.float64)


joints_and_values = st.integers(0, 4).flatmap(lambda n: st.tuples(
    st.lists(st.text(max_size=7), min_size=n, max_size=n),
    st.lists(st.tuples(floats, floats, floats), min_size=n, max_size=n)))
stamps = st.integers(0, (2**31 - 1) * 1_000_000_000 + 999_999_999)


@settings(max_examples=120, deadline=None)
@given(jv=joints_and_values, stamp=stamps)
def test_joint_state_is_what_rosbags_writes(jv, stamp):
    names, rows = jv
    pos, vel, eff = ([r[i] for r in rows] for i in range(3))
    want = rosbags(T['sensor_msgs/msg/JointState'](
        header=header(stamp), name=names, position=arr(pos), velocity=arr(vel),
        effort=arr(eff)), 'sensor_msgs/msg/JointState')
    assert JointStateWriter(names).pack(stamp, pos, vel, eff) == want


@settings(max_examples=120, deadline=None)
@given(jv=joints_and_values, stamp=stamps)
def test_joint_trajectory_is_what_rosbags_writes(jv, stamp):
    names, rows = jv
    pos, vel, acc = ([r[i] for r in rows] for i in range(3))
    point = T['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=arr(pos), velocities=arr(vel), accelerations=arr(acc), effort=arr([]),
        time_from_start=T['builtin_interfaces/msg/Duration'](sec=0, nanosec=0))
    want = rosbags(T['trajectory_msgs/msg/JointTrajectory'](
        header=header(stamp), joint_names=names, points=[point]),
        'trajectory_msgs/msg/JointTrajectory')
    assert JointTrajectoryWriter(names).pack(stamp, pos, vel, acc) == want


@settings(max_examples=80, deadline=None)
@given(values=st.lists(floats, max_size=5), label=st.sampled_from(['joints', '', 'rows']))
def test_float64_multi_array_is_what_rosbags_writes(values, label):
    n = len(values)
    layout = T['std_msgs/msg/MultiArrayLayout'](
        dim=[T['std_msgs/msg/MultiArrayDimension'](label=label, size=n, stride=n)],
        data_offset=0)
    want = rosbags(T['std_msgs/msg/Float64MultiArray'](layout=layout, data=arr(values)),
                   'std_msgs/msg/Float64MultiArray')
    assert Float64MultiArrayWriter(n, label).pack(values) == want


@settings(max_examples=100, deadline=None)
@given(stamp=stamps)
def test_clock_is_what_rosbags_writes(stamp):
    sec, nanosec = divmod(stamp, 1_000_000_000)
    want = rosbags(T['rosgraph_msgs/msg/Clock'](clock=T['builtin_interfaces/msg/Time'](
        sec=sec, nanosec=nanosec)), 'rosgraph_msgs/msg/Clock')
    assert ClockWriter().pack(stamp) == want


def test_a_template_packed_again_holds_only_the_new_message():
    writer = JointStateWriter(['a', 'b'])
    writer.pack(5_000_000_123, [1.0, 2.0], [3.0, 4.0], [5.0, 6.0])
    view = cdr.read_joint_state(writer.pack(7_000_000_009, [-1.0, -2.0], [0.5, 0.25],
                                            [9.0, 8.0]))
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == (7, 9)
    assert view.name == ['a', 'b']
    assert view.position == (-1.0, -2.0) and view.velocity == (0.5, 0.25)
    assert view.effort == (9.0, 8.0)


def test_a_float64_multi_array_is_labelled_joints_by_default():
    # the contract's layout: one dimension "joints" of the joint count (docs/CONTRACTS.md)
    view = cdr.read_float64_multi_array(Float64MultiArrayWriter(2).pack([1.5, -2.0]))
    assert [(d.label, d.size, d.stride) for d in view.layout.dim] == [('joints', 2, 2)]
    assert view.layout.data_offset == 0 and view.data == (1.5, -2.0)


levels = st.sampled_from([b'\x00', b'\x01', b'\x02', b'\x03', 0, 2, 127])
key_values = st.lists(st.tuples(st.text(max_size=9), st.text(max_size=9)), max_size=6)
statuses = st.lists(st.tuples(levels, st.text(max_size=9), st.text(max_size=9),
                              st.text(max_size=9), key_values), max_size=3)


@settings(max_examples=150, deadline=None)
@given(stamp=stamps, statuses=statuses)
def test_diagnostic_array_is_what_rosbags_writes(stamp, statuses):
    status_type, key_value = T['diagnostic_msgs/msg/DiagnosticStatus'], T[
        'diagnostic_msgs/msg/KeyValue']
    want = rosbags(T['diagnostic_msgs/msg/DiagnosticArray'](header=header(stamp), status=[
        status_type(level=level[0] if isinstance(level, bytes) else level, name=name,
                    message=message, hardware_id=hardware_id,
                    values=[key_value(key=k, value=v) for k, v in values])
        for level, name, message, hardware_id, values in statuses]),
        'diagnostic_msgs/msg/DiagnosticArray')
    assert diagnostic_array(stamp, statuses) == want
