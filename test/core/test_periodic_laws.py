"""
Memory laws of EQUATIONS.md section 4, worked out by hand a few samples at a time.

The periodic law: mu_n = R_n - P s E on the grid t_n = n w, R_n = mu_{n-N}; the state law:
mu_c = R_c - P s E on a table over position.  Every state below is built so that the
increment -P s E of a sample is a chosen number d (s = +1), so the memory is a running sum
of the d's that can be written out in the test.
"""

from __future__ import annotations

import re

from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.params import validate_section
import pytest

DT = 1e-3
GAIN = 100.0
ZERO_REF = ([0.0], [0.0], [0.0])


def _params(**values):
    values.setdefault('joints', ['j0'])
    values.setdefault('gain_P', GAIN)
    return validate_section('estimator', values)


def _periodic(size=10, **values):
    """Periodic law with T = size ms at 1 kHz: N = size cells of w = 1 ms."""
    values.setdefault('period_T', size * DT)
    return make_estimator(_params(law='periodic', **values))


def _state(d, v=0.5, push=None):
    """
    Return (x, v, ref) with ref = 0 except xd'': E = -d / P, so -P s E = d (s = +1).

    With ``push`` the reference acceleration is chosen so that the sliding-surface push
    m(-alpha E - lambda e_v + xd'') (alpha = lambda = 10, m = 1) is that number.
    """
    e_big = -d / GAIN
    x = (e_big - v) / 10.0                      # E = v + lambda x
    acc = 0.0 if push is None else push + 10.0 * e_big + 10.0 * v
    return [x], [v], ([0.0], [0.0], [acc])


def _sample(est, t, d, u=0.0, push=None):
    x, v, ref = _state(d, push=push)
    return est.update(t=t, dt=DT, x=x, v=v, u=[u], ref=ref)[0]


def _fill(est, ds, start=0, step=DT):
    """Feed on-grid samples at (start + n) steps with the increments ``ds``; return khat."""
    return [_sample(est, (start + n) * step, d) for n, d in enumerate(ds)]


# -- periodic law: the grid ---------------------------------------------------------------

