"""
/diagnostics reports (adaptive_friction_ros.ros.diagnostics): when a composed node reports.

A report costs a third of a 1 kHz period; in a composed container it must not run just
before a cycle, so while the node cycles it waits for the slack after the cycle's command.
These tests drive :class:`LoopDiagnostics` with a stand-in node (its publisher and timer
recorded) and a real :class:`LocalDelivery`, the events of an executor played by hand.
"""

from __future__ import annotations

import time

from adaptive_friction_ros.ros.diagnostics import LoopDiagnostics, OK
from adaptive_friction_ros.ros.local_delivery import LocalDelivery

COMMANDS = '/effort_commands'


class StandInNode:
    """What LoopDiagnostics uses of a node; publishes land in one shared ``log``."""

    def __init__(self, log: list[str]) -> None:
        self.log = log
        self.timer = None

    def create_publisher(self, _msg_type, topic: str, _qos):
        log = self.log

        class Publisher:
            def publish(self, _data) -> None:
                log.append('report' if topic == '/diagnostics' else topic)
        return Publisher()

    def create_timer(self, _period_s: float, callback, clock=None):
        self.timer = callback
        return object()

    def get_fully_qualified_name(self) -> str:
        return '/plant'

    def get_clock(self):
        class Now:
            nanoseconds = time.time_ns()

        class Clock:
            def now(self):
                return Now()
        return Clock()


def reporting_node(log: list[str], local: LocalDelivery | None):
    """Return (diagnostics, node) of a 1 kHz stand-in node publishing into ``log``."""
    node = StandInNode(log)
    return LoopDiagnostics(node, nominal_rate_hz=1000.0, status=lambda: (OK, 'ok', {}),
                           local=local), node


def composed():
    """Return (bus, diagnostics, node, log): one node of a composed container."""
    log: list[str] = []
    bus = LocalDelivery()
    bus.closers = 1                            # the container's controller
    diagnostics, node = reporting_node(log, bus)
    return bus, diagnostics, node, log


def cycle(diagnostics: LoopDiagnostics, log: list[str]) -> None:
    """Run one of the node's cycles: its work, its publish, its cost."""
    start = time.perf_counter_ns()
    diagnostics.tick()
    log.append('state')
    diagnostics.cost(start)


def command(bus: LocalDelivery, log: list[str]) -> None:
    """Publish the controller's command: the cycle's last message."""
    log.append(COMMANDS)
    bus.publish(COMMANDS, bytes, b'u', closes_cycle=True)


def test_a_due_report_runs_after_the_next_cycles_command():
    bus, diagnostics, node, log = composed()
    bus.run(lambda: cycle(diagnostics, log))
    node.timer()                               # the 1 Hz timer, at some phase of the cycle
    assert log == ['state'], 'a cycling node reported at the timer'

    def chain() -> None:                       # the plant's cycle event: state ... command
        cycle(diagnostics, log)
        bus.reader(COMMANDS, bytes, lambda _d: log.append('plant took the command'))
        bus.publish('/joint_states', bytes, b's')
        command(bus, log)
    bus.run(chain)
    assert log == ['state', 'state', COMMANDS, 'plant took the command', 'report']


def test_a_cycle_that_does_not_close_keeps_the_report_waiting():
    bus, diagnostics, node, log = composed()
    bus.run(lambda: cycle(diagnostics, log))
    node.timer()
    bus.run(lambda: cycle(diagnostics, log))   # the reference's cycle: no command in it
    assert 'report' not in log
    bus.run(lambda: command(bus, log))
    assert log[-2:] == [COMMANDS, 'report'] and log.count('report') == 1


def test_one_deferred_report_per_closed_cycle():
    bus, first, first_node, log = composed()
    second, second_node = reporting_node(log, bus)

    def both() -> None:
        cycle(first, log)
        cycle(second, log)
    bus.run(both)
    first_node.timer()
    second_node.timer()
    bus.run(both)                              # both hand their report over
    bus.run(lambda: command(bus, log))
    assert log.count('report') == 1            # two reports would overrun the slack
    bus.run(lambda: command(bus, log))
    assert log.count('report') == 2


def test_a_report_that_waited_a_whole_period_is_sent_by_the_next_firing():
    bus, diagnostics, node, log = composed()
    bus.run(lambda: cycle(diagnostics, log))
    node.timer()
    bus.run(lambda: cycle(diagnostics, log))   # queued for a cycle that never closes
    node.timer()                               # a second later
    assert log.count('report') == 1
    bus.run(lambda: command(bus, log))         # the stale queued call is a no-op
    assert log.count('report') == 1


def test_an_idle_node_or_one_without_local_delivery_reports_at_the_timer():
    bus, diagnostics, node, log = composed()
    node.timer()                               # never cycled (waiting for its inputs)
    assert log == ['report']
    bus.run(lambda: cycle(diagnostics, log))
    diagnostics._last_cost_ns -= 50_000_000    # its last cycle 50 ms ago: stopped
    node.timer()
    assert log == ['report', 'state', 'report']
    alone: list[str] = []
    lone, separate = reporting_node(alone, None)
    cycle(lone, alone)
    separate.timer()
    assert alone == ['state', 'report']


def test_a_destroyed_node_drops_its_waiting_report():
    bus, diagnostics, node, log = composed()
    bus.run(lambda: cycle(diagnostics, log))
    node.timer()
    bus.run(lambda: cycle(diagnostics, log))
    diagnostics.close()
    bus.run(lambda: command(bus, log))
    assert 'report' not in log
