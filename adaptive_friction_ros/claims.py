"""
The paper's claims about its figures 2-9 (and ours), each with the criterion it is held to.

:class:`Claim` pairs a statement of the paper (and the corrected EQUATIONS.md section 5)
with a numeric criterion and the check that measures it on a :class:`Run` (one simulated
scenario); :data:`CLAIMS` lists them in the order of the figures.
:mod:`adaptive_friction_ros.reproduction` runs the scenarios and judges them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.trace import Trace
import numpy as np

__all__ = ['CLAIMS', 'Claim', 'Finding', 'Run', 'SSE_BOUND']

#: Steady-state error bound of a tracking case, as a fraction of the square-wave amplitude.
SSE_BOUND = 5e-4


@dataclass
class Run:
    """One simulated scenario: its trace, its metrics.json dict and the wall time [s]."""

    scenario: Scenario
    trace: Trace
    metrics: dict
    wall_s: float

    @property
    def amplitude(self) -> float:
        """Square-wave amplitude A of joint 0 (the unit of the steady-state bounds)."""
        return float(np.atleast_1d(self.scenario.params['reference']['amplitude'])[0])

    def rms_window(self, t0: float, t1: float | None = None) -> list[float]:
        """RMS tracking error per joint over ``t0 <= t < t1`` [position unit]."""
        err = self.trace.error[self.trace.window(t0, t1)]
        return [float(v) for v in np.sqrt(np.mean(err ** 2, axis=0))]


@dataclass
class Finding:
    """The outcome of one claim: what we measured (text) and whether the criterion holds."""

    measured: str
    passed: bool | None  # None: a scenario it needs was not run


@dataclass(frozen=True)
class Claim:
    """A statement of the paper about one figure, with the criterion that tests it."""

    figure: str
    paper: str
    expected: str
    criterion: str
    needs: tuple[str, ...]
    check: Callable[[Mapping[str, Run]], Finding]


def _fmt(value: float | None, digits: int = 3) -> str:
    return 'never' if value is None else f'{value:.{digits}g}'


def _tracking(name: str, t5_max: float) -> Callable[[Mapping[str, Run]], Finding]:
    def check(runs: Mapping[str, Run]) -> Finding:
        run = runs[name]
        t5 = run.metrics['khat_settling_time_s'][0]
        sse = run.metrics['steady_state_error'][0]
        bound = SSE_BOUND * run.amplitude
        ok = t5 is not None and t5 < t5_max and sse is not None and sse < bound
        return Finding(f't5 {_fmt(t5)} s, steady-state error {_fmt(sse)}', ok)
    return check


def _stuck(name: str) -> Callable[[Mapping[str, Run]], Finding]:
    def check(runs: Mapping[str, Run]) -> Finding:
        run = runs[name]
        t5 = run.metrics['khat_settling_time_s'][0]
        x_max = float(np.max(np.abs(run.trace.x[run.trace.window(0.0, 5.0), 0])))
        ok = t5 is None and x_max < 0.5 * run.amplitude
        return Finding(f't5 {_fmt(t5)}, max |x| over [0, 5] s {x_max:.3g} '
                       f'(A = {run.amplitude:g})', ok)
    return check


def _sse(name: str, *, above: float | None = None,
         below: float | None = None) -> Callable[[Mapping[str, Run]], Finding]:
    def check(runs: Mapping[str, Run]) -> Finding:
        sse = runs[name].metrics['steady_state_error'][0]
        ok = (sse is not None and (above is None or sse > above)
              and (below is None or sse < below))
        return Finding(f'steady-state error {_fmt(sse)}', ok)
    return check


def _arm_rms(runs: Mapping[str, Run]) -> Finding:
    ours = runs['fig5'].rms_window(5.0, 10.0)
    base = runs['fig5_nocomp'].rms_window(5.0, 10.0)
    ratios = [a / b for a, b in zip(ours, base)]
    return Finding('RMS E [5,10] s ' + ' / '.join(f'{a:.3g}' for a in ours) + ' vs '
                   + ' / '.join(f'{b:.3g}' for b in base) + ' uncompensated (ratio '
                   + ' / '.join(f'{r:.2f}' for r in ratios) + ')',
                   all(r < 0.3 for r in ratios))


def _arm_fast(runs: Mapping[str, Run]) -> Finding:
    t5 = runs['fig5_fast'].metrics['khat_settling_time_s']
    return Finding('t5 ' + ' / '.join(_fmt(v) for v in t5) + ' s',
                   all(v is not None and v < 1.5 for v in t5))


#: Chatter bound of the real-sensor claims: friction-term reversals per second, last 2 s.
REVERSALS_BOUND = 10.0


def _real_sensor(name: str, exact: str, sse_ratio: float) -> Callable[[Mapping[str, Run]],
                                                                      Finding]:
    """Check khat within 5 % of kc from 1 s on, few reversals, sse near the exact run's."""
    def check(runs: Mapping[str, Run]) -> Finding:
        run = runs[name]
        trace = run.trace
        after = trace.window(1.0)
        kc = trace.kc[after, 0]
        worst = float(np.max(np.abs(trace.khat[after, 0] - kc) / np.abs(kc)))
        flips = run.metrics['friction_reversals_per_s'][0]
        sse = run.metrics['steady_state_error'][0]
        floor = runs[exact].metrics['steady_state_error'][0]
        ratio = sse / floor if sse is not None and floor else float('inf')
        ok = worst < 0.05 and flips is not None and flips < REVERSALS_BOUND \
            and ratio < sse_ratio
        return Finding(f'|khat - kc| <= {100 * worst:.1f} % from 1 s on, {_fmt(flips)} '
                       f'reversals/s, steady-state error {_fmt(sse)} ({ratio:.1f}x that '
                       f'of {exact})', ok)
    return check


