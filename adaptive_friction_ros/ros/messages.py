"""
Message conversions with the input checks of every subscription.

Incoming messages become plain lists of floats in the node's ``joints`` order, matched by
joint name (never by position).  A message that cannot be used raises
:class:`InputRejected` with one of :data:`REASONS`; the node counts it, reports it on
/diagnostics, logs it (rate-limited) and keeps its last good input, so the core never sees a
non-finite number or a wrong layout.

Times are integer nanoseconds (:mod:`adaptive_friction_ros.core.timebase`).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

from adaptive_friction_ros.core import cdr
from adaptive_friction_ros.core.cdr_layout import BUILDERS, LayoutReader
from adaptive_friction_ros.core.timebase import NS_PER_S
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

__all__ = ['InputRejected', 'REASONS', 'JointOrder', 'read_array', 'stamp_to_ns',
           'ns_to_stamp', 'finite', 'read_serialized', 'CDR_READERS', 'SerializedReader']

#: Why an input is rejected (the keys of the per-reason counts on /diagnostics).
REASONS = {
    'non_finite': 'a NaN or infinite value',
    'length': 'an array whose length does not match the joint names or joints',
    'joint_names': 'a configured joint missing, or a joint name repeated',
    'old_stamp': 'a stamp not newer than the last accepted one',
    'layout': 'a Float64MultiArray layout other than one "joints" dimension of the joint count',
    'empty': 'a trajectory without a point',
    'malformed': 'bytes that do not deserialise as a message of the topic type',
}


#: The loop's input types read straight from their CDR bytes (:mod:`..core.cdr`).
CDR_READERS = {Clock: cdr.read_clock, JointState: cdr.read_joint_state,
               JointTrajectory: cdr.read_joint_trajectory,
               Float64MultiArray: cdr.read_float64_multi_array}


class InputRejected(ValueError):
    """A message a node cannot use; ``reason`` is a key of :data:`REASONS`."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f'{reason}: {detail}')
        self.reason = reason
        self.detail = detail


def read_serialized(data: bytes, msg_type: Any, read: Any = None) -> Any:
    """
    Return the message of ``msg_type`` serialized in ``data`` (raise InputRejected).

    The types of :data:`CDR_READERS` come back as the light views of
    :mod:`adaptive_friction_ros.core.cdr` (the message's attribute names, tuples for
    arrays), anything else (another type, an encapsulation that reader does not take) from
    rclpy's deserialiser; bytes neither reads are ``malformed``.  ``read``: the CDR reader
    to use instead of the type's (a :class:`SerializedReader`'s).
    """
    read = read or CDR_READERS.get(msg_type)
    problem = ''
    if read is not None:
        try:
            return read(data)
        except cdr.CdrError as exc:
            problem = str(exc)
    try:
        return deserialize_message(data, msg_type)
    except Exception as exc:  # noqa: B902 - whatever the C deserialiser raises
        raise InputRejected('malformed', problem or ' '.join(str(exc).split())[:200]) from None


class SerializedReader:
    """
    :func:`read_serialized` for one subscription of ``msg_type``, its layout kept.

    The loop's streams keep one layout from message to message, so the types that
    :class:`~adaptive_friction_ros.core.cdr_layout.LayoutReader` serves are read through it
    (the same views, one ``struct`` call while the layout holds); the others as
    :func:`read_serialized` reads them.
    """

    def __init__(self, msg_type: Any) -> None:
        self.msg_type = msg_type
        read = CDR_READERS.get(msg_type)
        self.layout = LayoutReader(read) if read in BUILDERS else None

    def __call__(self, data: bytes) -> Any:
        """Return the message in ``data`` (raise InputRejected)."""
        return read_serialized(data, self.msg_type, self.layout)


def stamp_to_ns(stamp: Time) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Return integer nanoseconds as a builtin_interfaces/Time."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def finite(values: Sequence[float]) -> bool:
    """Return whether every value is a finite number."""
    return all(map(math.isfinite, values))


