"""
Fixed-rate cycles on absolute deadlines (steady clock).

An rclpy timer drops every period it fires late by more than a period, so a busy machine
loses cycles and the rate sags.  A :class:`FixedRate` deadline advances by exactly one
period per cycle, as ros2_control's control loop does: a late cycle runs at once and the
missed ones right after it; after ``resync_periods`` missed periods (a stall, or a cycle
created long before its executor spins) the missed ones are skipped instead, on the same
grid (each skip counts in ``resyncs``).  The grid matters: restarted from the late
wake-up's time, the deadlines fell that wake-up's latency after the timer's firings, so
every firing that came sooner found nothing due and the next one two cycles.  In the
composed fig3a graph (12 s) that happened in about half the runs: in the worst, 1434 of
the 24931 wake-ups of the plant's and the reference's cycles ran nothing and 1446 ran two,
and the plant's period jitter p99 was 0.8-1 ms instead of 0.04-0.3 ms (bench/README.md,
session 13).

The wake-up is an rclpy steady-clock timer of the same period (:meth:`LoopNode.create_cycle
<adaptive_friction_ros.ros.loop_node.LoopNode.create_cycle>`), created after the first
deadline is set, so each firing finds its cycle due: the executor then waits on its timer
queue instead of being polled with sub-millisecond timeouts (each ``spin_once`` that times
out costs tens of microseconds of CPU in this rclpy).
"""

from __future__ import annotations

import time
from typing import Callable

__all__ = ['FixedRate']


class FixedRate:
    """A callback due every ``period_ns`` nanoseconds of the steady clock."""

    def __init__(self, period_ns: int, callback: Callable[[], None], *,
                 resync_periods: int = 20) -> None:
        self.period_ns = int(period_ns)
        self.callback = callback
        self.resync_ns = resync_periods * self.period_ns
        self.next_ns = time.monotonic_ns() + self.period_ns
        self.resyncs = 0
        self.cancelled = False
        self.timer = None           # the rclpy timer that wakes the cycle, if any

    def cancel(self) -> None:
        """Stop calling the callback (as ``Timer.cancel``)."""
        self.cancelled = True
        if self.timer is not None:
            self.timer.cancel()

    def run_pending(self, now_ns: int | None = None) -> int:
        """Run every cycle due by ``now_ns`` (default: now); return how many ran."""
        now = time.monotonic_ns() if now_ns is None else now_ns
        runs = 0
        while self.run_due(now):
            runs += 1
        return runs

    def run_due(self, now_ns: int) -> bool:
        """Run the cycle if its deadline has passed; return whether it ran."""
        if self.cancelled or now_ns < self.next_ns:
            return False
        self.next_ns += self.period_ns
        if now_ns - self.next_ns > self.resync_ns:
            # skip the missed periods on the same grid: a schedule restarted from now would
            # lose the phase of the timer that wakes it (see the module docstring)
            self.next_ns += ((now_ns - self.next_ns) // self.period_ns + 1) * self.period_ns
            self.resyncs += 1
        self.callback()
        return True
