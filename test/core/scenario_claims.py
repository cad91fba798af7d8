"""
The paper's claims as checks on offline runs (issue 2 "Must show"), shared by the tests.

``run(name, dt)`` simulates a scenario once per session (cached); ``CLAIMS`` maps every
claim to the scenarios it needs and a function returning the measured numbers and whether
they meet the threshold.  At dt = 1e-4 the plant's integration substep is kept at 1e-4
(``plant.substeps = 1`` instead of 10 at 1 ms), so only the control step changes.
"""

from __future__ import annotations

import functools

from adaptive_friction_ros.core.scenarios import load_scenario
from afr_testing import offline_run
import numpy as np

DT_DEFAULT = 1e-3
DT_FINE = 1e-4


@functools.lru_cache(maxsize=None)
def run(name: str, dt: float = DT_DEFAULT):
    """Return (trace, metrics) of scenario ``name`` at step ``dt`` (one run per session)."""
    if dt == DT_DEFAULT:   # the scenarios' own step: the run the reproduce tests use too
        result = offline_run(name)
    else:
        # same integration substep as at 1 ms (the closed-form plants ignore substeps)
        substeps = load_scenario(name).params['plant']['substeps']
        sub = max(1, int(round(substeps * dt / DT_DEFAULT)))
        result = offline_run(name, dt, (f'plant.substeps={sub}',))
    return result.trace, result.metrics


def window_rms(trace, t0: float, t1: float) -> list[float]:
    """Per-joint RMS of the tracking error over [t0, t1]."""
    mask = (trace.t >= t0 - 1e-9) & (trace.t <= t1 + 1e-9)
    return np.sqrt(np.mean(np.square(trace.error[mask]), axis=0)).tolist()


def settles(name, limit, dt):
    """Check that khat gets within 5 % of kc for good before ``limit``, then sse < 5e-4 A."""
    _, m = run(name, dt)
    t5, sse = m['khat_settling_time_s'][0], m['steady_state_error'][0]
    amplitude = run(name, dt)[0].meta['reference']['amplitude'][0]
    ok = t5 is not None and t5 < limit and sse is not None and sse < 5e-4 * amplitude
    return {'t5': t5, 'sse': sse}, ok


def stuck(name, dt):
    """Friedland-Park from rest: khat never learns, the mass never leaves x = 0."""
    trace, m = run(name, dt)
    moved = float(np.max(np.abs(trace.x)))
    ok = m['khat_settling_time_s'][0] is None and float(np.max(trace.khat)) == 0.0 \
        and moved == 0.0
    return {'khat_max': float(np.max(trace.khat)), 'x_max': moved,
            'sse': m['steady_state_error'][0]}, ok


def nocomp(dt):
    """No compensation, kc = 50, A = 1: stuck short of the target, sse > 0.1."""
    _, m = run('fig2_nocomp', dt)
    sse = m['steady_state_error'][0]
    return {'sse': sse}, sse is not None and sse > 0.1


def arm_ratio(dt):
    """fig5: RMS error of each joint over [5, 10] s below 0.3x fig5_nocomp's."""
    comp = window_rms(run('fig5', dt)[0], 5.0, 10.0)
    base = window_rms(run('fig5_nocomp', dt)[0], 5.0, 10.0)
    ratio = [c / b for c, b in zip(comp, base)]
    return {'rms': comp, 'rms_nocomp': base, 'ratio': ratio}, all(r < 0.3 for r in ratio)


def arm_fast(dt):
    """fig5_fast (k1 = 150): both joints settle (5 %) in under 1.5 s."""
    t5 = run('fig5_fast', dt)[1]['khat_settling_time_s']
    return {'t5': t5}, all(t is not None and t < 1.5 for t in t5)


def periodic(name, baseline, dt):
    """
    RMS error over [15, 30] s within 5 % of EQUATIONS.md 5 and 5x below the gradient law.

    The bound is 5 % above the expected 1.5e-4 (fig6) and 2.4e-4 (fig8); a finer step only
    lowers the error, so the same bound holds at dt = 1e-4.
    """
    ours = window_rms(run(name, dt)[0], 15.0, 30.0)[0]
    base = window_rms(run(baseline, dt)[0], 15.0, 30.0)[0]
    bound = 1.05 * {'fig6': 1.5e-4, 'fig8': 2.4e-4}[name]
    return {'rms': ours, 'rms_gradient': base, 'factor': base / ours}, \
        ours < bound and base >= 5.0 * ours


CLAIMS = {
    'fig3a': lambda dt: settles('fig3a', 0.4, dt),
    'fig3c': lambda dt: settles('fig3c', 0.1, dt),
    'fig3e': lambda dt: settles('fig3e', 0.4, dt),
    'fig4c': lambda dt: stuck('fig4c', dt),
    'fig4e': lambda dt: stuck('fig4e', dt),
    'fig2_nocomp': nocomp,
    'fig5': arm_ratio,
    'fig5_fast': arm_fast,
    'fig6': lambda dt: periodic('fig6', 'fig6_gradient', dt),
    'fig8': lambda dt: periodic('fig8', 'fig8_gradient', dt),
}
