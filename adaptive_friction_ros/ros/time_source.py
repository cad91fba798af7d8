"""
:class:`RawTimeSource`: rclpy's ``use_sim_time`` machinery, reading ``/clock`` from its bytes.

A node on sim time follows ``/clock`` through rclpy's
:class:`~rclpy.time_source.TimeSource`, which subscribes deserialised: every lockstep step
then builds a Clock message and its Time in every node (about 15 us each), then a
``rclpy.time.Time`` from them.  :class:`RawTimeSource` is the same TimeSource (the
``use_sim_time`` parameter, its run-time changes, the attached clocks, the topic and its
QoS) with the subscription taking the bytes, read by :func:`~..core.cdr.read_clock`.
A ``/clock`` payload that does not read is logged (rate-limited by the node) and skipped:
the clock keeps its last time, as it would with a message lost on the best-effort topic.
:func:`use_raw_time_source` swaps it in for the one ``Node.__init__`` attached.
"""

from __future__ import annotations

from adaptive_friction_ros.core.cdr import CdrError, read_clock
from adaptive_friction_ros.ros.messages import stamp_to_ns
from rclpy.clock import ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rclpy.time_source import CLOCK_TOPIC, TimeSource
from rosgraph_msgs.msg import Clock

__all__ = ['RawTimeSource', 'use_raw_time_source']


class RawTimeSource(TimeSource):
    """A TimeSource whose ``/clock`` subscription reads the message's bytes."""

    def __init__(self, *, node=None, on_error=None) -> None:
        #: ``on_error(exc)`` is told of a payload that is not a Clock (default: ignored)
        self.on_error = on_error
        super().__init__(node=node)

    def _subscribe_to_clock_topic(self) -> None:
        if self._clock_sub is None:
            node = self._get_node()
            if node is not None:
                # rclpy's own topic and QoS (TimeSource._subscribe_to_clock_topic)
                self._clock_sub = node.create_subscription(
                    Clock, CLOCK_TOPIC, self.clock_bytes_callback,
                    QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)

    def clock_bytes_callback(self, data: bytes) -> None:
        """Set the attached clocks to the time serialized in ``data``."""
        try:
            stamp = read_clock(data).clock
        except CdrError as exc:
            if self.on_error is not None:
                self.on_error(exc)
            return
        now = Time(nanoseconds=stamp_to_ns(stamp), clock_type=ClockType.ROS_TIME)
        self._last_time_set = now
        for clock in self._associated_clocks:
            clock.set_ros_time_override(now)


def use_raw_time_source(node, *, on_error=None) -> RawTimeSource:
    """
    Replace the TimeSource ``Node.__init__`` attached to ``node`` by a RawTimeSource.

    The old one is detached (its ``/clock`` subscription destroyed) and its parameter
    callback removed, so only the new one answers a ``use_sim_time`` change.
    """
    old = node._time_source
    node.remove_on_set_parameters_callback(old._on_parameter_event)
    old.detach_node()
    new = RawTimeSource(node=node, on_error=on_error)
    new.attach_clock(node.get_clock())
    node._time_source = new
    return new
