"""
The loop's input messages read straight from their serialized (CDR) bytes.

rclpy hands a subscription its message deserialised into Python objects: the C conversion
builds the message, its Header and its Time through their generated ``__init__`` and
property setters, about 40 us a delivery on the 2-core machine of bench/README.md, where
publishing the message costs 7 us.  The nodes read a few fields of three types, so they
subscribe raw and read those fields here, in about 5 us: :func:`read_joint_state`,
:func:`read_joint_trajectory` and :func:`read_float64_multi_array` return light views with
the attribute names of the rclpy messages (``msg.header.stamp.sec``, ``msg.name``,
``msg.points[0].positions``, ``msg.layout.dim``, ``msg.data``), so the same input checks
run on either.  :func:`read_clock` reads lockstep's ``/clock`` (``msg.clock``), which
every sim-time node takes once a step.

The format is plain CDR (XCDR1), what every ROS 2 middleware writes: a 4-byte
encapsulation header (``00 01`` little-endian, ``00 00`` big-endian, then two option
bytes), then the fields in order; each primitive is aligned to its own size counted from
the end of the header; a string is a uint32 length (counting its NUL), the UTF-8 bytes and
the NUL; a sequence is a uint32 count, then its elements.  Anything else (another
encapsulation, a payload cut short, a string without its NUL) raises :class:`CdrError`,
and the caller falls back to the generic deserialiser.  A count larger than the payload
needs no check of its own: reading stops at the first element past its end.  Given a
``fields`` list, a reader appends the offsets of the values it read (the stamps and float64
sequences) and of the alignment padding it skipped, from which
:class:`~.cdr_layout.LayoutReader` reads the next message laid out the same way in one
call.  No rclpy.
"""

from __future__ import annotations

import struct

__all__ = ['CdrError', 'read_clock', 'read_joint_state', 'read_joint_trajectory',
           'read_float64_multi_array', 'ClockView', 'Stamp', 'Header', 'JointStateView',
           'TrajectoryPointView', 'JointTrajectoryView', 'DimensionView', 'LayoutView',
           'Float64MultiArrayView']

#: Encapsulation identifier -> struct byte order (plain CDR only).
_ORDERS = {b'\x00\x01': '<', b'\x00\x00': '>'}
#: Per byte order: uint32, (int32, uint32) of a Time, two uint32.
_STRUCTS = {order: (struct.Struct(order + 'I'), struct.Struct(order + 'iI'),
                    struct.Struct(order + 'II'))
            for order in _ORDERS.values()}


#: What a reader met beside the fixed bytes, in its order: (offset, struct code, items): a
#: float64 sequence ``(offset, 'd', n)``, a Time ``(offset, 'iI', 2)``, alignment padding
#: ``(offset, 'x', bytes)`` (whatever a writer left there: :mod:`.cdr_layout`).
Fields = list[tuple[int, str, int]]


class CdrError(ValueError):
    """Bytes that are not plain CDR of the expected message type."""


class Stamp:
    """builtin_interfaces/Time: ``sec`` (int32), ``nanosec`` (uint32)."""

    __slots__ = ('sec', 'nanosec')

    def __init__(self, sec: int, nanosec: int) -> None:
        self.sec, self.nanosec = sec, nanosec


class Header:
    """std_msgs/Header: ``stamp`` and ``frame_id``."""

    __slots__ = ('stamp', 'frame_id')

    def __init__(self, stamp: Stamp, frame_id: str) -> None:
        self.stamp, self.frame_id = stamp, frame_id


class ClockView:
    """rosgraph_msgs/Clock: ``clock`` (a Stamp)."""

    __slots__ = ('clock',)


class JointStateView:
    """sensor_msgs/JointState: ``header``, ``name`` and three tuples of floats."""

    __slots__ = ('header', 'name', 'position', 'velocity', 'effort')


class TrajectoryPointView:
    """trajectory_msgs/JointTrajectoryPoint (``time_from_start`` as a Stamp)."""

    __slots__ = ('positions', 'velocities', 'accelerations', 'effort', 'time_from_start')


class JointTrajectoryView:
    """trajectory_msgs/JointTrajectory: ``header``, ``joint_names``, ``points``."""

    __slots__ = ('header', 'joint_names', 'points')


class DimensionView:
    """std_msgs/MultiArrayDimension: ``label``, ``size``, ``stride``."""

    __slots__ = ('label', 'size', 'stride')


class LayoutView:
    """std_msgs/MultiArrayLayout: ``dim`` and ``data_offset``."""

    __slots__ = ('dim', 'data_offset')


class Float64MultiArrayView:
    """std_msgs/Float64MultiArray: ``layout`` and ``data`` (a tuple of floats)."""

    __slots__ = ('layout', 'data')


def _begin(data: bytes) -> tuple[str, struct.Struct, struct.Struct, struct.Struct]:
    """Return the byte order and the (uint32, Time, uint32 pair) structs of a payload."""
    order = _ORDERS.get(bytes(data[:2]))
    if order is None:
        raise CdrError(f'not plain CDR (encapsulation {bytes(data[:4]).hex() or "none"})')
    return (order, *_STRUCTS[order])


def _align(pos: int, size: int, fields: Fields | None) -> int:
    """Return ``pos`` aligned to ``size`` (4 or 8) from the header's end; record the pad."""
    new = 4 + ((pos - 4 + size - 1) & -size)
    if fields is not None and new > pos:
        fields.append((pos, 'x', new - pos))
    return new


