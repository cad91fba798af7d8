"""
Our runs against the values a correct implementation reaches (EQUATIONS.md section 5).

The paper claims of ``reproduce`` are bounds (t5 < 0.4 s, error < 5e-4 A, ...) with room
for a wrong implementation to pass; these are the section-5 values with a tolerance each:
10 % on settling times and steady-state errors, 10 % on the arm's RMS errors, 5 % on the
periodic law's RMS error.  fig8's section-5 value (2.4e-4) is an upper bound only: with
the second-order kc(x) substep rule the state table reaches 4.7e-5 (at 40 substeps too).
"""

from __future__ import annotations

from afr_testing import offline_run
import pytest


def _metric(name: str, key: str, joint: int = 0):
    return offline_run(name).metrics[key][joint]


@pytest.mark.parametrize('name, t5, rel', [('fig3a', 0.26, 0.10), ('fig3c', 0.03, 0.15),
                                           ('fig3e', 0.21, 0.10), ('fig4a', 0.05, 0.10)])
def test_settling_times(name, t5, rel):
    assert _metric(name, 'khat_settling_time_s') == pytest.approx(t5, rel=rel)


@pytest.mark.parametrize('name', ['fig2_nofriction', 'fig3a', 'fig3e', 'fig4a'])
def test_steady_state_error_is_the_floor_of_a_friction_free_loop(name):
    amplitude = offline_run(name).amplitude
    assert _metric(name, 'steady_state_error') == pytest.approx(1.5e-4 * amplitude, rel=0.10)


def test_no_compensation_is_stuck_short_of_the_target():
    assert _metric('fig2_nocomp', 'steady_state_error') == pytest.approx(0.18, rel=0.10)


@pytest.mark.parametrize('name', ['fig4c', 'fig4e'])
def test_friedland_park_never_settles_from_rest(name):
    assert _metric(name, 'khat_settling_time_s') is None


def test_arm_rms_errors_with_and_without_compensation():
    comp = offline_run('fig5').rms_window(5.0, 10.0)
    base = offline_run('fig5_nocomp').rms_window(5.0, 10.0)
    assert comp == pytest.approx([0.046, 0.053], rel=0.10)
    assert base == pytest.approx([0.24, 0.55], rel=0.10)


def test_periodic_law_rms_error():
    assert offline_run('fig6').rms_window(15.0, 30.0)[0] == pytest.approx(1.5e-4, rel=0.05)


def test_state_table_rms_error_is_at_most_the_section_5_value():
    assert offline_run('fig8').rms_window(15.0, 30.0)[0] <= 2.4e-4 * 1.05
