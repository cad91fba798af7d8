"""
adaptive_friction_ros/core/cdr_layout.py: a stream read through its kept layout.

Every message of a random stream (rosbags' serializer, both byte orders) is read by one
LayoutReader and by the full reader; the views must be equal field by field, NaN and all.
The streams mix messages that keep the last layout (new stamps and values only: read
through the layout, counted as hits) with messages that change it in ways a payload of the
same size can hide: another joint name of the same length, counts moved between sequences,
other padding bytes.  Those must be read in full (no hit), and a malformed payload after a
kept layout must raise as the full reader does.
"""

from __future__ import annotations

import struct

from adaptive_friction_ros.core import cdr
from adaptive_friction_ros.core.cdr_layout import LayoutReader
from hypothesis import given, settings, strategies as st
import pytest
from test_cdr import arr, floats, header, names, same, T, TS

JS, JT, FA = ('sensor_msgs/msg/JointState', 'trajectory_msgs/msg/JointTrajectory',
              'std_msgs/msg/Float64MultiArray')


def _js(sec, joints, pos, vel, eff, frame='base', little=True) -> bytes:
    msg = T[JS](header=header(sec, 7, frame), name=joints, position=arr(pos),
                velocity=arr(vel), effort=arr(eff))
    return bytes(TS.serialize_cdr(msg, JS, little_endian=little))


def _same_joint_state(a, b) -> bool:
    return ((a.header.stamp.sec, a.header.stamp.nanosec, a.header.frame_id, a.name)
            == (b.header.stamp.sec, b.header.stamp.nanosec, b.header.frame_id, b.name)
            and same(a.position, b.position) and same(a.velocity, b.velocity)
            and same(a.effort, b.effort))


values = st.lists(floats, min_size=0, max_size=3)


@settings(max_examples=120, deadline=None)
@given(joints=st.lists(names, max_size=3), frame=names, little=st.booleans(),
       stream=st.lists(st.tuples(st.integers(0, 2**31 - 1), values, values, values,
                                 st.booleans()), min_size=1, max_size=6))
def test_a_joint_state_stream_reads_as_the_full_reader_reads_it(joints, frame, little,
                                                                stream):
    reader = LayoutReader(cdr.read_joint_state)
    n = len(joints)
    expected_hits, last = 0, None
    for sec, pos, vel, eff, keep in stream:
        if keep:                     # the layout of the last message, new values
            pos, vel, eff = [(v + [0.5] * n)[:n] for v in (pos, vel, eff)]
        data = _js(sec, joints, pos, vel, eff, frame, little)
        got, full = reader(data), cdr.read_joint_state(data)
        assert _same_joint_state(got, full)
        shape = (len(pos), len(vel), len(eff))
        expected_hits += last == shape
        last = shape
    assert reader.hits == expected_hits


def test_a_name_of_the_same_length_is_not_read_through_the_layout():
    reader = LayoutReader(cdr.read_joint_state)
    first = _js(1, ['joint1'], [0.1], [0.2], [0.3])
    other = _js(2, ['joint2'], [0.1], [0.2], [0.3])
    assert len(first) == len(other)
    assert reader(first).name == ['joint1']
    assert reader(other).name == ['joint2'] and reader.hits == 0
    assert reader(_js(3, ['joint2'], [9.0], [8.0], [7.0])).position == (9.0,)
    assert reader.hits == 1


def test_counts_moved_between_sequences_are_not_read_through_the_layout():
    reader = LayoutReader(cdr.read_joint_state)
    a = _js(1, ['a', 'b'], [1.0, 2.0], [3.0], [])
    b = _js(1, ['a', 'b'], [1.0], [2.0, 3.0], [])
    assert len(a) == len(b)
    reader(a)
    got = reader(b)
    assert (got.position, got.velocity, reader.hits) == ((1.0,), (2.0, 3.0), 0)