def _arm_encoder(runs: Mapping[str, Run]) -> Finding:
    """Check fig5_encoder: both joints settle within 2 s, few reversals, the arm's RMS."""
    run = runs['fig5_encoder']
    t5 = run.metrics['khat_settling_time_s']
    flips = run.metrics['friction_reversals_per_s']
    ours = run.rms_window(5.0, 10.0)
    base = runs['fig5_nocomp'].rms_window(5.0, 10.0)
    ok = all(v is not None and v < 2.0 for v in t5) \
        and all(f is not None and f < REVERSALS_BOUND for f in flips) \
        and all(a < 0.3 * b for a, b in zip(ours, base))
    return Finding('t5 ' + ' / '.join(_fmt(v) for v in t5) + ' s, '
                   + ' / '.join(_fmt(f) for f in flips) + ' reversals/s, RMS E [5,10] s '
                   + ' / '.join(f'{a:.3g}' for a in ours) + ' vs '
                   + ' / '.join(f'{b:.3g}' for b in base) + ' uncompensated', ok)


#: RMS e [15, 30] s that EQUATIONS.md section 5 expects of the periodic laws, and the margin
#: our criterion allows above it (the finer step of ``--dt 1e-4`` only lowers the error).
PERIODIC_EXPECTED = {'fig6': 1.5e-4, 'fig8': 2.4e-4}
PERIODIC_MARGIN = 1.05


def _versus_baseline(name: str, baseline: str) -> Callable[[Mapping[str, Run]], Finding]:
    bound = PERIODIC_MARGIN * PERIODIC_EXPECTED[name]

    def check(runs: Mapping[str, Run]) -> Finding:
        ours = runs[name].rms_window(15.0, 30.0)[0]
        base = runs[baseline].rms_window(15.0, 30.0)[0]
        gain = base / ours if ours > 0 else float('inf')
        return Finding(f'RMS e [15,30] s {ours:.3g} vs {base:.3g} gradient law '
                       f'({gain:.0f}x better)', ours < bound and gain >= 5.0)
    return check


