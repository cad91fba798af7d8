"""metrics.json (docs/CONTRACTS.md): keys, null rules and definitions on synthetic traces."""

from __future__ import annotations

import json
import math
import warnings

from adaptive_friction_ros.core.metrics import (
    compute_metrics, rms, settling_time, steady_state_error)
from adaptive_friction_ros.core.trace import FIELDS, Trace
import numpy as np
import pytest

KEYS = {'scenario', 'source', 'mode', 'duration_s', 'dt_s', 'joints', 'rms_error',
        'rms_error_second_half', 'max_abs_error_last_period', 'steady_state_error',
        'khat_final', 'kc_final', 'khat_settling_time_s', 'effort_rms', 'reversals_per_s',
        'friction_reversals_per_s', 'effort_hf_rms'}
PER_JOINT = KEYS - {'scenario', 'source', 'mode', 'duration_s', 'dt_s', 'joints'}


def _trace(t, *, x, xd, khat, kc, u=None, v=None, shape='square', period=2.0):
    n = x.shape[1]
    zeros = np.zeros_like(x)
    arrays = {'x': x, 'v': zeros if v is None else v, 'xd': xd, 'vd': zeros, 'ad': zeros,
              'khat': khat, 'kc': kc, 'u': zeros if u is None else u}
    assert set(arrays) == set(FIELDS)
    ref = {'shape': [shape] * n, 'period': [period] * n, 'amplitude': [1.0] * n,
           'offset': [0.0] * n}
    return Trace(scenario='synthetic', joints=[f'j{i}' for i in range(n)], dt=float(t[1] - t[0]),
                 t=t, meta={'reference': ref}, **arrays)


def test_settling_time_definition():
    t = np.arange(0.0, 1.0, 0.01)
    kc = np.full_like(t, 50.0)
    khat = np.zeros_like(t)
    khat[t >= 0.2] = 49.0          # inside the 5 % band (47.5 .. 52.5) ...
    khat[(t >= 0.5) & (t < 0.6)] = 47.0   # ... leaves it once ...
    assert settling_time(t, khat, kc) == pytest.approx(0.6)   # ... and stays in from 0.6
    assert settling_time(t, np.full_like(t, 50.0), kc) == 0.0  # in the band from the start
    khat[-1] = 40.0
    assert settling_time(t, khat, kc) is None                  # not settled at the end
    assert settling_time(t, np.full_like(t, 52.5), kc) == 0.0  # the band is inclusive


def test_steady_state_error_uses_the_last_10_percent_of_each_half_period():
    dt = 0.001
    t = np.arange(0, 4000) * dt                 # 4 s, half period 1 s
    err = np.ones_like(t)                      # large error while moving ...
    phase = np.mod(t + 1e-12, 1.0)
    err[phase >= 0.9] = 0.25                   # ... 0.25 over the last 10 % of each half
    assert steady_state_error(t, err, 1.0, dt) == pytest.approx(0.25)
    # every half period counts, the last one too (samples 3.000 .. 3.999 cover [3, 4))
    err[(phase >= 0.9) & (t >= 3.0)] = 0.65
    assert steady_state_error(t, err, 1.0, dt) == pytest.approx((3 * 0.25 + 0.65) / 4)
    # a cut-off last half period ([3, 3.5)) does not count
    cut = t < 3.5
    assert steady_state_error(t[cut], err[cut], 1.0, dt) == pytest.approx(0.25)
    assert steady_state_error(t, err, 0.0, dt) is None