def test_padding_bytes_are_skipped_whatever_a_writer_left_there():
    """The serializer of rclpy leaves its buffer's old bytes in the padding (seen: 0x79)."""
    reader = LayoutReader(cdr.read_joint_state)
    data = bytearray(_js(1, ['ab'], [1.0], [2.0], [3.0]))
    reader(bytes(data))
    # 'ab' + NUL at 32..34 (its length at 28): byte 35 pads the position count to 36, and
    # 40..43 the positions to 44 (8-aligned from the header's end)
    assert data[32:35] == b'ab\x00' and data[35] == 0 and data[40:44] == bytes(4)
    data[35], data[40:44] = 0x55, b'\x79\x01\x02\x03'
    data[44:52] = struct.pack('<d', 7.5)                                  # a new position
    got = reader(bytes(data))
    assert (got.name, got.position, got.velocity, reader.hits) == (['ab'], (7.5,), (2.0,), 1)
    assert cdr.read_joint_state(bytes(data)).position == (7.5,)


def test_a_malformed_payload_after_a_kept_layout_raises_as_the_full_reader():
    reader = LayoutReader(cdr.read_joint_state)
    good = _js(1, ['joint1'], [0.1], [0.2], [0.3])
    reader(good)
    bad = bytearray(good)
    assert bad[32:39] == b'joint1\x00'   # the name (its length at 28) and its NUL
    bad[38] = ord('x')                   # no NUL: the same size, not the same layout
    with pytest.raises(cdr.CdrError, match='NUL'):
        reader(bytes(bad))
    with pytest.raises(cdr.CdrError):
        reader(good[:-3])
    with pytest.raises(cdr.CdrError, match='not plain CDR'):
        reader(b'\x00\x03' + good[2:])
    assert reader(good).name == ['joint1'] and reader.hits == 1


def _jt(points, joints=('j1', 'j2'), little=True) -> bytes:
    pts = [T['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=arr(p), velocities=arr(v), accelerations=arr(a), effort=arr([]),
        time_from_start=T['builtin_interfaces/msg/Duration'](sec=s, nanosec=9))
        for p, v, a, s in points]
    msg = T[JT](header=header(5, 6, 'map'), joint_names=list(joints), points=pts)
    return bytes(TS.serialize_cdr(msg, JT, little_endian=little))


@pytest.mark.parametrize('little', [True, False])
def test_a_trajectory_stream_keeps_its_points_and_their_times(little):
    reader = LayoutReader(cdr.read_joint_trajectory)
    for k in range(4):
        points = [([k, 2.0 * k], [0.5, -0.5], [], k), ([1.0, 1.0], [], [k, k], 2 * k)]
        got = reader(_jt(points, little=little))
        assert got.joint_names == ['j1', 'j2'] and got.header.frame_id == 'map'
        assert (got.header.stamp.sec, got.header.stamp.nanosec) == (5, 6)
        assert [(p.positions, p.velocities, p.accelerations, p.effort,
                 p.time_from_start.sec, p.time_from_start.nanosec) for p in got.points] == [
            ((k, 2.0 * k), (0.5, -0.5), (), (), k, 9), ((1.0, 1.0), (), (k, k), (), 2 * k, 9)]
    assert reader.hits == 3
    got = reader(_jt([([1.0, 2.0], [], [], 0)]))          # one point: another layout
    assert len(got.points) == 1 and reader.hits == 3


def test_a_multi_array_stream_keeps_its_layout_and_reads_new_data():
    reader = LayoutReader(cdr.read_float64_multi_array)
    for k in range(3):
        layout = T['std_msgs/msg/MultiArrayLayout'](
            dim=[T['std_msgs/msg/MultiArrayDimension'](label='joints', size=2, stride=2)],
            data_offset=0)
        raw = bytes(TS.serialize_cdr(T[FA](layout=layout, data=arr([k, -k])), FA))
        got = reader(raw)
        assert [(d.label, d.size, d.stride) for d in got.layout.dim] == [('joints', 2, 2)]
        assert got.data == (k, -k) and got.layout.data_offset == 0
    assert reader.hits == 2


def test_only_the_loop_input_readers_are_served():
    with pytest.raises(KeyError):
        LayoutReader(cdr.read_clock)
