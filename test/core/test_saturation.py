"""
Saturation: a tight effort limit never lets a law wind up (issue: safety, anti-windup).

An unreachable step: the scenario's own reference, offset 50 m for one second while the
actuator can push only 100 N against kc = 50 N, then back.  For every estimator law the
command never exceeds the limit, khat stays in [0, khat_max], and once the reference is
back the estimate recovers (within 5 % of kc at the end, as the run without the step) and
the tracking with it.  The exact periodic laws have no projection (EQUATIONS.md section 4:
they dip below 0 for a few samples at reversals, step or not): for them "in range" means
within the range of the same run without the step, and [0, khat_max] with
``memory_projection``.  Without the estimator knowing the limit the laws that integrate E
wind up (the memory takes P s E of a huge E): the rule is what keeps them in range.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import build_closed_loop
import numpy as np
import pytest

LIMIT, KC, STEP = 100.0, 50.0, 50.0
T_ON, T_OFF, END = 3.0, 4.0, 8.0


class StepReference:
    """The scenario's reference, offset by STEP on [T_ON, T_OFF) (a step, as in Fig. 3)."""

    def __init__(self, base) -> None:
        self.base = base

    def sample(self, t: float):
        pos, vel, acc = self.base.sample(t)
        return [p + (STEP if T_ON <= t < T_OFF else 0.0) for p in pos], vel, acc


LAWS = {
    'lyapunov': ('fig3a', []),
    'fixed': ('fig2_nocomp', ['estimator.khat_initial=[50.0]']),
    'gradient': ('fig6_gradient', []),
    'periodic': ('fig6', []),
    'state_periodic': ('fig8', ['estimator.position_period=0.0', 'estimator.position_min=-30',
                                'estimator.position_max=30', 'estimator.cell_size=0.05']),
}


def _run(law: str, *, estimator_knows_limit: bool = True, step: bool = True,
         more: tuple[str, ...] = ()):
    name, extra = LAWS[law]
    overrides = [f'plant.kc=[{KC}]', 'plant.friction_law=constant',
                 f'plant.effort_limit=[{LIMIT}]',
                 f'controller.effort_limit=[{LIMIT}]'] + extra + list(more)
    if not estimator_knows_limit:
        overrides.append('estimator.effort_limit=[0.0]')
    scenario = load_scenario(name, overrides, duration=END)
    loop = build_closed_loop(scenario)
    if step:
        loop.reference = StepReference(loop.reference)
    return loop.run(scenario.steps), scenario


CASES = [(law, ()) for law in LAWS] + [
    ('periodic', ('estimator.memory_projection=true',)),
    ('state_periodic', ('estimator.memory_projection=true',))]


def _rms_last_second(trace) -> float:
    return float(np.sqrt(np.mean(trace.error[trace.window(END - 1.0), 0] ** 2)))


@pytest.mark.parametrize('law, more', CASES)
def test_unreachable_step_never_exceeds_the_limit_nor_winds_up(law, more):
    trace, scenario = _run(law, more=more)
    clean, _ = _run(law, step=False, more=more)
    khat_max = scenario.params['estimator']['khat_max'][0]
    assert np.all(np.isfinite(trace.u)) and float(np.max(np.abs(trace.u))) <= LIMIT
    during = trace.window(T_ON + 0.1, T_OFF)
    assert np.all(np.abs(trace.u[during, 0]) == LIMIT), 'the step did not saturate'
    if law in ('periodic', 'state_periodic') and not more:
        # exact, unprojected: bounded (without the rule it reaches ~2e4, see below)
        assert float(np.max(np.abs(trace.khat))) <= 4.0 * KC
    else:
        assert float(np.min(trace.khat)) >= 0.0 and float(np.max(trace.khat)) <= khat_max
    # back on the scenario's reference the loop recovers: the tracking error of the last
    # second is that of the run without the step (square wave), or a few mm (sine)
    assert _rms_last_second(trace) <= max(1.05 * _rms_last_second(clean), 5e-3), \
        (_rms_last_second(trace), _rms_last_second(clean))
    if law in ('lyapunov', 'fixed'):
        end = trace.window(END - 1.0)
        assert float(np.max(np.abs(trace.khat[end, 0] - KC))) <= 0.05 * KC


@pytest.mark.parametrize('law', ['periodic', 'state_periodic', 'gradient'])
def test_without_the_limit_the_integrating_laws_wind_up(law):
    """The same step with an estimator that does not know the limit: the rule matters."""
    wound, _ = _run(law, estimator_knows_limit=False)
    held, _ = _run(law)
    assert float(np.max(np.abs(wound.khat))) > 10.0 * float(np.max(np.abs(held.khat)))
    assert _rms_last_second(wound) > 100.0 * _rms_last_second(held)
    assert math.isfinite(_rms_last_second(wound))