def test_metrics_keys_values_and_null_rules():
    dt = 0.001
    t = np.arange(0, 4000) * dt
    xd = np.where(np.mod(t, 2.0) < 1.0, 1.0, -1.0)[:, None].repeat(2, axis=1)
    e = np.stack([0.1 * np.ones_like(t), 0.02 * np.sin(2 * np.pi * t)], axis=1)
    x = xd + e
    khat = np.stack([np.where(t >= 1.5, 50.0, 0.0), np.zeros_like(t)], axis=1)
    kc = np.array([[50.0, 100.0]]).repeat(t.size, axis=0)
    u = np.stack([np.full_like(t, 3.0), np.full_like(t, -4.0)], axis=1)
    v = np.stack([np.sin(2 * np.pi * 5.0 * t + 0.1), np.ones_like(t)], axis=1)
    tr = _trace(t, x=x, xd=xd, khat=khat, kc=kc, u=u, v=v)
    m = compute_metrics(tr, source='offline', mode='offline')
    assert set(m) == KEYS
    assert m['scenario'] == 'synthetic' and m['source'] == 'offline' and m['mode'] == 'offline'
    assert m['duration_s'] == pytest.approx(4.0) and m['dt_s'] == dt
    assert m['joints'] == ['j0', 'j1']
    for key in PER_JOINT:
        assert len(m[key]) == 2, key
    assert m['rms_error'] == [pytest.approx(0.1), pytest.approx(0.02 / math.sqrt(2), rel=1e-9)]
    assert m['rms_error_second_half'][0] == pytest.approx(0.1)
    assert m['max_abs_error_last_period'] == [pytest.approx(0.1), pytest.approx(0.02, rel=1e-6)]
    assert m['steady_state_error'][0] == pytest.approx(0.1)
    assert m['khat_final'] == [50.0, 0.0] and m['kc_final'] == [50.0, 100.0]
    assert m['khat_settling_time_s'] == [pytest.approx(1.5), None]
    assert m['effort_rms'] == [pytest.approx(3.0), pytest.approx(4.0)]
    # 5 Hz sine: 10 sign changes per second; constant sign: none
    assert m['reversals_per_s'] == [pytest.approx(10.0), 0.0]
    assert 'timing' not in m
    json.dumps(m, allow_nan=False)   # strict JSON
    timed = compute_metrics(tr, source='launcher', mode='realtime',
                            timing={'control_rate_hz': 999.0})
    assert timed['timing'] == {'control_rate_hz': 999.0} and timed['mode'] == 'realtime'


def test_steady_state_error_is_null_without_a_square_wave():
    t = np.arange(0, 2000) * 0.001
    x = np.sin(np.pi * t)[:, None]
    tr = _trace(t, x=x, xd=np.zeros_like(x), khat=np.zeros_like(x),
                kc=np.full_like(x, 5.0), shape='sine')
    m = compute_metrics(tr, source='bag', mode='lockstep')
    assert m['steady_state_error'] == [None]
    assert m['khat_settling_time_s'] == [None]


def test_non_finite_values_become_null():
    t = np.arange(0, 100) * 0.01
    x = np.zeros((100, 1))
    khat = np.zeros((100, 1))
    khat[-1, 0] = np.nan
    tr = _trace(t, x=x, xd=x, khat=khat, kc=np.full_like(x, 5.0))
    m = compute_metrics(tr, source='offline', mode='offline')
    assert m['khat_final'] == [None]
    assert rms(np.array([])) != rms(np.array([]))  # nan for an empty window


def _sum_squares(a: int, b: int) -> int:
    """Return a^2 + (a+1)^2 + ... + b^2 by the closed form n (n + 1) (2n + 1) / 6."""
    def upto(n: int) -> int:
        return n * (n + 1) * (2 * n + 1) // 6
    return upto(b) - upto(a - 1)


def test_error_metrics_on_a_ramp_with_an_early_spike_worked_by_hand():
    # e(t_k) = t_k = k dt on 4 s at 1 ms (sine reference, period 2 s), except one sample
    # of -100 at t = 0.5 s: inside the run and its first half, outside its last period
    dt, n_rows = 0.001, 4000
    k = np.arange(n_rows)
    t = k * dt
    e = t.copy()
    e[500] = -100.0
    one = np.ones((n_rows, 1))
    u = np.where(k % 2 == 0, 3.0, -1.0)[:, None]       # |u| is not constant
    trace = _trace(t, x=e[:, None], xd=0 * one, khat=50 * one, kc=50 * one, u=u,
                   shape='sine', period=2.0)
    m = compute_metrics(trace, source='offline', mode='offline')
    whole = (_sum_squares(0, n_rows - 1) * dt ** 2 - 0.5 ** 2 + 100.0 ** 2) / n_rows
    assert m['rms_error'][0] == pytest.approx(math.sqrt(whole), rel=1e-12)
    # the second half is [2, 4) s: rows 2000 .. 3999, the spike is not in it
    second = _sum_squares(2000, 3999) * dt ** 2 / 2000
    assert m['rms_error_second_half'][0] == pytest.approx(math.sqrt(second), rel=1e-12)
    # the last period is [2, 4) s too: its largest |e| is the last sample, not the spike
    assert m['max_abs_error_last_period'][0] == pytest.approx(3.999, rel=1e-12)
    # RMS of +3 / -1 alternating is sqrt(5), not the mean |u| of 2
    assert m['effort_rms'][0] == pytest.approx(math.sqrt(5.0), rel=1e-12)
    assert m['steady_state_error'] == [None]           # not a square wave
    assert m['duration_s'] == pytest.approx(4.0)


