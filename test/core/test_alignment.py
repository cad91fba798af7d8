"""Rows of a recorded run and the loop's timing figures (core.alignment) on hand-built times."""

from __future__ import annotations

from adaptive_friction_ros.core.alignment import (
    by_order, by_sequence, latest_before, loop_timing, next_arrivals)
import numpy as np
import pytest

INT64_MAX = 2 ** 63 - 1
MS = 1_000_000       # ns


def _same(idx, expected):
    assert isinstance(idx, np.ndarray) and idx.dtype == np.int64
    assert idx.tolist() == expected


# -- rows ------------------------------------------------------------------------------------

def test_by_order_gives_the_kth_message_to_row_k():
    _same(by_order(3, 5), [0, 1, 2, -1, -1])      # the topic ran out after 3 messages
    _same(by_order(7, 4), [0, 1, 2, 3])           # more messages than rows
    _same(by_order(4, 4), [0, 1, 2, 3])
    _same(by_order(0, 2), [-1, -1])
    _same(by_order(3, 0), [])


def test_by_sequence_puts_message_n_in_row_n_minus_1():
    # message i carries sequence number seqs[i]; 3 was lost, 0 and 6 are outside 1..rows
    _same(by_sequence(np.array([1, 2, 4, 0, 6, 5]), 5), [0, 1, -1, 2, 5])
    _same(by_sequence(np.array([2, 1]), 2), [1, 0])
    _same(by_sequence(np.array([], dtype=np.int64), 3), [-1, -1, -1])


def test_by_sequence_takes_float_sequence_numbers_as_integers():
    _same(by_sequence(np.array([1.0, 3.0]), 3), [0, -1, 1])


def test_next_arrivals_is_the_next_state_and_int64_max_for_the_last():
    _same(next_arrivals(np.array([10, 20, 35, 40])), [20, 35, 40, INT64_MAX])
    _same(next_arrivals([7]), [INT64_MAX])
    _same(next_arrivals(np.array([], dtype=np.int64)), [])


def test_latest_before_is_the_last_time_strictly_before_the_bound():
    times = np.array([10, 20, 30])
    # a message at the bound's own time is not before it
    _same(latest_before(times, np.array([5, 10, 11, 20, 30, 31])), [-1, -1, 0, 0, 1, 2])
    _same(latest_before(np.array([], dtype=np.int64), np.array([1, 2])), [-1, -1])


def test_latest_before_compares_whole_nanoseconds():
    # float bounds are truncated to whole ns: 1000.5 is 1000, which 1000 is not before
    _same(latest_before(np.array([1000]), np.array([1000.5])), [-1])
    # ns since the epoch given as floats are compared exactly in int64, not as float64
    # (where 1_700_000_000_000_000_001 rounds to 1.7e18)
    _same(latest_before(np.array([1.7e18]), np.array([1_700_000_000_000_000_001])), [0])


def test_rows_of_a_realtime_run_take_the_last_message_before_the_next_state():
    states = np.array([100, 200, 300])
    bounds = next_arrivals(states)
    # messages arrive at 150 (from state 0), 250 and 260 (state 1), 999 (state 2)
    _same(latest_before(np.array([150, 250, 260, 999]), bounds), [0, 2, 3])
    # a message arriving with the next state belongs to that next state's row
    _same(latest_before(np.array([150, 200, 300]), bounds), [0, 1, 2])


# -- timing ----------------------------------------------------------------------------------

# States arrive at 10, 11, 12, 13 and 15 ms; commands are sent at 9 and 16 ms (outside the
# states' span: left out), at 10 and 15 ms (on its edges: kept) and at 11.5, 12.3, 14.2 ms.
ARRIVALS = np.array([10, 11, 12, 13, 15]) * MS
STAMPS = np.array([9_800_000, 10_900_000, 11_600_000, 12_950_000, 14_900_000])
SENT = np.array([9_000_000, 10_000_000, 11_500_000, 12_300_000, 14_200_000, 15_000_000,
                 16_000_000])
# Kept commands 10, 11.5, 12.3, 14.2, 15 ms: 4 periods in 5 ms = 800 Hz; periods 1.5, 0.8,
# 1.9, 0.8 ms.  The first command at or after each state's arrival: 10, 11.5, 12.3, 14.2,
# 15 ms, so latencies (from the stamps) 200, 600, 700, 1250, 100 us; sorted 100, 200, 600,
# 700, 1250: p50 = 600, p99 = 700 + 0.96 * 550 = 1228 (linear interpolation at 0.99 * 4).
LATENCY = {'latency_p50_us': 600.0, 'latency_p99_us': 1228.0}


def _check(timing, expected):
    assert set(timing) == {'control_rate_hz', 'period_jitter_p99_us', 'latency_p50_us',
                           'latency_p99_us', 'overruns'}
    assert isinstance(timing['overruns'], int)
    for key, value in expected.items():
        assert timing[key] == pytest.approx(value, rel=1e-12, abs=1e-9), key


def test_loop_timing_against_a_nominal_period():
    # |period - 1 ms| = 500, 200, 900, 200 us; sorted 200, 200, 500, 900:
    # p99 = 500 + 0.97 * 400 = 888.  Overruns: periods above 1.5 ms, i.e. 1.9 only (1.5 is
    # not above).
    timing = loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=1e6)
    _check(timing, {'control_rate_hz': 800.0, 'period_jitter_p99_us': 888.0, 'overruns': 1,
                    **LATENCY})


