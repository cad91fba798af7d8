"""
:class:`LoopNode`: the one shape of every node of the package.

As a ros2_control controller: the parameters are declared once from the core's ParamSpec
table with their validators (:class:`~.parameters.NodeParameters`); :meth:`LoopNode.configure`
builds the core objects from one validated snapshot; the node's cycle calls
:meth:`LoopNode.begin_cycle` first, which applies a run-time parameter change
(:meth:`LoopNode.reconfigure`) at that boundary and never in the middle of a cycle.  The
base class also owns what every node needs the same way: fixed-rate cycles (run by
:mod:`.runner`), counted publishers, the input checks of every subscription (a rejected
message is counted per topic and reason, reported on /diagnostics, logged at most every
few seconds per kind, and the node keeps its last good input), and the time-source rule.

A subclass sets :attr:`LoopNode.section` and implements :meth:`build` (the core objects of
a snapshot, also run as the check of a candidate change, so a change the node accepted
cannot fail later) and :meth:`configure`.
"""

from __future__ import annotations

import time
from typing import Any, Callable

from adaptive_friction_ros.core.paramspec import ParameterError
from adaptive_friction_ros.core.topics import CLOCK
from adaptive_friction_ros.ros.cycles import FixedRate
from adaptive_friction_ros.ros.diagnostics import LoopDiagnostics, OK, WARN
from adaptive_friction_ros.ros.local_delivery import LocalDelivery
from adaptive_friction_ros.ros.messages import InputRejected, SerializedReader
from adaptive_friction_ros.ros.parameters import NodeParameters
from adaptive_friction_ros.ros.time_source import use_raw_time_source
from adaptive_friction_ros.ros.writers import ArrayWriter, Writer
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

__all__ = ['LoopNode', 'REJECT_LOG_INTERVAL_S']

#: A kind of rejected message (topic, reason) is logged at most once per this interval, s.
REJECT_LOG_INTERVAL_S = 5.0