def test_last_period_follows_the_reference_period():
    # with a 1 s period the last period is [3, 4) s: its max |e| is 3.999 still, and a
    # spike at 3.2 s (inside it) is found; at 2.5 s (outside it) it is not
    dt, n_rows = 0.001, 4000
    t = np.arange(n_rows) * dt
    one = np.ones((n_rows, 1))
    for where, want in ((3200, 42.0), (2500, 3.999)):
        e = 0.001 * t
        e[-1] = 3.999
        e[where] = 42.0
        trace = _trace(t, x=e[:, None], xd=0 * one, khat=one, kc=one, shape='sine',
                       period=1.0)
        got = compute_metrics(trace, source='offline', mode='offline')
        assert got['max_abs_error_last_period'][0] == pytest.approx(want), where


def _short(t, e, *, dt, v=None, kc=None, ref=None):
    """Return a one-joint trace of error ``e`` (x = e, xd = 0) on the rows ``t``."""
    t = np.asarray(t, dtype=float)
    col = np.asarray(e, dtype=float).reshape(-1, 1)
    zeros = np.zeros_like(col)
    return Trace(scenario='short', joints=['j'], dt=dt, t=t, x=col, v=zeros if v is None else
                 np.asarray(v, dtype=float).reshape(-1, 1), xd=zeros, vd=zeros, ad=zeros,
                 khat=zeros, kc=zeros if kc is None else np.asarray(kc, float).reshape(-1, 1),
                 u=zeros, meta={} if ref is None else {'reference': ref})


def _sine(period):
    return {'shape': ['sine'], 'period': [period], 'amplitude': [1.0], 'offset': [0.0]}


@pytest.mark.parametrize('ref', [None, {'shape': ['square'], 'period': [2.0]}])
def test_an_empty_trace_has_null_metrics(ref):
    m = compute_metrics(_short([], [], dt=0.001, ref=ref), source='bag', mode='realtime')
    assert m['duration_s'] == 0.0
    for key in PER_JOINT:
        assert m[key] == [None], key
    json.dumps(m, allow_nan=False)


def test_windows_start_from_the_first_row_of_a_run_that_does_not_start_at_zero():
    # rows 5.0, 5.1, ..., 6.9 s: duration 2 s, second half = rows 6.0 .. 6.9 (e = 10 .. 19)
    k = np.arange(20)
    m = compute_metrics(_short(5.0 + 0.1 * k, k, dt=0.1, ref=_sine(0.5)),
                        source='offline', mode='offline')
    assert m['duration_s'] == pytest.approx(2.0, rel=1e-12)
    assert m['rms_error_second_half'] == [pytest.approx(math.sqrt(
        sum(i * i for i in range(10, 20)) / 10), rel=1e-12)]
    # the last period (0.5 s) is rows 6.5 .. 6.9
    assert m['max_abs_error_last_period'] == [pytest.approx(19.0)]


def test_last_period_starts_exactly_one_period_before_the_end_of_the_last_row():
    # period 1 s, rows 0.0 .. 3.9 at 0.1 s: the last period is rows 3.0 .. 3.9; the row at
    # 2.9 s (e = 7) is outside it, the row at 3.0 s (e = 2) inside
    e = np.zeros(40)
    e[29], e[30] = 7.0, -2.0
    m = compute_metrics(_short(0.1 * np.arange(40), e, dt=0.1, ref=_sine(1.0)),
                        source='offline', mode='offline')
    assert m['max_abs_error_last_period'] == [2.0]