def test_loop_timing_against_the_median_period():
    # median of 0.8, 0.8, 1.5, 1.9 ms = 1.15 ms; |period - 1.15| = 350, 350, 750, 350 us:
    # p99 = 350 + 0.97 * 400 = 738; overruns above 1.725 ms: 1.9 only
    expected = {'control_rate_hz': 800.0, 'period_jitter_p99_us': 738.0, 'overruns': 1,
                **LATENCY}
    _check(loop_timing(SENT, ARRIVALS, STAMPS), expected)
    _check(loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=0), expected)   # 0: no nominal


def test_loop_timing_counts_overruns_against_1_5_nominal():
    # against 0.5 ms: 1.5 and 1.9 ms are above 0.75 ms, 0.8 ms is too: 4 overruns
    assert loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=5e5)['overruns'] == 4
    # against 1.2 ms: only 1.9 ms is above 1.8 ms
    assert loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=1.2e6)['overruns'] == 1
    # against 1.0 ms the 1.5 ms period is exactly 1.5 nominal: not an overrun
    assert loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=1e6)['overruns'] == 1
    assert loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=7e5)['overruns'] == 2


def test_loop_timing_latency_runs_to_the_commands_arrival():
    # each kept command arrives 10, 20, 30, 40, 50 us after it was sent (the dropped ones
    # 999 us): latencies 210, 620, 730, 1290, 150; sorted 150, 210, 620, 730, 1290:
    # p50 = 620, p99 = 730 + 0.96 * 560 = 1267.6
    delay = np.array([999, 10, 20, 30, 40, 50, 999]) * 1000
    timing = loop_timing(SENT, ARRIVALS, STAMPS, nominal_ns=1e6, command_arrivals=SENT + delay)
    _check(timing, {'control_rate_hz': 800.0, 'period_jitter_p99_us': 888.0, 'overruns': 1,
                    'latency_p50_us': 620.0, 'latency_p99_us': 1267.6})


def test_loop_timing_takes_whole_nanoseconds():
    # float times are truncated to whole ns: + 0.5 ns changes nothing (as floats, the
    # commands at 10 and 15 ms would fall outside the span or the latencies move by 0.5 ns)
    timing = loop_timing(SENT + 0.5, ARRIVALS + 0.5, STAMPS + 0.5, nominal_ns=1e6,
                         command_arrivals=SENT + 0.5)
    _check(timing, {'control_rate_hz': 800.0, 'period_jitter_p99_us': 888.0, 'overruns': 1,
                    **LATENCY})
    for array in ('sent', 'arrivals', 'stamps', 'command_arrivals'):
        times = {'sent': SENT, 'arrivals': ARRIVALS, 'stamps': STAMPS, 'command_arrivals': SENT}
        times[array] = times[array] + 0.75
        timing = loop_timing(times['sent'], times['arrivals'], times['stamps'], nominal_ns=1e6,
                             command_arrivals=times['command_arrivals'])
        _check(timing, {'control_rate_hz': 800.0, 'period_jitter_p99_us': 888.0,
                        'overruns': 1, **LATENCY})


def test_loop_timing_leaves_out_a_state_with_no_command_after_it():
    # the state arriving at 3 ms comes after the last command (2.5 ms): no latency for it;
    # states 1 and 2 ms (stamps 0.8, 1.9 ms) are answered at 1 and 2 ms: 200 and 100 us
    timing = loop_timing(np.array([1000, 1500, 2000, 2500]) * 1000, np.array([1, 2, 3]) * MS,
                         np.array([800, 1900, 2900]) * 1000, nominal_ns=5e5)
    _check(timing, {'control_rate_hz': 2000.0, 'period_jitter_p99_us': 0.0, 'overruns': 0,
                    'latency_p50_us': 150.0, 'latency_p99_us': 199.0})


def test_loop_timing_with_the_fewest_commands_and_states():
    # 2 states (1 and 3 ms) and 3 commands in their span (0 and 3.5 ms are outside it):
    # 2 periods in 2 ms = 1000 Hz
    timing = loop_timing(np.array([0, 1000, 2000, 3000, 3500]) * 1000, np.array([1, 3]) * MS,
                         np.array([900, 2800]) * 1000)
    _check(timing, {'control_rate_hz': 1000.0, 'period_jitter_p99_us': 0.0, 'overruns': 0,
                    'latency_p50_us': 150.0, 'latency_p99_us': 199.0})


def test_loop_timing_of_a_1_ns_period():
    # periods of 1 ns (1 GHz): the figures are still given; latencies 0 and 1 ns
    timing = loop_timing(np.array([0, 1, 2, 3]), np.array([0, 3]), np.array([0, 2]))
    _check(timing, {'control_rate_hz': 1e9, 'period_jitter_p99_us': 0.0, 'overruns': 0,
                    'latency_p50_us': 0.0005, 'latency_p99_us': 0.00099})


@pytest.mark.parametrize('sent,arrivals,nominal', [
    ([1, 2], [1, 2, 3], None),                  # 2 commands
    ([0, 1, 2, 5, 6], [1, 2, 3], None),         # 2 commands within the states' span
    ([1, 2, 3, 4, 5], [3], None),               # 1 state
    ([1, 2, 3, 4, 5], [], None),                # no state
    ([], [1, 2], None),
    ([0, 0, 0, 10], [0, 10], None),             # median period 0
    ([0, 10, 20, 30], [0, 30], -5.0),           # a negative nominal period
])
def test_loop_timing_is_none_with_too_few_commands_or_no_period(sent, arrivals, nominal):
    stamps = np.zeros(len(arrivals), dtype=np.int64)
    assert loop_timing(np.array(sent, dtype=np.int64), np.array(arrivals, dtype=np.int64),
                       stamps, nominal_ns=nominal) is None