def _picked(values: Sequence[float], index: Sequence[int], what: str) -> list[float]:
    out = [float(values[i]) for i in index]
    if not finite(out):
        raise InputRejected('non_finite', f'{what} {out}')
    return out


class JointOrder:
    """
    Map the joint order of incoming messages onto the ``joints`` parameter, by name.

    Extra joints in a message are ignored; a configured joint that is missing (or a name
    given twice) rejects the message.  The index map is cached for the last name list seen,
    so matching costs one tuple comparison per message.
    """

    def __init__(self, joints: Sequence[str]) -> None:
        self.joints = list(joints)
        self._names: tuple | None = None
        self._index: list[int] = []
        self._problem: str | None = None

    def index(self, names: Sequence[str]) -> list[int]:
        """Return, per configured joint, its position in ``names`` (raise InputRejected)."""
        key = tuple(names)
        if key != self._names:
            self._names = key
            where = {name: i for i, name in enumerate(key)}
            missing = [j for j in self.joints if j not in where]
            self._problem = None
            if len(where) != len(key):
                self._problem = f'repeated joint names in {list(key)}'
            elif missing:
                self._problem = f'joints {missing} missing from {list(key)}'
            self._index = [where.get(j, -1) for j in self.joints]
        if self._problem is not None:
            raise InputRejected('joint_names', self._problem)
        return self._index

    def joint_state(self, msg, *, need_effort: bool = False):
        """
        Return (x, v, effort) lists from a sensor_msgs/JointState (raise InputRejected).

        ``effort`` is None when the message carries none and ``need_effort`` is false.
        """
        idx = self.index(msg.name)
        n = len(msg.name)
        if len(msg.position) != n or len(msg.velocity) != n:
            raise InputRejected('length', f'{n} names, {len(msg.position)} positions, '
                                f'{len(msg.velocity)} velocities')
        x = _picked(msg.position, idx, 'position')
        v = _picked(msg.velocity, idx, 'velocity')
        if len(msg.effort) == n:
            u = _picked(msg.effort, idx, 'effort')
        elif need_effort or len(msg.effort):
            raise InputRejected('length', f'{n} names, {len(msg.effort)} efforts')
        else:
            u = None
        return x, v, u

    def trajectory_point(self, msg):
        """
        Return (pos, vel, acc) lists of the first point of a JointTrajectory (or raise).

        Missing (empty) velocities/accelerations are taken as zero.
        """
        if not msg.points:
            raise InputRejected('empty', 'no trajectory point')
        idx = self.index(msg.joint_names)
        point = msg.points[0]
        n = len(msg.joint_names)
        out = []
        for what, values in (('positions', point.positions), ('velocities', point.velocities),
                             ('accelerations', point.accelerations)):
            if len(values) == n:
                out.append(_picked(values, idx, what))
            elif len(values) == 0 and what != 'positions':
                out.append([0.0] * len(idx))
            else:
                raise InputRejected('length', f'{n} joint names, {len(values)} {what}')
        return out[0], out[1], out[2]


def read_array(msg, n: int) -> list[float]:
    """
    Return the data of a per-joint std_msgs/Float64MultiArray (raise InputRejected).

    The layout must be empty (as ros2_control's forward command controller accepts) or one
    dimension of size ``n`` labelled ``joints`` (or unlabelled).
    """
    dims = msg.layout.dim
    if dims and (len(dims) != 1 or dims[0].size != n or dims[0].label not in ('', 'joints')):
        raise InputRejected('layout', ', '.join(f'{d.label or "?"}[{d.size}]' for d in dims)
                            + f' for {n} joints')
    if len(msg.data) != n:
        raise InputRejected('length', f'{len(msg.data)} values for {n} joints')
    values = [float(v) for v in msg.data]
    if not finite(values):
        raise InputRejected('non_finite', f'{values}')
    return values
