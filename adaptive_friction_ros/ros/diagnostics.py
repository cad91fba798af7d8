"""
/diagnostics for every node: loop rate, period jitter, overruns, inputs, faults.

:class:`LoopDiagnostics` is fed once per cycle (:meth:`~LoopDiagnostics.tick`: one
monotonic clock read and a windowed-histogram update, :meth:`~LoopDiagnostics.cost`: the
cycle's compute time) and by event counters; a 1 Hz steady-clock timer publishes one
diagnostic_msgs/DiagnosticStatus named ``<node>: loop``.  In a composed container (local
delivery) a report takes 130-530 us, up to half a 1 kHz period, and a timer fires at any
phase of the cycle: a report that ran just before a plant cycle delayed the chain by that
much (composed period jitter p99 279-419 us with reports, 215-326 without, four
alternated pairs).  So there, while the node cycles, the timer only marks a report due,
the node's next cycle hands it over at its end, and it runs in the cycle's slack, after
the command (:meth:`.LocalDelivery.defer`); a report that waited a whole second (no
cycle closed) is published by the next firing.  The percentiles come from
histograms kept incrementally (:mod:`.histogram`), so a report never stalls the loop.
Nothing is logged per cycle and every value published is a finite number or a word: a
figure that is not defined yet (the jitter before two cycles, or in lockstep, where the
period is the machine's speed) is left out, never sent as ``nan``.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

from adaptive_friction_ros.core.cdr_writer import diagnostic_array
from adaptive_friction_ros.core.timebase import NS_PER_S
from adaptive_friction_ros.ros.histogram import WindowedHistogram
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

__all__ = ['LoopDiagnostics', 'OK', 'WARN', 'ERROR', 'STALE']

OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
                          DiagnosticStatus.STALE)

#: Status callback: returns (level, message, extra key/values) of the node.
Status = Callable[[], tuple[bytes, str, dict[str, Any]]]


class LoopDiagnostics:
    """
    Per-cycle statistics and event counts of one node, published at 1 Hz.

    Always published: ``cycles``, ``rate_hz`` (over the last report interval), ``overruns``
    (periods longer than 1.5 nominal periods), ``stale_inputs``, ``rejected_messages`` (total)
    and one ``rejected <topic> <reason>`` count per kind seen, ``saturated``; in realtime
    also ``period_jitter_p99_us`` (p99 of |period - nominal| over the last ``window``
    cycles, 1 us resolution); once cycles are timed, ``cycle_cost_p50_us`` and
    ``cycle_cost_p99_us`` (the node's compute time per cycle, its callbacks from input to
    publish).  ``status()`` adds the node's own level, message and values.
    """

    def __init__(self, node: Node, *, nominal_rate_hz: float | None, status: Status,
                 window: int = 4096, hardware_id: str = 'adaptive_friction_ros',
                 local: Any = None) -> None:
        self.node = node
        self.nominal_ns = (NS_PER_S / nominal_rate_hz) if nominal_rate_hz else None
        self._jitter = WindowedHistogram(window=window, bin_width=1.0, limit=20000.0)
        self._cost = WindowedHistogram(window=window, bin_width=1.0, limit=20000.0)
        self._last_ns: int | None = None
        self._report_cycles = 0
        self._report_ns = time.monotonic_ns()
        self.cycles = 0
        self.overruns = 0
        self.stale_inputs = 0
        self.saturated = 0
        self.rejected: dict[tuple[str, str], int] = {}
        self.status = status
        self.hardware_id = hardware_id
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._name = f'{node.get_fully_qualified_name()}: loop'
        #: the process's LocalDelivery (a composed realtime node), else None
        self.local = local
        self._last_cost_ns: int | None = None      # the end of the last cycle, perf counter
        self._due = False       # the timer asked for a report; the next cycle's end defers it
        self._queued = False    # deferred to the cycle's slack, not run yet
        self._timer = node.create_timer(1.0, self._on_timer,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def tick(self) -> None:
        """Record the start of one cycle."""
        now = time.monotonic_ns()
        if self._last_ns is not None and self.nominal_ns is not None:
            period = now - self._last_ns
            self._jitter.add(abs(period - self.nominal_ns) / 1e3)
            if period > 1.5 * self.nominal_ns:
                self.overruns += 1
        self._last_ns = now
        self.cycles += 1

    def cost(self, start_ns: int) -> None:
        """
        Record one cycle's compute time, from ``start_ns`` (``time.perf_counter_ns``).

        A report that is due is handed to the cycle's slack here.
        """
        end = time.perf_counter_ns()
        self._cost.add((end - start_ns) / 1e3)
        self._last_cost_ns = end
        if self._due:
            self._due, self._queued = False, True
            self.local.defer(self._report_in_slack)

    def _on_timer(self) -> None:
        """Report now, or, while a composed node cycles, mark the report due."""
        cycling = (self._last_cost_ns is not None
                   and time.perf_counter_ns() - self._last_cost_ns < _CYCLING_NS)
        if self.local is None or not cycling or self._due or self._queued:
            self._due = self._queued = False       # a deferred one still queued: a no-op
            self.publish()
        else:
            self._due = True

    def _report_in_slack(self) -> None:
        if self._queued:
            self._queued = False
            self.publish()

    def close(self) -> None:
        """Drop a report waiting for the slack (the node is being destroyed)."""
        self._due = self._queued = False

    def count_rejected(self, topic: str, reason: str) -> int:
        """Count one rejected message; return the count of that (topic, reason)."""
        key = (topic, reason)
        self.rejected[key] = self.rejected.get(key, 0) + 1
        return self.rejected[key]

    @property
    def rejected_messages(self) -> int:
        """Return the total of rejected messages."""
        return sum(self.rejected.values())

    def summary(self) -> dict[str, Any]:
        """Return the current statistics (rate over the interval since the last report)."""
        now = time.monotonic_ns()
        rate = (self.cycles - self._report_cycles) * NS_PER_S / max(now - self._report_ns, 1)
        out: dict[str, Any] = {'cycles': self.cycles, 'rate_hz': rate,
                               'overruns': self.overruns, 'stale_inputs': self.stale_inputs,
                               'rejected_messages': self.rejected_messages,
                               'saturated': self.saturated}
        if len(self._jitter):
            out['period_jitter_p99_us'] = self._jitter.percentile(99.0)
        if len(self._cost):
            p50, p99 = self._cost.percentiles(50.0, 99.0)
            out['cycle_cost_p50_us'], out['cycle_cost_p99_us'] = p50, p99
        for (topic, reason), count in sorted(self.rejected.items()):
            out[f'rejected {topic} {reason}'] = count
        return out

    def publish(self) -> None:
        """
        Publish one DiagnosticArray (the 1 Hz report; see the module docstring for when).

        Serialized here (:func:`~adaptive_friction_ros.core.cdr_writer.diagnostic_array`),
        not built as rclpy message objects: the report runs inside the node's cycle thread
        and took 0.4-0.9 ms as objects, long enough to delay a 1 kHz cycle.
        """
        values = self.summary()
        self._report_cycles = self.cycles
        self._report_ns = time.monotonic_ns()
        level, message, extra = self.status()
        values.update(extra)
        pairs = [(k, _text(v)) for k, v in values.items()
                 if not (isinstance(v, float) and not math.isfinite(v))]
        self._pub.publish(diagnostic_array(self.node.get_clock().now().nanoseconds,
                                           [(level, self._name, message, self.hardware_id,
                                             pairs)]))


#: a node whose last cycle ended this recently is cycling: its report waits for the next
_CYCLING_NS = 20_000_000


def _text(value: Any) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)
