"""Section-4 laws driven by E: the anti-windup rules and the gradient baseline, by hand."""

from __future__ import annotations

from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.params import validate_section
import pytest

DT = 1e-3


def _law(law='gradient', **values):
    values.setdefault('joints', ['j0'])
    return make_estimator(validate_section('estimator', dict(law=law, **values)))


def _update(est, x, v, ref, u=0.0, dt=DT):
    return est.update(t=0.0, dt=dt, x=[x], v=[v], u=[u], ref=([ref[0]], [ref[1]], [ref[2]]))


@pytest.mark.parametrize('law', ['gradient', 'periodic', 'state_periodic'])
def test_a_new_law_has_no_direction_and_holds_nothing(law):
    est = _law(law)
    assert est.direction == [0.0] and est.held == [False]
    est.reset()
    assert est.direction == [0.0] and est.held == [False]


def test_an_applied_effort_at_a_small_limit_holds():
    """
    |u| = 0.5 at effort_limit 0.5: the loop was open, E counts as 0 (held).

    E = -1 would give khat = 0.1 with a command of 0.1 (push 10 - 5 - 5 = 0): within the limit.
    """
    est = _law(effort_limit=[0.5])
    assert _update(est, -0.15, 0.5, (0.0, 0.0, -5.0), u=-0.5) == [0.0]
    assert est.held == [True]
    assert _update(est, -0.15, 0.5, (0.0, 0.0, -5.0), u=0.4) == [pytest.approx(0.1)]
    assert est.held == [False]


def test_the_saturation_check_includes_the_push_at_a_small_limit():
    """
    Moving, E = -1, gamma dt = 0.1: khat would be 0.1 and the command 0.1 + push 5 > 0.5.

    E = v + lambda x = 0.5 + 10 (-0.15); push = -alpha E - lambda v = 10 - 5.
    """
    est = _law(effort_limit=[0.5])
    assert _update(est, -0.15, 0.5, (0.0, 0.0, 0.0)) == [0.0]
    assert est.held == [True]
    free = _law()
    assert _update(free, -0.15, 0.5, (0.0, 0.0, 0.0)) == [pytest.approx(0.1, rel=1e-12)]
    assert free.held == [False]


def test_a_command_exactly_at_the_limit_is_not_saturated():
    """
    Exact numbers: lambda = 8, gamma dt = 1024 / 1024: E = 1 + 8 (0 - 1.375) = -10.

    khat = 0 + 10 and push = -10 E - 8 e_v = 92: the command 102 equals the limit, allowed.
    """
    est = _law(gradient_gain=1024.0, effort_limit=[102.0], **{'lambda': 8.0})
    assert _update(est, 0.0, 1.0, (1.375, 0.0, 0.0), dt=1.0 / 1024.0) == [10.0]
    assert est.held == [False]
    tighter = _law(gradient_gain=1024.0, effort_limit=[101.5], **{'lambda': 8.0})
    assert _update(tighter, 0.0, 1.0, (1.375, 0.0, 0.0), dt=1.0 / 1024.0) == [0.0]


def test_no_direction_at_rest_checks_nothing():
    """The velocity sign at rest is 0: no update, and a limit does not make it fail."""
    est = _law(sign_mode='velocity', effort_limit=[100.0], khat_initial=[3.0])
    assert _update(est, 0.0, 0.0, (0.5, 0.0, 0.0)) == [3.0]
    assert est.direction == [0.0] and est.held == [False]


def test_gradient_law_without_a_step_does_not_hold():
    """With dt = 0 nothing is integrated, so nothing is held, even with a saturating push."""
    est = _law(effort_limit=[50.0], khat_initial=[3.0])
    # at rest below xd = 10: push = -alpha lambda (x - xd) = 1000 > 50
    assert _update(est, 0.0, 0.0, (10.0, 0.0, 0.0), dt=0.0) == [3.0]
    assert est.held == [False]
    assert _update(est, 0.0, 0.0, (10.0, 0.0, 0.0)) == [3.0]
    assert est.held == [True]
