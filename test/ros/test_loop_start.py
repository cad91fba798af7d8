"""LoopStart: the one rule for when a realtime loop is closed (reference and estimator)."""

from __future__ import annotations

from adaptive_friction_ros.ros.loop_start import LoopStart, START_TIMEOUT_NS


def test_closes_at_the_first_applied_effort_once():
    start = LoopStart()
    assert start.see(1_000, [0.0]) is None and not start.closed
    assert start.see(2_000, [0.0, 0.0]) is None
    assert 'first applied effort' in start.see(3_000, [0.0, -2.5])
    assert start.closed and start.closed_ns == 3_000 and start.first_ns == 1_000
    assert start.see(4_000, [7.0]) is None and start.closed_ns == 3_000


def test_closes_after_the_timeout_without_effort():
    start = LoopStart()
    start.see(10, None)
    assert start.see(10 + START_TIMEOUT_NS - 1, [0.0]) is None
    assert 'no effort reported' in start.see(10 + START_TIMEOUT_NS, [0.0])
    assert start.closed_ns == 10 + START_TIMEOUT_NS