@pytest.mark.parametrize('ref', [None, {'shape': ['sine']}, {'shape': ['sine'], 'period': []}])
def test_without_a_reference_period_the_last_period_is_the_whole_run(ref):
    e = np.zeros(30)
    e[0] = -9.0                   # first row; the run is 3 s long, longer than 1 or 2 s
    m = compute_metrics(_short(0.1 * np.arange(30), e, dt=0.1, ref=ref),
                        source='offline', mode='offline')
    assert m['max_abs_error_last_period'] == [9.0]
    assert m['steady_state_error'] == [None]


def test_kc_final_is_the_last_row():
    kc = [50.0, 51.0, 52.0, 53.0]
    m = compute_metrics(_short([0.0, 0.1, 0.2, 0.3], np.zeros(4), dt=0.1, kc=kc),
                        source='offline', mode='offline')
    assert m['kc_final'] == [53.0]


def test_reversals_are_counted_over_the_last_2_s_ignoring_zero_velocity():
    # rows 0.0 .. 4.9 s at 0.1 s: the last 2 s are rows 3.0 .. 4.9.  v = -1 before them, then
    # +1 on 3.0 .. 3.9, 0 at 4.0, -1 on 4.1 .. 4.9: one sign change (the zero is skipped)
    v = np.concatenate([-np.ones(30), np.ones(10), [0.0], -np.ones(9)])
    m = compute_metrics(_short(0.1 * np.arange(50), np.zeros(50), dt=0.1, v=v),
                        source='offline', mode='offline')
    assert m['reversals_per_s'] == [0.5]


