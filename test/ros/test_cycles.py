"""FixedRate: deadline scheduling of the nodes' fixed-rate cycles (no lost periods)."""

from __future__ import annotations

from adaptive_friction_ros.ros.cycles import FixedRate
import numpy as np

PERIOD = 1_000_000


def _cycle(**kwargs):
    calls = []
    cycle = FixedRate(PERIOD, lambda: calls.append(1), **kwargs)
    cycle.next_ns = 10 * PERIOD
    return cycle, calls


def test_runs_only_when_due_and_advances_by_one_period():
    cycle, calls = _cycle()
    assert not cycle.run_due(10 * PERIOD - 1)
    assert cycle.run_due(10 * PERIOD)
    assert cycle.next_ns == 11 * PERIOD and len(calls) == 1


def test_a_late_cycle_keeps_the_schedule_so_no_period_is_lost():
    cycle, calls = _cycle()
    now = 13 * PERIOD + PERIOD // 2           # 3.5 periods late
    while cycle.run_due(now):                 # catches up: 10, 11, 12, 13
        pass
    assert len(calls) == 4 and cycle.next_ns == 14 * PERIOD
    assert cycle.resyncs == 0


def test_a_long_stall_skips_the_missed_periods_on_the_same_grid():
    cycle, calls = _cycle(resync_periods=5)
    now = 100 * PERIOD + PERIOD // 3          # 90 periods late: one cycle, then the grid
    assert cycle.run_due(now)
    assert cycle.next_ns == 101 * PERIOD and cycle.resyncs == 1
    assert not cycle.run_due(101 * PERIOD - 1)
    assert cycle.run_due(101 * PERIOD) and len(calls) == 2


def test_after_a_stall_each_wake_of_its_timer_still_runs_one_cycle():
    # The wake-up timer fires on its own grid (created just after the first deadline) with
    # a latency.  A schedule restarted from the late wake would put the deadlines that
    # latency after the timer's grid: every wake that came sooner would run nothing and
    # the next one two (a 2-period gap in the states, then two states at once).
    rng = np.random.default_rng(3)
    cycle, calls = _cycle(resync_periods=20)
    grid = cycle.next_ns + 5_000                  # the timer's firings: deadline + 5 us
    runs = [cycle.run_pending(grid + 100 * PERIOD + 250_000)]    # stalled, 250 us late
    for k in range(101, 1101):
        runs.append(cycle.run_pending(grid + k * PERIOD + int(rng.uniform(0, 300_000))))
    assert runs == [1] * len(runs)
    assert cycle.resyncs == 1 and len(calls) == 1001


def test_cancel_stops_the_cycle():
    cycle, calls = _cycle()
    cycle.cancel()
    assert not cycle.run_due(50 * PERIOD) and not calls


def test_run_pending_runs_every_due_cycle_at_one_wake_up():
    # the rclpy timer that wakes a cycle skips the periods it missed; run_pending does not
    cycle, calls = _cycle()
    assert cycle.run_pending(9 * PERIOD) == 0
    assert cycle.run_pending(12 * PERIOD + 1) == 3 and len(calls) == 3
    assert cycle.next_ns == 13 * PERIOD
    assert cycle.run_pending(13 * PERIOD) == 1