def _string(data: bytes, pos: int, u32: struct.Struct) -> tuple[str, int]:
    """Return (the string at ``pos``, the position after it); ``pos`` is 4-aligned."""
    (length,) = u32.unpack_from(data, pos)
    pos += 4
    end = pos + length
    if length == 0 or end > len(data) or data[end - 1] != 0:
        raise CdrError(f'string of length {length} at {pos} is cut short or has no NUL')
    try:
        return bytes(data[pos:end - 1]).decode('utf-8'), end
    except UnicodeDecodeError as exc:
        raise CdrError(f'string at {pos} is not UTF-8 ({exc.reason})') from None


def _strings(data: bytes, pos: int, u32: struct.Struct,
             fields: Fields | None) -> tuple[list[str], int]:
    """Return (the string sequence at ``pos``, the position after it)."""
    pos = _align(pos, 4, fields)
    (n,) = u32.unpack_from(data, pos)
    pos += 4
    out = []
    for _ in range(n):
        text, pos = _string(data, _align(pos, 4, fields), u32)
        out.append(text)
    return out, pos


def _doubles(data: bytes, pos: int, order: str, u32: struct.Struct,
             fields: Fields | None) -> tuple[tuple[float, ...], int]:
    """Return (the float64 sequence at ``pos``, the position after it); record its field."""
    pos = _align(pos, 4, fields)
    (n,) = u32.unpack_from(data, pos)
    pos += 4
    if n:
        pos = _align(pos, 8, fields)
    end = pos + 8 * n
    if end > len(data):
        raise CdrError(f'{n} doubles at {pos} overrun the payload of {len(data)} bytes')
    if fields is not None:
        fields.append((pos, 'd', n))
    return (struct.unpack_from(f'{order}{n}d', data, pos) if n else ()), end


def _header(data: bytes, time: struct.Struct, u32: struct.Struct,
            fields: Fields | None) -> tuple[Header, int]:
    """Return (the Header that opens a payload, the position after it); record its stamp."""
    sec, nanosec = time.unpack_from(data, 4)
    if fields is not None:
        fields.append((4, 'iI', 2))
    frame_id, pos = _string(data, 12, u32)
    return Header(Stamp(sec, nanosec), frame_id), pos


def read_clock(data: bytes) -> ClockView:
    """Return a rosgraph_msgs/Clock read from its CDR bytes (raise CdrError)."""
    _, _, time, _ = _begin(data)
    try:
        sec, nanosec = time.unpack_from(data, 4)
    except struct.error as exc:
        raise CdrError(f'payload of {len(data)} bytes cut short ({exc})') from None
    msg = ClockView()
    msg.clock = Stamp(sec, nanosec)
    return msg


def read_joint_state(data: bytes, fields: Fields | None = None) -> JointStateView:
    """Return a sensor_msgs/JointState read from its CDR bytes (raise CdrError)."""
    order, u32, time, _ = _begin(data)
    try:
        msg = JointStateView()
        msg.header, pos = _header(data, time, u32, fields)
        msg.name, pos = _strings(data, pos, u32, fields)
        msg.position, pos = _doubles(data, pos, order, u32, fields)
        msg.velocity, pos = _doubles(data, pos, order, u32, fields)
        msg.effort, pos = _doubles(data, pos, order, u32, fields)
    except struct.error as exc:
        raise CdrError(f'payload of {len(data)} bytes cut short ({exc})') from None
    return msg


def read_joint_trajectory(data: bytes, fields: Fields | None = None) -> JointTrajectoryView:
    """Return a trajectory_msgs/JointTrajectory read from its CDR bytes (raise CdrError)."""
    order, u32, time, _ = _begin(data)
    try:
        msg = JointTrajectoryView()
        msg.header, pos = _header(data, time, u32, fields)
        msg.joint_names, pos = _strings(data, pos, u32, fields)
        pos = _align(pos, 4, fields)
        (n,) = u32.unpack_from(data, pos)
        pos += 4
        points = []
        for _ in range(n):
            point = TrajectoryPointView()
            point.positions, pos = _doubles(data, pos, order, u32, fields)
            point.velocities, pos = _doubles(data, pos, order, u32, fields)
            point.accelerations, pos = _doubles(data, pos, order, u32, fields)
            point.effort, pos = _doubles(data, pos, order, u32, fields)
            pos = _align(pos, 4, fields)
            point.time_from_start = Stamp(*time.unpack_from(data, pos))
            if fields is not None:
                fields.append((pos, 'iI', 2))
            pos += 8
            points.append(point)
        msg.points = points
    except struct.error as exc:
        raise CdrError(f'payload of {len(data)} bytes cut short ({exc})') from None
    return msg


def read_float64_multi_array(data: bytes,
                             fields: Fields | None = None) -> Float64MultiArrayView:
    """Return a std_msgs/Float64MultiArray read from its CDR bytes (raise CdrError)."""
    order, u32, _, pair = _begin(data)
    try:
        (n,) = u32.unpack_from(data, 4)
        pos = 8
        dims = []
        for _ in range(n):
            dim = DimensionView()
            dim.label, pos = _string(data, _align(pos, 4, fields), u32)
            pos = _align(pos, 4, fields)
            dim.size, dim.stride = pair.unpack_from(data, pos)
            dims.append(dim)
            pos += 8
        layout = LayoutView()
        layout.dim = dims
        (layout.data_offset,) = u32.unpack_from(data, pos)
        msg = Float64MultiArrayView()
        msg.layout = layout
        msg.data, _ = _doubles(data, pos + 4, order, u32, fields)
    except struct.error as exc:
        raise CdrError(f'payload of {len(data)} bytes cut short ({exc})') from None
    return msg