@pytest.mark.parametrize('v, want', [
    ([0.0] * 10, 0.0),                                     # at rest throughout: none
    ([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, -0.5, 0.0, 0.0, 0.0], 1.0),   # two moving rows: one
    ([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0),    # one moving row: none
])
def test_reversals_on_a_run_shorter_than_2_s(v, want):
    # 10 rows at 0.1 s: 1 s, so the count is per 1 s
    m = compute_metrics(_short(0.1 * np.arange(10), np.zeros(10), dt=0.1, v=v),
                        source='offline', mode='offline')
    assert m['reversals_per_s'] == [want]


def test_reversals_on_a_half_second_run():
    v = [1.0, 1.0, -1.0, -1.0, -1.0]
    m = compute_metrics(_short(0.1 * np.arange(5), np.zeros(5), dt=0.1, v=v),
                        source='offline', mode='offline')
    assert m['reversals_per_s'] == [pytest.approx(2.0)]     # 1 change in 0.5 s


def _square_rows(n_half, rows_per_half, half_period, tail_rows=0):
    """
    Return rows of ``n_half`` half periods and ``tail_rows`` more, with their |e| and dt.

    |e| = 100 except at phase >= 0.9 of half period k, where it is k + 1 (50 in the tail).
    """
    dt = half_period / rows_per_half
    n = n_half * rows_per_half + tail_rows
    k = np.arange(n)
    t = k * dt
    j, half = k % rows_per_half, k // rows_per_half
    e = np.where(j >= 0.9 * rows_per_half, np.where(half < n_half, half + 1.0, 50.0), 100.0)
    return t, e, dt


def test_steady_state_error_of_a_half_period_other_than_1_s_excludes_an_unfinished_one():
    # half period 0.4 s, 40 rows each: rows 36 .. 39 of each are the last 10 %.  Four whole
    # half periods (|e| = 1, 2, 3, 4 there) and 38 rows of a fifth, unfinished (|e| = 50 at
    # its rows 36, 37): the mean over the whole ones is 2.5
    t, e, dt = _square_rows(4, 40, 0.4, tail_rows=38)
    assert t[-1] + dt < 2.0 - 1e-6
    assert steady_state_error(t, e, 0.4, dt) == pytest.approx(2.5, rel=1e-12)
    # the same rows without dt: the rows are points, the run ends at its last row
    assert steady_state_error(t, e, 0.4) == pytest.approx(2.5, rel=1e-12)


def test_steady_state_error_without_dt_ends_the_run_at_its_last_row():
    # four whole half periods of 1 s at 0.1 s: with dt the last one is complete (2.5), without
    # dt the run ends at 3.9 s and the fourth half period is not (mean of 1, 2, 3)
    t, e, dt = _square_rows(4, 10, 1.0)
    assert steady_state_error(t, e, 1.0, dt) == pytest.approx(2.5, rel=1e-12)
    assert steady_state_error(t, e, 1.0) == pytest.approx(2.0, rel=1e-12)
    # compute_metrics passes the trace's dt
    ref = {'shape': ['square'], 'period': [2.0], 'amplitude': [1.0], 'offset': [0.0]}
    m = compute_metrics(_short(t, e, dt=dt, ref=ref), source='offline', mode='offline')
    assert m['steady_state_error'] == [pytest.approx(2.5, rel=1e-12)]


def test_steady_state_error_counts_a_row_at_exactly_90_percent():
    # phase (t + 1e-9 hp) mod hp / hp is exactly 0.9 for t = 0.9 - 1e-9: inclusive bound
    t = np.array([0.0, 0.5, 0.9 - 1e-9, 0.95])
    e = np.array([100.0, 100.0, 1.0, 3.0])
    assert steady_state_error(t, e, 1.0, 0.05) == pytest.approx(2.0, rel=1e-12)
    # the same rows in a run that stops short of the end: no whole half period, so the
    # last 10 % of the unfinished one stand in
    assert steady_state_error(t, e, 1.0, 0.01) == pytest.approx(2.0, rel=1e-12)
    assert steady_state_error(t[:2], e[:2], 1.0, 0.01) is None   # no row in any last 10 %


def test_steady_state_error_a_run_ending_within_1e_9_half_periods_completes_it():
    # half period 2 s: rows at 1.9 and 3.9 s (phase 0.95), the run ends 1e-9 s short of 4 s
    t, e = np.array([1.9, 3.9]), np.array([1.0, 3.0])
    assert steady_state_error(t, e, 2.0, 0.1 - 1e-9) == pytest.approx(2.0, rel=1e-12)
    assert steady_state_error(t, e, 2.0, 0.1 - 1e-8) == pytest.approx(1.0, rel=1e-12)


def test_steady_state_error_of_a_long_run_does_not_take_a_half_period_start_as_its_end():
    # at 22000 s an absolute slack of 1e-12 s is lost in the rounding of t: the row at the
    # start of half period 10000 (the step, e = 100) must not read as the end of one
    hp = 2.2
    t = np.array([21999.99, 22000.0, 22000.5, 22002.19])
    e = np.array([1.0, 100.0, 100.0, 3.0])
    assert steady_state_error(t, e, hp, 0.01) == pytest.approx(2.0, rel=1e-12)
    assert steady_state_error(t[:2], e[:2], hp) == pytest.approx(1.0, rel=1e-12)


def test_steady_state_error_needs_a_positive_half_period_and_rows():
    t, e, dt = _square_rows(2, 10, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert steady_state_error(t, e, 0.0, dt) is None
        assert steady_state_error(t, e, -1.0, dt) is None
        assert steady_state_error(np.array([]), np.array([]), 1.0, dt) is None


def test_steady_state_error_slack_is_1e_9_half_periods():
    # half period 2 s: a row 1e-9 s before 1.8 s is within 1e-9 hp (2e-9 s) of the last 10 %
    t, e = np.array([0.0, 1.8 - 1e-9, 1.9]), np.array([100.0, 1.0, 3.0])
    assert steady_state_error(t, e, 2.0, 0.1) == pytest.approx(2.0, rel=1e-12)
    # half period 0.5 s: 1e-9 s before 0.45 s is more than 1e-9 hp (5e-10 s) early
    t = np.array([0.0, 0.45 - 1e-9, 0.475])
    assert steady_state_error(t, e, 0.5, 0.025) == pytest.approx(3.0, rel=1e-12)
    # at 90 % of the third half period of 0.4 s (1.16 s), 1e-9 hp early: still counts
    t, e = np.array([1.1599999996, 1.18]), np.array([1.0, 3.0])
    assert steady_state_error(t, e, 0.4, 0.02) == pytest.approx(2.0, rel=1e-12)


def test_rms_of_an_empty_window_is_nan_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert math.isnan(rms(np.array([])))
    assert rms(np.array([3.0, -4.0])) == pytest.approx(math.sqrt(12.5), rel=1e-15)