def test_first_sample_between_grid_points_writes_its_grid_point():
    """A first sample at 3.5 ms covers g = 3 only, with its own s E (no previous sample)."""
    est = _periodic()
    assert _sample(est, 3.5 * DT, 2.0) == pytest.approx(2.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([0.0, 0.0, 0.0, 2.0] + [0.0] * 6, rel=1e-12)


def test_a_period_of_one_step_has_one_cell():
    """T = 1 ms at 1 kHz: N = 1, so khat_n = khat_{n-1} + d_n in a single cell."""
    est = _periodic(size=1)
    assert [len(row) for row in est.memory] == [1]
    assert _fill(est, [1.0, 2.0, 4.0]) == pytest.approx([1.0, 3.0, 7.0], rel=1e-12)
    assert est.memory == [[pytest.approx(7.0, rel=1e-12)]]
    # T = 0.4 ms rounds to no step at all: still one cell
    assert len(_periodic(period_T=0.4 * DT).memory[0]) == 1


@pytest.mark.parametrize('size,filtered', [(2, False), (3, True)])
def test_memory_filter_needs_three_cells(size, filtered):
    """With memory_filter, N = 2 reads mu_{n-N} unfiltered; N = 3 filters [1/4 1/2 1/4]."""
    est = _periodic(size=size, memory_filter=True)
    d = [1.0, 3.0, 7.0, 2.0, 5.0, 11.0, 4.0, 6.0]
    khat = _fill(est, d)

    def old(j):
        return khat[j] if j >= 0 else 0.0

    for n in range(len(d)):
        m = n - size
        recalled = 0.25 * old(m - 1) + 0.5 * old(m) + 0.25 * old(m + 1) if filtered \
            else old(m)
        assert khat[n] == pytest.approx(recalled + d[n], rel=1e-12), n


def test_samples_off_and_on_the_grid_recall_the_right_grid_points():
    """
    Memory mu_n = 10 n (n = 0..9), then 1 added on 10..13 ms: mu = [1, 11, 21, 31, 40, ..].

    An early sample at 13.4 ms reaches no new grid point: khat = 0.6 R_13 + 0.4 R_14 + d
    with R_13 = mu_3 = 30, R_14 = mu_4 = 40; a duplicate of 13 ms returns R_13 + d.
    """
    est = _periodic()
    _fill(est, [10.0 * n for n in range(10)])
    assert _fill(est, [1.0] * 4, start=10) == pytest.approx([1.0, 11.0, 21.0, 31.0],
                                                            rel=1e-12)
    assert _sample(est, 13.4 * DT, 2.0) == pytest.approx(0.6 * 30.0 + 0.4 * 40.0 + 2.0,
                                                         rel=1e-12)
    assert _sample(est, 13 * DT, 3.0) == pytest.approx(30.0 + 3.0, rel=1e-12)
    # 0.1 ns past 13 ms is on the grid point (within 1e-6 w): no share of R_14
    assert _sample(est, 13 * DT + 1e-10, 3.0) == pytest.approx(30.0 + 3.0, rel=1e-13)
    assert est.memory[0][3:5] == pytest.approx([31.0, 40.0], rel=1e-12)   # written once


def test_a_sample_just_before_a_grid_point_is_on_it():
    """0.1 ns before 14 ms is grid point 14: it is written, and khat is mu_14."""
    est = _periodic()
    _fill(est, [10.0 * n for n in range(10)])
    _fill(est, [1.0] * 4, start=10)
    assert _sample(est, 14 * DT - 1e-10, 5.0) == pytest.approx(40.0 + 5.0, rel=1e-12)
    assert est.memory[0][4] == pytest.approx(45.0, rel=1e-12)


def test_on_grid_tolerance_is_inclusive():
    """|t / w - g| = 1e-6 exactly (w = 1 s, t = 1e-6 s after a restart) is on grid point 0."""
    est = _periodic(period_T=10.0, rate_hz=1.0)
    assert est.memory[0] == [0.0] * 10
    _fill(est, [100.0 * n for n in range(10)], step=1.0)
    assert est.memory[0] == pytest.approx([100.0 * n for n in range(10)], rel=1e-12)
    est.restart()
    # grid point 0 again: R_0 is the latest value of cell 0 (0), no share of cell 1 (100)
    assert _sample(est, 1e-6, 5.0) == pytest.approx(5.0, rel=1e-13)


def test_a_gap_longer_than_a_period_writes_one_period_of_grid_points():
    """
    From 4 ms (d = 1) to 20 ms (d = 5): only grid points 11..20 are written, d interpolated.

    theta_n = (n - 4) / 16, so point n gets R_n + 1 + 4 theta_n, with R_n = mu_{n-10}: 1 for
    cells 1..4 and 0 (never written) for 5..9; point 20 is on the sample: R_20 = mu_0 = 1.
    """
    est = _periodic()
    _fill(est, [1.0] * 5)
    assert _sample(est, 20 * DT, 5.0) == pytest.approx(1.0 + 5.0, rel=1e-12)

    def inc(n):
        return 1.0 + 4.0 * (n - 4) / 16.0

    want = [6.0] + [1.0 + inc(n) for n in range(11, 15)] + [inc(n) for n in range(15, 20)]
    assert est.memory[0] == pytest.approx(want, rel=1e-12)


# -- periodic law: restart and retune -------------------------------------------------------

def test_restart_takes_no_step_from_the_last_sample():
    """
    After restart the grid points up to the next sample get its own s E, not interpolated.

    1 in cells 0..4 (0..4 ms); restart; 7 ms with d = 5: points 5, 6, 7 get 0 + 5.  The next
    sample (9 ms, d = 2) steps from 7 ms again: point 8 gets (5 + 2) / 2.
    """
    est = _periodic()
    _fill(est, [1.0] * 5)
    est.restart()
    assert _sample(est, 7 * DT, 5.0) == pytest.approx(5.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([1.0] * 5 + [5.0] * 3 + [0.0] * 2, rel=1e-12)
    assert _sample(est, 9 * DT, 2.0) == pytest.approx(2.0, rel=1e-12)
    assert est.memory[0][8:] == pytest.approx([3.5, 2.0], rel=1e-12)


def test_restart_to_an_earlier_time_rewrites_from_the_latest_memory():
    """Restart, then t = 2 ms again: point 2 recalls its latest value (1): khat = 1 + 3."""
    est = _periodic()
    _fill(est, [1.0] * 5)
    est.restart()
    assert _sample(est, 2 * DT, 3.0) == pytest.approx(4.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([1.0, 1.0, 4.0, 1.0, 1.0] + [0.0] * 5, rel=1e-12)
    # a restart before any sample changes nothing
    fresh = _periodic()
    fresh.restart()
    assert _sample(fresh, 2 * DT, 3.0) == pytest.approx(3.0, rel=1e-12)


def test_retune_keeps_the_memory_on_the_same_grid():
    est = _periodic()
    _fill(est, [1.0, 2.0, 3.0])
    est.retune(_params(law='periodic', period_T=10 * DT, gain_P=50.0))
    assert est.gain == 50.0
    assert est.memory[0] == pytest.approx([1.0, 2.0, 3.0] + [0.0] * 7, rel=1e-12)
    # and the law goes on from 2 ms: 3 ms adds -P s E = 0.5 d with the new gain
    assert _sample(est, 3 * DT, 4.0) == pytest.approx(2.0, rel=1e-12)


def test_retune_to_a_new_grid_restarts_from_the_estimate():
    """A new period: every cell of the new grid holds the current estimate (3)."""
    est = _periodic()
    _fill(est, [1.0, 2.0, 3.0])
    est.retune(_params(law='periodic', period_T=5 * DT))
    assert est.memory[0] == pytest.approx([3.0] * 5, rel=1e-12)
    # the next sample is a first sample: only its own grid point (7 -> cell 2)
    assert _sample(est, 7.5 * DT, 1.0) == pytest.approx(3.0 + 1.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([3.0, 3.0, 4.0, 3.0, 3.0], rel=1e-12)


# -- periodic law: projection and anti-windup -----------------------------------------------

def test_projection_clips_the_estimate_between_grid_points():
    est = _periodic(memory_projection=True, khat_max=[10.0])
    assert _sample(est, 0.0, 1.0) == pytest.approx(1.0)
    # 0.5 ms: no new grid point; 0.5 R_0 + 0.5 R_1 + d = 0 + 50 -> 10, and -50 -> 0
    assert _sample(est, 0.5 * DT, 50.0) == 10.0
    assert _sample(est, 0.6 * DT, -50.0) == 0.0


def test_periodic_law_holds_an_update_that_would_saturate_the_command():
    """
    An increment of 100 from R = 0 with a push of 5 would command 105 > 100 = effort_limit.

    The law holds (khat = R = 0, held) instead; with a limit of 200 it learns (khat = 100).
    """
    est = _periodic(effort_limit=[100.0])
    assert _sample(est, 0.0, 100.0, push=5.0) == 0.0
    assert est.held == [True] and est.memory[0][0] == 0.0
    free = _periodic(effort_limit=[200.0])
    assert _sample(free, 0.0, 100.0, push=5.0) == pytest.approx(100.0, rel=1e-12)
    assert free.held == [False]


def test_anti_windup_checks_the_law_at_the_sample_time():
    """
    Between grid points the check uses the interpolated recall: 0.5 (0) + 0.5 (1000) = 500.

    Command 500 + 100 + 5 > 300: held, khat = 500.  (R_13 alone, 0, would give 105.)
    """
    est = _periodic()
    _fill(est, [0.0] * 4 + [1000.0] + [0.0] * 5)
    _fill(est, [0.0] * 4, start=10)
    est.retune(_params(law='periodic', period_T=10 * DT, effort_limit=[300.0]))
    assert _sample(est, 13.5 * DT, 100.0, push=5.0) == pytest.approx(500.0, rel=1e-12)
    assert est.held == [True]


# -- state-periodic law ---------------------------------------------------------------------

def _state_law(**values):
    values.setdefault('position_period', 1.0)
    values.setdefault('cell_size', 0.1)
    return make_estimator(_params(law='state_periodic', **values))


def _at(est, x, d, push=None):
    """Feed a sample at position x (moving, s = +1) whose increment -P s E is d."""
    e_big, v = -d / GAIN, 2.0
    acc = 0.0 if push is None else push + 10.0 * e_big + 10.0 * v
    ref = ([x - (e_big - v) / 10.0], [0.0], [acc])       # E = v + lambda (x - xd)
    return est.update(t=0.0, dt=DT, x=[x], v=[v], u=[0.0], ref=ref)[0]


def test_state_law_first_sample_writes_its_cell_only():
    est = _state_law()
    assert _at(est, 0.55, 3.0) == pytest.approx(3.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([0.0] * 5 + [3.0] + [0.0] * 4, abs=1e-12)


def test_state_law_crossing_from_cell_zero():
    """From cell 0 (d = 1) to cell 3 (d = 4): cells 1, 2 get 1 + 3 j / 3 = 2, 3."""
    est = _state_law()
    _at(est, 0.05, 1.0)
    assert _at(est, 0.35, 4.0) == pytest.approx(4.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([1.0, 2.0, 3.0, 4.0] + [0.0] * 6, rel=1e-12)


@pytest.mark.parametrize('period', [1.0, 0.0])
def test_state_law_backward_crossing(period):
    """From x = 0.55 (cell 5, d = 1) back to 0.21 (cell 2, d = 4): cells 4, 3 get 2, 3."""
    est = _state_law(position_period=period, position_min=0.0, position_max=1.0)
    _at(est, 0.55, 1.0)
    assert _at(est, 0.21, 4.0) == pytest.approx(4.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([0.0, 0.0, 4.0, 3.0, 2.0, 1.0] + [0.0] * 4,
                                          rel=1e-12, abs=1e-12)


def test_plain_table_forward_crossing():
    """Plain table: from x = 0.25 (cell 2, d = 1) to 0.55 (cell 5, d = 4): cells 3, 4 = 2, 3."""
    est = _state_law(position_period=0.0, position_min=0.0, position_max=1.0)
    _at(est, 0.25, 1.0)
    _at(est, 0.55, 4.0)
    assert est.memory[0] == pytest.approx([0.0, 0.0, 1.0, 2.0, 3.0, 4.0] + [0.0] * 4,
                                          rel=1e-12, abs=1e-12)


def test_state_law_crosses_the_short_last_cell_of_the_period():
    """
    Period 1 in cells of 0.3: cells [0, .3) [.3, .6) [.6, .9) [.9, 1).

    From 0.85 (cell 2, d = 1) to 1.05 (cell 0, d = 5) the move crosses cell 3 (0.1 wide):
    it gets 1 + 4 / 2 = 3, though the move is shorter than one cell_size.
    """
    est = _state_law(cell_size=0.3)
    assert len(est.memory[0]) == 4
    _at(est, 0.85, 1.0)
    _at(est, 1.05, 5.0)
    assert est.memory[0] == pytest.approx([5.0, 0.0, 1.0, 3.0], rel=1e-9)


def test_state_law_projection_clips_crossed_cells():
    est = _state_law(memory_projection=True, khat_max=[3.0])
    _at(est, 0.25, 1.0)
    assert _at(est, 0.65, 5.0) == 3.0
    # crossed cells 3, 4, 5 would get 2, 3, 4
    assert est.memory[0] == pytest.approx([0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 0.0, 0.0, 0.0],
                                          rel=1e-12, abs=1e-12)


def test_state_law_restart_fills_no_crossed_cells_and_takes_a_new_snapshot():
    est = _state_law()
    _at(est, 0.25, 1.0)
    est.restart()
    assert _at(est, 0.65, 5.0) == pytest.approx(5.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
                                          rel=1e-12, abs=1e-12)
    # the same cell after a restart recalls its latest value, not the pass-entry snapshot
    same = _state_law()
    _at(same, 0.25, 1.0)
    assert _at(same, 0.27, 2.0) == pytest.approx(2.0, rel=1e-12)    # snapshot 0
    same.restart()
    assert _at(same, 0.28, 2.0) == pytest.approx(2.0 + 2.0, rel=1e-12)


def test_state_table_sizes_and_the_empty_range():
    assert len(_state_law(cell_size=2.0).memory[0]) == 1
    with pytest.raises(ValueError,
                       match='^' + re.escape('estimator.position_max must be above '
                                             'position_min') + '$'):
        _state_law(position_period=0.0, position_min=1.0, position_max=1.0)


def test_state_law_retune_keeps_or_reallocates_the_table():
    est = _state_law()
    _at(est, 0.25, 1.0)
    _at(est, 0.35, 2.0)
    est.retune(_params(law='state_periodic', position_period=1.0, cell_size=0.1,
                       gain_P=50.0))
    assert est.memory[0] == pytest.approx([0.0, 0.0, 1.0, 2.0] + [0.0] * 6, rel=1e-12)
    est.retune(_params(law='state_periodic', position_period=1.0, cell_size=0.2))
    assert est.memory[0] == pytest.approx([2.0] * 5, rel=1e-12)


def test_state_law_after_a_retune_that_re_maps_the_table():
    """
    Same number of cells, shifted range: a move against the new index order crosses nothing.

    [0, 1] -> [0.5, 1.5]: x = 0.85 was cell 8 and is cell 3.  Moving on to 1.25 (cell 7,
    below 8) writes cell 7 only; staying at 0.85 (dx = 0) writes cell 3 only.
    """
    def law():
        est = _state_law(position_period=0.0, position_min=0.0, position_max=1.0)
        _at(est, 0.85, 1.0)
        est.retune(_params(law='state_periodic', position_period=0.0, cell_size=0.1,
                           position_min=0.5, position_max=1.5))
        return est

    est = law()
    assert _at(est, 1.25, 4.0) == pytest.approx(4.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([0.0] * 7 + [4.0, 1.0, 0.0], rel=1e-12, abs=1e-12)
    est = law()
    assert _at(est, 0.85, 4.0) == pytest.approx(4.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([0.0] * 3 + [4.0] + [0.0] * 4 + [1.0, 0.0],
                                          rel=1e-12, abs=1e-12)


def test_a_re_mapped_table_with_a_short_cell_steps_one_cell_more():
    """
    Cells of 0.3 over a span of 1 (the last 0.1 wide): |dx| / cell + 2 cells at most.

    x = 0.05 is cell 0 of [0, 1] and cell 3 of [-0.9, 0.1]: dx = 0 after the retune bounds
    the crossing to 2, so only cell 2 is crossed, with (1 + 5) / 2.
    """
    est = _state_law(position_period=0.0, position_min=0.0, position_max=1.0, cell_size=0.3)
    _at(est, 0.05, 1.0)
    est.retune(_params(law='state_periodic', position_period=0.0, cell_size=0.3,
                       position_min=-0.9, position_max=0.1))
    assert _at(est, 0.05, 5.0) == pytest.approx(5.0, rel=1e-12)
    assert est.memory[0] == pytest.approx([1.0, 0.0, 3.0, 5.0], rel=1e-9, abs=1e-12)


def test_state_law_holds_an_update_that_would_saturate_the_command():
    """An increment of 100 from 0 with a push of 5 would command 105 > 100: held."""
    est = _state_law(effort_limit=[100.0])
    assert _at(est, 0.35, 100.0, push=5.0) == 0.0
    assert est.held == [True] and est.memory[0][3] == 0.0


def test_state_law_saturation_check_uses_what_a_re_entered_cell_recalls():
    """
    Re-entering cell 3 (50 written on the last pass) recalls 50: 50 + 100 + 5 > 130, held.

    (The pass-entry snapshot of the first pass, 0, would give 105 and learn.)
    """
    est = _state_law()
    _at(est, 0.35, 50.0)
    _at(est, 0.45, 0.0)
    est.retune(_params(law='state_periodic', position_period=1.0, cell_size=0.1,
                       effort_limit=[130.0]))
    assert _at(est, 0.35, 100.0, push=5.0) == pytest.approx(50.0, rel=1e-12)
    assert est.held == [True]
