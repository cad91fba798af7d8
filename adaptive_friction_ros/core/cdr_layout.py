"""
One topic's messages read in one call while they keep the layout of the last one read.

A stream of the loop's inputs changes only its values from one message to the next: the
stamp and the float64 sequences.  The frame id, the joint names, every count and every
padding byte stay as they were.  :class:`LayoutReader` reads a message in full (a
:mod:`.cdr` reader, with its checks) and keeps its layout: the payload size, one
``struct.Struct`` that unpacks the whole payload (the bytes between the values as byte
strings, the values as numbers, the alignment padding skipped: writers leave whatever was
in their buffer there), and those byte strings.  The next payload of that size whose byte
strings are equal is the same message but for its values (and padding), so the full
reader would find its fields at the same offsets and pass the same checks: its values are taken
from the one unpack, and the view is built from them (the joint names from the layout).
Any other payload is read in full and its layout kept instead.  About 2 us a message
instead of 4-8 (bench/README.md).  No rclpy.
"""

from __future__ import annotations

from operator import itemgetter
import struct
from typing import Any, Callable

from adaptive_friction_ros.core import cdr

__all__ = ['LayoutReader', 'BUILDERS']

Reader = Callable[..., Any]


class _Layout:
    """The layout of one payload: its size, its unpacking, its bytes between the values."""

    __slots__ = ('size', 'unpack', 'fixed_of', 'fixed', 'spans', 'template')

    def __init__(self, data: bytes, order: str, fields: cdr.Fields, template: Any) -> None:
        codes, fixed, spans, pos, items = [order], [], [], 0, 0
        for start, code, count in fields:
            if start > pos:                  # the bytes from the last field to this one
                codes.append(f'{start - pos}s')
                fixed.append(items)
                items += 1
            if code == 'x':                  # padding: skipped, whatever its bytes
                codes.append(f'{count}x')
                pos = start + count
                continue
            codes.append(code if code == 'iI' else f'{count}d')
            spans.append((items, items + count))
            items += count
            pos = start + 8 * count if code == 'd' else start + 8
        if len(data) > pos:                  # the payload's own padding to 4 bytes
            codes.append(f'{len(data) - pos}x')
        self.size = len(data)
        self.unpack = struct.Struct(''.join(codes)).unpack_from
        self.fixed_of = itemgetter(*fixed)
        self.fixed = self.fixed_of(self.unpack(data))
        self.spans = spans
        self.template = template


def _joint_state(layout: _Layout, values: tuple) -> cdr.JointStateView:
    t, (stamp, pos, vel, eff) = layout.template, layout.spans
    msg = cdr.JointStateView()
    msg.header = cdr.Header(cdr.Stamp(*values[stamp[0]:stamp[1]]), t.header.frame_id)
    msg.name = list(t.name)
    msg.position = values[pos[0]:pos[1]]
    msg.velocity = values[vel[0]:vel[1]]
    msg.effort = values[eff[0]:eff[1]]
    return msg


def _joint_trajectory(layout: _Layout, values: tuple) -> cdr.JointTrajectoryView:
    t, spans = layout.template, layout.spans
    msg = cdr.JointTrajectoryView()
    msg.header = cdr.Header(cdr.Stamp(*values[spans[0][0]:spans[0][1]]), t.header.frame_id)
    msg.joint_names = list(t.joint_names)
    points = []
    for k in range(1, len(spans), 5):
        (p0, p1), (v0, v1), (a0, a1), (e0, e1), (s0, s1) = spans[k:k + 5]
        point = cdr.TrajectoryPointView()
        point.positions, point.velocities = values[p0:p1], values[v0:v1]
        point.accelerations, point.effort = values[a0:a1], values[e0:e1]
        point.time_from_start = cdr.Stamp(*values[s0:s1])
        points.append(point)
    msg.points = points
    return msg


def _float64_multi_array(layout: _Layout, values: tuple) -> cdr.Float64MultiArrayView:
    t, ((d0, d1),) = layout.template, layout.spans
    msg = cdr.Float64MultiArrayView()
    msg.layout = t.layout               # labels, sizes, strides, offset: the layout's own
    msg.data = values[d0:d1]
    return msg


#: The :mod:`.cdr` readers a LayoutReader serves, with the view builder of each.
BUILDERS = {cdr.read_joint_state: _joint_state,
            cdr.read_joint_trajectory: _joint_trajectory,
            cdr.read_float64_multi_array: _float64_multi_array}


class LayoutReader:
    """
    ``read(data)`` of one :mod:`.cdr` reader (a key of :data:`BUILDERS`), layout kept.

    Returns the same view as ``read`` would, for every payload (raises ``CdrError`` where it
    does); ``hits`` counts the payloads read through the kept layout.  The views share the
    layout's ``Float64MultiArray`` layout object: read it, do not change it.
    """

    def __init__(self, read: Reader) -> None:
        self.read = read
        self.build = BUILDERS[read]
        self.layout: _Layout | None = None
        self.hits = 0

    def __call__(self, data: bytes) -> Any:
        """Return the message in ``data`` (raise ``cdr.CdrError``)."""
        layout = self.layout
        if layout is not None and len(data) == layout.size:
            values = layout.unpack(data)
            if layout.fixed_of(values) == layout.fixed:
                self.hits += 1
                return self.build(layout, values)
        fields: cdr.Fields = []
        msg = self.read(data, fields)
        self.layout = _Layout(data, cdr._begin(data)[0], fields, msg)
        return msg
