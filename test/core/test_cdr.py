"""
The CDR reader against an independent serializer (rosbags' Jazzy type store).

Random messages (joint counts, name and frame lengths that move every later field across
alignment boundaries, NaN and infinite values, empty sequences, several points and
dimensions) are serialized by rosbags in both byte orders and read back field by field;
every truncation of a payload, another encapsulation and a string without its NUL raise
CdrError.  rclpy's own serializer is checked in test/ros/test_cdr_rclpy.py.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.bag.types import typestore
from adaptive_friction_ros.core import cdr
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

TS = typestore()
T = TS.types

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
names = st.text(min_size=0, max_size=9)
float_lists = st.lists(floats, max_size=5)


def same(a, b) -> bool:
    """Return whether two float sequences are equal, NaN equal to NaN, bit for bit."""
    a, b = list(a), list(b)
    return len(a) == len(b) and all(
        (math.isnan(x) and math.isnan(y)) or x == y for x, y in zip(a, b))


def header(sec: int, nanosec: int, frame: str):
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
        sec=sec, nanosec=nanosec), frame_id=frame)


def arr(values) -> np.ndarray:
    return np.array(values, dtype=np.float64)


@settings(max_examples=150, deadline=None)
@given(sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 2**32 - 1), frame=names,
       joints=st.lists(names, max_size=4), pos=float_lists, vel=float_lists,
       eff=float_lists, little=st.booleans())
def test_joint_state_equals_rosbags(sec, nanosec, frame, joints, pos, vel, eff, little):
    msg = T['sensor_msgs/msg/JointState'](header=header(sec, nanosec, frame), name=joints,
                                          position=arr(pos), velocity=arr(vel),
                                          effort=arr(eff))
    data = bytes(TS.serialize_cdr(msg, 'sensor_msgs/msg/JointState', little_endian=little))
    view = cdr.read_joint_state(data)
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == (sec, nanosec)
    assert view.header.frame_id == frame
    assert view.name == joints
    assert same(view.position, pos) and same(view.velocity, vel) and same(view.effort, eff)


@settings(max_examples=100, deadline=None)
@given(frame=names, joints=st.lists(names, max_size=3),
       points=st.lists(st.tuples(float_lists, float_lists, float_lists, float_lists,
                                 st.integers(-2**31, 2**31 - 1), st.integers(0, 2**32 - 1)),
                       max_size=3),
       little=st.booleans())
def test_joint_trajectory_equals_rosbags(frame, joints, points, little):
    pts = [T['trajectory_msgs/msg/JointTrajectoryPoint'](
        positions=arr(p), velocities=arr(v), accelerations=arr(a), effort=arr(e),
        time_from_start=T['builtin_interfaces/msg/Duration'](sec=s, nanosec=ns))
        for p, v, a, e, s, ns in points]
    msg = T['trajectory_msgs/msg/JointTrajectory'](header=header(3, 4, frame),
                                                   joint_names=joints, points=pts)
    data = bytes(TS.serialize_cdr(msg, 'trajectory_msgs/msg/JointTrajectory',
                                  little_endian=little))
    view = cdr.read_joint_trajectory(data)
    assert view.header.frame_id == frame and view.joint_names == joints
    assert len(view.points) == len(points)
    for got, (p, v, a, e, s, ns) in zip(view.points, points):
        assert same(got.positions, p) and same(got.velocities, v)
        assert same(got.accelerations, a) and same(got.effort, e)
        assert (got.time_from_start.sec, got.time_from_start.nanosec) == (s, ns)


@settings(max_examples=100, deadline=None)
@given(dims=st.lists(st.tuples(names, st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1)),
                     max_size=3),
       offset=st.integers(0, 2**32 - 1), data=float_lists, little=st.booleans())
def test_float64_multi_array_equals_rosbags(dims, offset, data, little):
    layout = T['std_msgs/msg/MultiArrayLayout'](
        dim=[T['std_msgs/msg/MultiArrayDimension'](label=lbl, size=size, stride=stride)
             for lbl, size, stride in dims], data_offset=offset)
    msg = T['std_msgs/msg/Float64MultiArray'](layout=layout, data=arr(data))
    raw = bytes(TS.serialize_cdr(msg, 'std_msgs/msg/Float64MultiArray', little_endian=little))
    view = cdr.read_float64_multi_array(raw)
    assert [(d.label, d.size, d.stride) for d in view.layout.dim] == dims
    assert view.layout.data_offset == offset
    assert same(view.data, data)


@settings(max_examples=100, deadline=None)
@given(sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 2**32 - 1),
       little=st.booleans())
def test_clock_equals_rosbags(sec, nanosec, little):
    msg = T['rosgraph_msgs/msg/Clock'](clock=T['builtin_interfaces/msg/Time'](
        sec=sec, nanosec=nanosec))
    data = bytes(TS.serialize_cdr(msg, 'rosgraph_msgs/msg/Clock', little_endian=little))
    view = cdr.read_clock(data)
    assert (view.clock.sec, view.clock.nanosec) == (sec, nanosec)


def test_a_clock_cut_short_raises():
    data = bytes(TS.serialize_cdr(T['rosgraph_msgs/msg/Clock'](
        clock=T['builtin_interfaces/msg/Time'](sec=3, nanosec=4)), 'rosgraph_msgs/msg/Clock'))
    assert len(data) == 12
    for end in range(len(data)):
        with pytest.raises(cdr.CdrError, match='not plain CDR' if end < 2 else
                           f'payload of {end} bytes cut short'):
            cdr.read_clock(data[:end])
    with pytest.raises(cdr.CdrError, match='not plain CDR'):
        cdr.read_clock(b'\x00\x03' + data[2:])


def joint_state_bytes(*, little: bool = True) -> bytes:
    msg = T['sensor_msgs/msg/JointState'](header=header(1, 2, 'base'), name=['a', 'bc'],
                                          position=arr([1.0, 2.0]), velocity=arr([3.0, 4.0]),
                                          effort=arr([5.0, 6.0]))
    return bytes(TS.serialize_cdr(msg, 'sensor_msgs/msg/JointState', little_endian=little))


@pytest.mark.parametrize('little', [True, False])
def test_every_truncation_raises(little):
    data = joint_state_bytes(little=little)
    for end in range(len(data)):
        with pytest.raises(cdr.CdrError, match=r'\S'):     # a message that says what
            cdr.read_joint_state(data[:end])


def test_the_errors_say_what_is_wrong():
    data = joint_state_bytes()
    with pytest.raises(cdr.CdrError, match=r'encapsulation 00020000\)'):
        cdr.read_joint_state(b'\x00\x02' + data[2:])
    with pytest.raises(cdr.CdrError, match=r'encapsulation none'):
        cdr.read_joint_state(b'')
    with pytest.raises(cdr.CdrError, match=f'2 doubles at 100 overrun the payload of '
                       f'{len(data) - 9} bytes'):
        cdr.read_joint_state(data[:-9])                # inside the efforts (from 100)
    with pytest.raises(cdr.CdrError, match='payload of 14 bytes cut short'):
        cdr.read_joint_state(data[:14])                # inside the frame id's length
    layout = T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    empties = {'trajectory_msgs/msg/JointTrajectory': T['trajectory_msgs/msg/JointTrajectory'](
                   header=header(0, 0, ''), joint_names=[], points=[]),
               'std_msgs/msg/Float64MultiArray': T['std_msgs/msg/Float64MultiArray'](
                   layout=layout, data=arr([]))}
    for read, name in ((cdr.read_joint_trajectory, 'trajectory_msgs/msg/JointTrajectory'),
                       (cdr.read_float64_multi_array, 'std_msgs/msg/Float64MultiArray')):
        empty = bytes(TS.serialize_cdr(empties[name], name))
        with pytest.raises(cdr.CdrError, match=f'payload of {len(empty) - 1} bytes cut short'):
            read(empty[:-1])


def test_other_encapsulations_raise():
    data = joint_state_bytes()
    for kind in (b'\x00\x02', b'\x00\x03', b'\x00\x07', b'\x01\x00'):  # PL_CDR, XCDR2, ...
        with pytest.raises(cdr.CdrError, match='not plain CDR'):
            cdr.read_joint_state(kind + data[2:])


def test_a_string_without_its_nul_or_not_utf8_raises():
    data = bytearray(joint_state_bytes())
    frame_end = 16 + 5 - 1            # 'base' + NUL after the length at 12
    assert data[frame_end] == 0
    data[frame_end] = ord('x')
    with pytest.raises(cdr.CdrError, match='NUL'):
        cdr.read_joint_state(bytes(data))
    data[frame_end] = 0
    data[16] = 0xff                   # not UTF-8
    with pytest.raises(cdr.CdrError, match='UTF-8'):
        cdr.read_joint_state(bytes(data))


@pytest.mark.parametrize('at', [24, 44, 68, 92])    # names, positions, velocities, efforts
def test_a_count_the_payload_cannot_hold_raises(at):
    data = bytearray(joint_state_bytes())
    data[at:at + 4] = (2**31).to_bytes(4, 'little')
    with pytest.raises(cdr.CdrError):
        cdr.read_joint_state(bytes(data))