CLAIMS: tuple[Claim, ...] = (
    Claim('Fig. 2', 'without friction the loop follows the square wave',
          'steady-state error 1.5e-4 A (the floor)', 'steady-state error < 5e-4 A',
          ('fig2_nofriction',), _sse('fig2_nofriction', below=SSE_BOUND)),
    Claim('Fig. 2', 'with friction and no compensation: large error, stuck short of the '
          'target', 'stuck, error ~0.18', 'steady-state error > 0.1',
          ('fig2_nocomp',), _sse('fig2_nocomp', above=0.1)),
    Claim('Fig. 3a/b', 'proposed estimator (exp., k=135, mu=1), kc=50, A=1: almost perfect '
          'tracking', 't5 ~0.26 s, then the floor', 't5 < 0.4 s, sse < 5e-4 A',
          ('fig3a',), _tracking('fig3a', 0.4)),
    Claim('Fig. 3c/d', 'same, A=0.1: almost perfect tracking too',
          't5 ~0.03 s, then the floor', 't5 < 0.1 s, sse < 5e-4 A',
          ('fig3c',), _tracking('fig3c', 0.1)),
    Claim('Fig. 3e/f', 'same, kc=500: robust to the friction level',
          't5 ~0.21 s, then the floor', 't5 < 0.4 s, sse < 5e-4 A',
          ('fig3e',), _tracking('fig3e', 0.4)),
    Claim('Fig. 4a/b', 'Friedland-Park (k=10, mu=2), kc=50, A=1: almost the same as Fig. 3a',
          't5 ~0.05 s', 't5 < 0.4 s, sse < 5e-4 A', ('fig4a',), _tracking('fig4a', 0.4)),
    Claim('Fig. 4c/d', 'Friedland-Park, A=0.1: output almost zero, estimate converges very '
          'slowly', 'never (stuck)', 'never settles, max |x| < A/2 over [0, 5] s',
          ('fig4c',), _stuck('fig4c')),
    Claim('Fig. 4e/f', 'Friedland-Park, kc=500: tracking not satisfactory',
          'never (stuck)', 'never settles, max |x| < A/2 over [0, 5] s',
          ('fig4e',), _stuck('fig4e')),
    Claim('Fig. 5a/b', 'two-link arm (kc 500/100): the coupled estimator compensates the '
          'friction', 'RMS E [5,10] ~0.046 / 0.053 vs 0.24 / 0.55',
          'RMS E [5,10] s < 0.3x uncompensated, each joint', ('fig5', 'fig5_nocomp'), _arm_rms),
    Claim('Fig. 5 (k1=150)', '(ours) faster first-joint estimator gain', 'not in the paper',
          't5 < 1.5 s, both joints', ('fig5_fast',), _arm_fast),
    Claim('Fig. 6 vs 7', 'periodic adaptive law on kc(t) beats the constant-parameter law',
          'RMS e [15,30] ~1.5e-4',
          'RMS e [15,30] s < 1.575e-4 (1.5e-4 + 5 %) and >= 5x better than gradient',
          ('fig6', 'fig6_gradient'), _versus_baseline('fig6', 'fig6_gradient')),
    Claim('Fig. 8 vs 9', 'state-periodic law on kc(x): more precise, faster convergence',
          'RMS e [15,30] ~2.4e-4',
          'RMS e [15,30] s < 2.52e-4 (2.4e-4 + 5 %) and >= 5x better than gradient',
          ('fig8', 'fig8_gradient'), _versus_baseline('fig8', 'fig8_gradient')),
    Claim('Encoder', '(ours) fig3a through 1e-5 m counts, finite-difference velocity, with '
          'the recommended settings', 'not in the paper',
          'khat within 5 % from 1 s on, < 10 reversals/s, sse < 3x the exact fig3a',
          ('fig3a_encoder', 'fig3a'), _real_sensor('fig3a_encoder', 'fig3a', 3.0)),
    Claim('Velocity noise', '(ours) fig3a with 0.02 m/s velocity noise, with the recommended '
          'settings', 'not in the paper',
          'khat within 5 % from 1 s on, < 10 reversals/s, sse < 3x the exact fig3a',
          ('fig3a_noisy', 'fig3a'), _real_sensor('fig3a_noisy', 'fig3a', 3.0)),
    Claim('Velocity noise', '(ours) fig3e with 0.02 m/s velocity noise, with the recommended '
          'settings', 'not in the paper',
          'khat within 5 % from 1 s on, < 10 reversals/s, sse < 3x the exact fig3e',
          ('fig3e_noisy', 'fig3e'), _real_sensor('fig3e_noisy', 'fig3e', 3.0)),
    Claim('Arm encoders', '(ours) fig5_fast through 2^16-count encoders, finite-difference '
          'velocity, with the recommended settings', 'not in the paper',
          't5 < 2 s and < 10 reversals/s, both joints; RMS E [5,10] s < 0.3x uncompensated',
          ('fig5_encoder', 'fig5_nocomp'), _arm_encoder),
)