class LoopNode(Node):
    """Base class of the package's nodes (see the module docstring)."""

    #: The core.params section of the node's parameters.
    section = ''

    def __init__(self, name: str) -> None:
        self.local = None
        self._local_readers: dict[Any, Any] = {}     # subscription -> its LocalReader
        # every override becomes a declared parameter first, so NodeParameters can read
        # and check them all (an unknown one is an error) through the public API
        super().__init__(name, automatically_declare_parameters_from_overrides=True)
        # sim time from /clock's bytes, as every input (rclpy's TimeSource deserialises it)
        use_raw_time_source(self, on_error=lambda exc: self.reject(
            CLOCK, InputRejected('malformed', str(exc))))
        self.cycles: list[FixedRate] = []
        self.writers: list[Writer] = []
        self.done = False
        self.exit_code = 0
        self._stamps: dict[str, int] = {}
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._logged: dict[str, tuple[float, int]] = {}
        self.parameters = NodeParameters(self, self.section, check=self.build,
                                         on_set=self._time_source_change)
        values = self.parameters.values
        self.mode = self.timing_mode(values)
        self._check_time_source()
        #: the process's in-process delivery (a composed realtime graph), else None
        self.local = LocalDelivery.of(self.context) if self.mode == 'realtime' else None
        realtime = self.mode == 'realtime' and 'rate_hz' in values
        self.diagnostics = LoopDiagnostics(
            self, nominal_rate_hz=values['rate_hz'] if realtime else None, status=self.status,
            local=self.local)
        self.configure(values)

    # -- what a node implements ----------------------------------------------------------
    def build(self, values: dict) -> Any:
        """Return the core objects of a validated snapshot (raise ValueError to refuse it)."""
        return None

    def configure(self, values: dict) -> None:
        """Build the node's core objects from the start-up snapshot."""

    def reconfigure(self, values: dict, changed: set[str]) -> None:
        """Take a changed snapshot at a cycle boundary (default: configure again)."""
        self.configure(values)

    def timing_mode(self, values: dict) -> str:
        """Return the node's timing mode, realtime or lockstep (default: the parameter)."""
        return values['mode']

    def status(self) -> tuple[bytes, str, dict[str, Any]]:
        """Return (level, message, extra values) for /diagnostics."""
        problems = self.diagnostics.stale_inputs or self.diagnostics.rejected_messages
        return (WARN, 'stale or rejected inputs', {}) if problems else (OK, 'ok', {})

    def now_ns(self) -> int:
        """
        Return the node's ROS time, ns.

        Realtime refuses ``use_sim_time`` (:meth:`_time_source_change`), so its ROS time is
        the system clock, read directly: ``get_clock().now()`` builds two Python objects
        per call, a few us in every cycle.
        """
        if self.mode == 'realtime':
            return time.time_ns()
        return self.get_clock().now().nanoseconds

    # -- cycle boundary ------------------------------------------------------------------
    def begin_cycle(self) -> None:
        """Apply a staged parameter change, if any (call first in every cycle)."""
        change = self.parameters.take_change()
        if change is not None:
            self.reconfigure(*change)

    def create_cycle(self, period_ns: int, callback: Callable[[], None]) -> FixedRate:
        """Start a fixed-rate cycle on absolute deadlines, woken by a steady-clock timer."""
        cycle = FixedRate(period_ns, callback)

        local = self.local

        def wake() -> None:
            if self.done:           # a node that is done runs no more cycles
                return
            if local is None:
                cycle.run_pending()
            else:                   # then what the cycle published, to this process's readers
                local.run(cycle.run_pending)
        cycle.timer = self.create_timer(period_ns / 1e9, wake, clock=self._steady)
        self.cycles.append(cycle)
        return cycle

    # -- publishers ------------------------------------------------------------------------
    def create_writer(self, msg_type: Any, topic: str, qos: Any) -> Writer:
        """Return a counted publisher."""
        writer = Writer(self.create_publisher(msg_type, topic, qos), local=self.local)
        self.writers.append(writer)
        return writer

    def create_array_writer(self, topic: str, qos: Any, n: int, *,
                            closes_cycle: bool = False) -> ArrayWriter:
        """
        Return a counted per-joint Float64MultiArray publisher that refuses non-finite.

        ``closes_cycle``: its message is the last of the loop's cycle (the command), so
        work deferred to the cycle's slack runs after it (:meth:`.LocalDelivery.defer`).
        """
        closes_cycle = closes_cycle and self.local is not None
        writer = ArrayWriter(self.create_publisher(Float64MultiArray, topic, qos), n,
                             local=self.local, closes_cycle=closes_cycle)
        if closes_cycle:
            self.local.closers += 1
        self.writers.append(writer)
        return writer

    # -- inputs ----------------------------------------------------------------------------
    def create_reader(self, msg_type: Any, topic: str, callback: Callable[[Any], None],
                      qos: Any) -> Any:
        """
        Subscribe ``topic`` raw and hand ``callback`` the message read from its bytes.

        A deserialised rclpy message costs about 40 us a delivery (its Python objects are
        built field by field); a :class:`~.messages.SerializedReader` reads the loop's input
        types in 2-8 us (2 while the stream keeps its layout), as views with the message's
        attribute names, so the input checks are the same.  A payload that does not
        deserialise is rejected (counted and logged as ``malformed``).  With local
        delivery on, the same callback also takes this process's messages of ``topic``
        directly, and drops their middleware copies (:mod:`~.local_delivery`).
        """
        read = SerializedReader(msg_type)

        def on_bytes(data: bytes) -> None:
            msg = self.parse(topic, read, data)
            if msg is not None:
                callback(msg)
        local = self.local
        if local is None:
            return self.create_subscription(msg_type, topic, on_bytes, qos, raw=True)
        entry = None

        def on_middleware_bytes(data: bytes) -> None:
            if not entry.is_echo(data):
                local.run(on_bytes, data)
        subscription = self.create_subscription(msg_type, topic, on_middleware_bytes, qos,
                                                raw=True)
        entry = local.reader(subscription.topic_name, msg_type, on_bytes)
        self._local_readers[subscription] = entry
        return subscription

    def destroy_subscription(self, subscription: Any) -> bool:
        """Destroy ``subscription`` (and its local reader, if it has one)."""
        entry = self._local_readers.pop(subscription, None)
        if entry is not None:
            self.local.remove(entry)
        return super().destroy_subscription(subscription)

    def parse(self, topic: str, parse: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Return the parsed message, or None after counting and logging an InputRejected."""
        try:
            return parse(*args, **kwargs)
        except InputRejected as exc:
            self.reject(topic, exc)
            return None

    def newer(self, topic: str, stamp_ns: int) -> bool:
        """Return whether ``stamp_ns`` is newer than the last one accepted on ``topic``."""
        last = self._stamps.get(topic)
        if last is not None and stamp_ns <= last:
            self.reject(topic, InputRejected(
                'old_stamp', f'stamp {stamp_ns} ns, last accepted {last} ns'))
            return False
        self._stamps[topic] = stamp_ns
        return True

    def reject(self, topic: str, exc: InputRejected) -> None:
        """Count a rejected message; log the kind now and then at most every few seconds."""
        topic = self.resolve_topic_name(topic)
        count = self.diagnostics.count_rejected(topic, exc.reason)
        since = self.log_due(f'{topic} {exc.reason}', count)
        if since:
            self.get_logger().warning(
                f'rejected {since} message(s) on {topic} ({exc.reason}: {exc.detail}); '
                f'{count} so far, keeping the last good input')

    def log_due(self, key: str, count: int) -> int:
        """
        Return how many events of ``key`` to report now (0: not yet), rate-limited.

        The first event of a kind is logged at once, then at most one line per
        REJECT_LOG_INTERVAL_S with the number of events since the last line.
        """
        now = time.monotonic()
        last_t, last_count = self._logged.get(key, (-REJECT_LOG_INTERVAL_S, 0))
        if now - last_t < REJECT_LOG_INTERVAL_S:
            return 0
        self._logged[key] = (now, count)
        return count - last_count

    # -- time source -------------------------------------------------------------------------
    def _check_time_source(self) -> None:
        sim = bool(self.get_parameter('use_sim_time').value)
        if sim and self.mode == 'realtime':
            raise ParameterError('use_sim_time', 'true needs mode:=lockstep: only a lockstep '
                                 'plant publishes /clock, so a realtime loop on sim time '
                                 'would never close')
        if not sim and self.mode == 'lockstep' and self.section not in ('plant', 'recorder'):
            self.get_logger().warning('mode lockstep without use_sim_time:=true: stamps and '
                                      "logs use wall time, not the plant's /clock")

    def _time_source_change(self, param: Parameter) -> str | None:
        if param.name == 'use_sim_time' and self.mode == 'realtime' and param.value:
            return 'use_sim_time true needs mode:=lockstep (no /clock in realtime)'
        return None

    # -- shutdown ----------------------------------------------------------------------------
    def on_signal(self, signum: int) -> None:
        """Handle SIGINT / SIGTERM (default: end the run at once)."""
        self.done = True

    def close(self, *, ack_timeout_s: float = 1.0) -> None:
        """Wait (bounded) until reliable readers acknowledged; log what each writer sent."""
        deadline = time.monotonic() + ack_timeout_s
        for writer in self.writers:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                writer.publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception:  # noqa: B902 - best effort on the way out
                pass
        writers = sorted(self.writers, key=lambda w: w.topic_name)
        if writers:
            self.get_logger().info('sent on exit: ' + ', '.join(
                f'{w.topic_name} {w.sent}' for w in writers))
        refused = [w for w in writers if getattr(w, 'refused', 0)]
        if refused:
            self.get_logger().error('refused to publish (non-finite) on exit: ' + ', '.join(
                f'{w.topic_name} {w.refused}' for w in refused))
        rejected = self.diagnostics.rejected
        self.get_logger().info('rejected on exit: ' + (', '.join(
            f'{topic} {reason} {count}' for (topic, reason), count in sorted(rejected.items()))
            or 'none'))

    def destroy_node(self) -> None:
        """Leave the process's /clock feed first (its subscription may live on this node)."""
        self._time_source.feed.release(self)
        self._time_source.detach_node()
        for entry in self._local_readers.values():
            self.local.remove(entry)
        self._local_readers.clear()
        self.diagnostics.close()
        for writer in self.writers:
            if writer.closes_cycle:
                writer.closes_cycle = False
                self.local.closers -= 1
        super().destroy_node()
