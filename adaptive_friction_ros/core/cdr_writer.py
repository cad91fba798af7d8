"""
The loop's output messages serialized straight to CDR bytes, from a template.

Publishing an rclpy message converts it field by field first (the C conversion reads every
Python attribute of the message, its Header and each trajectory point): a JointTrajectory
publish took 52-66 us here against 19-30 us for the same bytes.  The nodes publish
messages whose layout is fixed once their joints are (the names, the array lengths, an
empty frame id), so each writer lays its message out once and packs only the stamp and the
values into that template per publish.  Little-endian plain CDR, what Fast DDS writes on
x86 and what :mod:`.cdr` reads (the layout rules are in its docstring); padding is zero.
"""

from __future__ import annotations

import struct
from typing import Sequence

__all__ = ['ClockWriter', 'JointStateWriter', 'JointTrajectoryWriter', 'Float64MultiArrayWriter',
           'diagnostic_array']

_TIME = struct.Struct('<iI')
_UINT32 = struct.Struct('<I')
_PADDING = (b'', b'\x00', b'\x00\x00', b'\x00\x00\x00')


class _Layout:
    """A payload being laid out: the encapsulation header, then fields with alignment."""

    def __init__(self) -> None:
        self.buf = bytearray(b'\x00\x01\x00\x00')

    def align(self, size: int) -> None:
        self.buf += bytes(-(len(self.buf) - 4) % size)

    def uint32(self, value: int) -> None:
        self.align(4)
        self.buf += struct.pack('<I', value)

    def string(self, text: str) -> None:
        data = text.encode('utf-8')
        self.uint32(len(data) + 1)
        self.buf += data + b'\x00'

    def strings(self, texts: Sequence[str]) -> None:
        self.uint32(len(texts))
        for text in texts:
            self.string(text)

    def stamp(self) -> int:
        """Reserve a Time (or a Duration); return its offset."""
        self.align(4)
        at = len(self.buf)
        self.buf += bytes(8)
        return at

    def doubles(self, n: int) -> int:
        """Reserve a float64 sequence of ``n``; return the offset of its first value."""
        self.uint32(n)
        if n:
            self.align(8)
        at = len(self.buf)
        self.buf += bytes(8 * n)
        return at

    def header(self) -> int:
        """Lay out a Header with an empty frame id; return the stamp's offset."""
        at = self.stamp()
        self.string('')
        return at


class _Writer:
    """A template and where its stamp and its float64 arrays of ``n`` go."""

    def __init__(self, layout: _Layout, stamp_at: int | None, arrays: Sequence[int],
                 n: int) -> None:
        self.template = layout.buf
        self.stamp_at = stamp_at
        self.arrays = tuple(arrays)
        self.values = struct.Struct(f'<{n}d')

    def _pack(self, stamp_ns: int | None, *arrays: Sequence[float]) -> bytes:
        buf = self.template
        if self.stamp_at is not None:
            _TIME.pack_into(buf, self.stamp_at, *divmod(stamp_ns, 1_000_000_000))
        for at, values in zip(self.arrays, arrays):
            self.values.pack_into(buf, at, *values)
        return bytes(buf)


class ClockWriter(_Writer):
    """rosgraph_msgs/Clock: ``pack(stamp_ns)``."""

    def __init__(self) -> None:
        layout = _Layout()
        super().__init__(layout, layout.stamp(), [], 0)

    def pack(self, stamp_ns: int) -> bytes:
        """Return the serialized message of time ``stamp_ns`` (ns)."""
        return self._pack(stamp_ns)


class JointStateWriter(_Writer):
    """sensor_msgs/JointState of ``names``: ``pack(stamp_ns, position, velocity, effort)``."""

    def __init__(self, names: Sequence[str]) -> None:
        layout = _Layout()
        stamp_at = layout.header()
        layout.strings(names)
        n = len(names)
        super().__init__(layout, stamp_at, [layout.doubles(n) for _ in range(3)], n)

    def pack(self, stamp_ns: int, position: Sequence[float], velocity: Sequence[float],
             effort: Sequence[float]) -> bytes:
        """Return the serialized message (each array has one value per name)."""
        return self._pack(stamp_ns, position, velocity, effort)


class JointTrajectoryWriter(_Writer):
    """
    trajectory_msgs/JointTrajectory of ``names`` with one point.

    ``pack(stamp_ns, positions, velocities, accelerations)``; the point has no efforts and
    ``time_from_start`` 0, as the reference node publishes it.
    """

    def __init__(self, names: Sequence[str]) -> None:
        layout = _Layout()
        stamp_at = layout.header()
        layout.strings(names)
        layout.uint32(1)                       # one point
        n = len(names)
        arrays = [layout.doubles(n) for _ in range(3)]
        layout.doubles(0)                      # effort
        layout.stamp()                         # time_from_start
        super().__init__(layout, stamp_at, arrays, n)

    def pack(self, stamp_ns: int, positions: Sequence[float], velocities: Sequence[float],
             accelerations: Sequence[float]) -> bytes:
        """Return the serialized message (each array has one value per name)."""
        return self._pack(stamp_ns, positions, velocities, accelerations)


class Float64MultiArrayWriter(_Writer):
    """std_msgs/Float64MultiArray of ``n`` values, one dimension ``label`` of size ``n``."""

    def __init__(self, n: int, label: str = 'joints') -> None:
        layout = _Layout()
        layout.uint32(1)                       # one dimension
        layout.string(label)
        layout.uint32(n)                       # size
        layout.uint32(n)                       # stride
        layout.uint32(0)                       # data_offset
        super().__init__(layout, None, [layout.doubles(n)], n)

    def pack(self, values: Sequence[float]) -> bytes:
        """Return the serialized message (``n`` values)."""
        return self._pack(None, values)


def _put_string(buf: bytearray, text: str) -> None:
    """Append a CDR string (uint32 length with the NUL, the UTF-8 bytes, the NUL)."""
    data = text.encode('utf-8')
    buf += _PADDING[-(len(buf) - 4) % 4]
    buf += _UINT32.pack(len(data) + 1)
    buf += data
    buf += b'\x00'


def diagnostic_array(stamp_ns: int, statuses: Sequence[tuple]) -> bytes:
    """
    Return a serialized diagnostic_msgs/DiagnosticArray (header frame id empty).

    ``statuses``: per DiagnosticStatus ``(level, name, message, hardware_id, values)``,
    ``level`` one byte (``DiagnosticStatus.OK`` ...) or an int 0-255, ``values`` a sequence
    of ``(key, value)`` strings.  Its strings change from report to report, so there is no
    template: the message is laid out whole, which is still a fraction of what building the
    rclpy message objects and converting them costs (a 1 Hz report must not stall a 1 kHz
    cycle: 0.4-0.9 ms before, bench/README.md).
    """
    buf = bytearray(b'\x00\x01\x00\x00')
    buf += _TIME.pack(*divmod(stamp_ns, 1_000_000_000))
    _put_string(buf, '')
    buf += _PADDING[-(len(buf) - 4) % 4]
    buf += _UINT32.pack(len(statuses))
    for level, name, message, hardware_id, values in statuses:
        buf += level if isinstance(level, bytes) else bytes((level,))
        _put_string(buf, name)
        _put_string(buf, message)
        _put_string(buf, hardware_id)
        buf += _PADDING[-(len(buf) - 4) % 4]
        buf += _UINT32.pack(len(values))
        for key, value in values:
            _put_string(buf, key)
            _put_string(buf, value)
    return bytes(buf)
