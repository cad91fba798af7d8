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

The sources of one process that resolve ``/clock`` to the same topic share one
subscription, a :class:`ClockFeed`: in the composed container every lockstep tick was
otherwise delivered, taken and read once per node on sim time (three of them), each time
through the executor.  Measured on ``launcher --scenario fig3e --mode lockstep --compose``
(3 A/B pairs, bench/README.md, session 13): 2492-2717 steps/s with a reader per node,
2794-3006 with one.  A node alone in its process has a feed of its own, as before.
A node that must see every tick (the lockstep reference, whose samples the ticks drive)
reads ``/clock`` reliably through the feed (:meth:`ClockFeed.serve`), and that reader then
sets the clocks too, so the feed needs no best-effort reader of its own: 3054-3148 ->
3165-3308 steps/s on the same run (3 pairs).
"""

from __future__ import annotations

from typing import Callable
import weakref

from adaptive_friction_ros.core.cdr import CdrError, read_clock
from adaptive_friction_ros.ros.messages import stamp_to_ns
from rclpy.clock import ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rclpy.time_source import CLOCK_TOPIC, TimeSource
from rosgraph_msgs.msg import Clock

__all__ = ['ClockFeed', 'RawTimeSource', 'use_raw_time_source']

#: The feeds of each rclpy context, by resolved clock topic.
_FEEDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class ClockFeed:
    """
    One raw ``/clock`` subscription that sets the clocks of several :class:`RawTimeSource`.

    The subscription (rclpy's topic and QoS: BEST_EFFORT, depth 1) lives on the node of
    one member, the host.  A member joins when its ``use_sim_time`` turns true and leaves
    when it turns false or its node is detached; if the host leaves, the subscription moves
    to the next member's node, and with the last member it is gone.  Each tick is read once
    and set on every member's clocks; a payload that does not read is reported to every
    member (each node counts it, as it would with a reader of its own).  While a node
    serves the feed (:meth:`serve`: its own reader, with its own QoS, whose every tick also
    goes to that node's callback) the feed has no reader of its own.
    """

    def __init__(self, topic: str = CLOCK_TOPIC) -> None:
        self.topic = topic
        self.members: list[RawTimeSource] = []
        self.subscription = None
        self._host: RawTimeSource | None = None
        #: readers that nodes hold through the feed: (node ref, subscription, on_error)
        self._served: list[tuple[weakref.ref, object, Callable | None]] = []

    @classmethod
    def of(cls, node) -> 'ClockFeed':
        """Return the feed of ``node``'s process (its context) for its resolved /clock."""
        topic = node.resolve_topic_name(CLOCK_TOPIC)
        feeds = _FEEDS.setdefault(node.context, {})
        if topic not in feeds:
            feeds[topic] = cls(topic)
        return feeds[topic]

    @property
    def host(self):
        """Return the node that holds the subscription, or None."""
        return self._host._get_node() if self._host is not None else None

    def join(self, source: 'RawTimeSource') -> None:
        """Set ``source``'s clocks from every tick from now on."""
        if source in self.members:
            return
        self.members.append(source)
        if self.subscription is None:
            self._subscribe()

    def leave(self, source: 'RawTimeSource') -> None:
        """Stop setting ``source``'s clocks (the subscription moves if it was its node's)."""
        if source not in self.members:
            return
        self.members.remove(source)
        if source is self._host:
            self._unsubscribe()
            self._subscribe()

    def serve(self, node, qos: QoSProfile, on_tick: Callable[[int], None], *,
              on_error: Callable[[CdrError], None] | None = None):
        """
        Read ``/clock`` on ``node`` with ``qos``; each tick sets the clocks, then ``on_tick``.

        ``on_tick(ns)`` gets the tick's time (ns) for every message this reader takes, and
        nothing from any other reader; ``on_error`` is told of a payload that does not read
        when ``node`` is not a member itself.  The feed's own reader goes; it comes back
        when the last serving node is released (:meth:`release`).  Returns the
        subscription.
        """
        served = None

        def on_bytes(data: bytes) -> None:
            ns = self.on_bytes(data, server=served)
            if ns is not None:
                on_tick(ns)
        sub = node.create_subscription(Clock, CLOCK_TOPIC, on_bytes, qos, raw=True)
        served = (weakref.ref(node), sub, on_error)
        self._served.append(served)
        self._unsubscribe()
        return sub

    def release(self, node) -> None:
        """Destroy the readers ``node`` serves; the feed reads for itself again if needed."""
        mine = [entry for entry in self._served if entry[0]() is node]
        if not mine:
            return
        self._served = [entry for entry in self._served if entry[0]() is not node]
        for _, sub, _ in mine:
            node.destroy_subscription(sub)
        self._subscribe()

    def _subscribe(self) -> None:
        if self._served or self.subscription is not None:
            return                   # a served reader sets the clocks
        for member in self.members:
            node = member._get_node()
            if node is not None and node.context.ok():   # not while shutting down
                self.subscription = node.create_subscription(
                    Clock, CLOCK_TOPIC, self.on_bytes,
                    QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
                self._host = member
                return

    def _unsubscribe(self) -> None:
        node = self.host
        if node is not None and self.subscription is not None:
            node.destroy_subscription(self.subscription)
        self.subscription, self._host = None, None

    def on_bytes(self, data: bytes, *, server: tuple | None = None) -> int | None:
        """
        Set every member's clocks to the time serialized in ``data``; return it (ns).

        A payload that does not read, or a time before 0 (no ROS time can hold it: rclpy
        would raise inside the executor), is reported to every member, and to the serving
        node it came through (``server``) if that node is not a member; it returns None.
        """
        try:
            ns = stamp_to_ns(read_clock(data).clock)
            if ns < 0:
                raise CdrError(f'time {ns} ns is before 0')
        except CdrError as exc:
            told = set()
            for member in self.members:
                if member.on_error is not None:
                    member.on_error(exc)
                    told.add(member._get_node())
            if server is not None and server[2] is not None and server[0]() not in told:
                server[2](exc)
            return None
        now = Time(nanoseconds=ns, clock_type=ClockType.ROS_TIME)
        for member in self.members:
            member._last_time_set = now
            for clock in member._associated_clocks:
                clock.set_ros_time_override(now)
        return ns


class RawTimeSource(TimeSource):
    """A TimeSource whose ``/clock`` subscription reads the message's bytes (through a feed)."""

    def __init__(self, *, node=None, on_error: Callable[[CdrError], None] | None = None,
                 feed: ClockFeed | None = None) -> None:
        #: ``on_error(exc)`` is told of a payload that is not a Clock (default: ignored)
        self.on_error = on_error
        #: the subscription this source takes its ticks from (default: one of its own)
        self.feed = feed if feed is not None else ClockFeed()
        super().__init__(node=node)

    @property
    def ros_time_is_active(self) -> bool:  # noqa: D102 - TimeSource's
        return self._ros_time_is_active

    @ros_time_is_active.setter
    def ros_time_is_active(self, enabled: bool) -> None:
        TimeSource.ros_time_is_active.fset(self, enabled)   # joins the feed when enabled
        if not enabled:
            self.feed.leave(self)

    def _subscribe_to_clock_topic(self) -> None:
        if self._get_node() is not None:
            self.feed.join(self)

    def detach_node(self) -> None:  # noqa: D102 - TimeSource's
        self.feed.leave(self)
        super().detach_node()


def use_raw_time_source(node, *, on_error=None) -> RawTimeSource:
    """
    Replace the TimeSource ``Node.__init__`` attached to ``node`` by a RawTimeSource.

    The old one is detached (its ``/clock`` subscription destroyed) and its parameter
    callback removed, so only the new one answers a ``use_sim_time`` change.  The new one
    takes its ticks from the process's :class:`ClockFeed` for the node's resolved
    ``/clock``.
    """
    old = node._time_source
    node.remove_on_set_parameters_callback(old._on_parameter_event)
    old.detach_node()
    new = RawTimeSource(node=node, on_error=on_error, feed=ClockFeed.of(node))
    new.attach_clock(node.get_clock())
    node._time_source = new
    return new
