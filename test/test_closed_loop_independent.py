"""
The single-mass closed loop written out again from docs/EQUATIONS.md, in plain floats.

Nothing here imports the package's plant, reference, estimator or controller: the plant
is the exact Coulomb step of section 1 (stop at the zero crossing, then the stick/slip
test), the controller is section 1's feedback linearisation with the intent sign at rest,
and the estimator is section 2's digital form (z, the chord slope, the hold rules, the
intent-sign learning while stuck, raise only, the projection).  ``simulate`` must give the
same x, v, khat and u on the paper's single-mass cases and off them, to 1e-12.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np
import pytest

DT = 1e-3


def sgn(a: float) -> float:
    return (a > 0.0) - (a < 0.0)


def plant_step(x: float, v: float, u: float, kc: float, dt: float) -> tuple[float, float]:
    """Advance the unit mass for dt with u held: exact, with stiction (section 1)."""
    if v != 0.0:
        a = u - kc * sgn(v)
        if a * v >= 0.0 or -v / a > dt:          # no zero crossing inside the step
            return x + v * dt + 0.5 * a * dt * dt, v + a * dt
        t_stop = -v / a
        x, dt = x + 0.5 * v * t_stop, dt - t_stop
    if abs(u) <= kc:                              # at rest: static friction holds it
        return x, 0.0
    a = u - kc * sgn(u)
    return x + 0.5 * a * dt * dt, a * dt


def g_exponential(speed: float, k: float, mu: float) -> float:
    return -k * math.exp(-mu * speed)


def g_power(speed: float, k: float, mu: float) -> float:
    return k * speed ** mu


def g_slope(g, speed: float, k: float, mu: float) -> float:
    """g'(|v|) from the section-2 table."""
    if g is g_exponential:
        return k * mu * math.exp(-mu * speed)
    return k * mu * speed ** (mu - 1.0) if speed > 0.0 or mu == 1.0 else 0.0


def closed_loop(*, kc: float, amplitude: float, g, k: float, mu: float, steps: int,
                g1: float = 200.0, g2: float = 20.0, period: float = 2.0,
                khat_max: float = 10000.0):
    """Return the rows (x, v, khat, u) of steps k = 0 .. steps-1 (the lockstep order)."""
    x = v = 0.0
    khat, u_applied = 0.0, 0.0
    v_prev = None
    s_prev = 0.0
    rows = []
    for n in range(steps):
        t = n * DT
        xd = amplitude if (t / period) % 1.0 < 0.5 else -amplitude
        # the estimator: the step from n-1 to n, with the effort applied over it
        if v_prev is not None:
            a, b = abs(v_prev), abs(v)
            if v_prev != 0.0 and v != 0.0 and sgn(v_prev) == sgn(v):
                s = sgn(v)                         # moving all step: the exact recursion
                sigma = g_slope(g, a, k, mu) if a == b else (g(b, k, mu) - g(a, k, mu)) / (b - a)
                z = khat + g(a, k, mu) + sigma * (u_applied - khat * s) * s * DT
                khat = z - g(b, k, mu)
            elif v_prev == 0.0 and v == 0.0:       # stuck all step: learn with the intent
                s = s_prev
                step = g_slope(g, 0.0, k, mu) * (u_applied * s - khat) * DT
                khat += max(step, 0.0)            # raise only: sticking proves kc >= |u|
            elif v_prev == 0.0:                    # broke away: moving from the start
                s = sgn(v)
                sigma = (g(b, k, mu) - g(0.0, k, mu)) / b
                z = khat + g(0.0, k, mu) + sigma * (u_applied - khat * s) * s * DT
                khat = z - g(b, k, mu)
            # else: reversed or came to rest inside the step: khat held
            khat = min(max(khat, 0.0), khat_max)
        # the controller: feedback linearisation, intent sign at rest
        u_fb = -g1 * (x - xd) - g2 * v
        s_now = sgn(v) if v != 0.0 else sgn(u_fb)
        u = khat * s_now + u_fb
        rows.append((x, v, khat, u))
        s_prev = s_now
        v_prev = v
        x, v = plant_step(x, v, u, kc, DT)
        u_applied = u
    return np.array(rows)


CASES = {
    # case: scenario, overrides, then kc, amplitude, g, k, mu in this file's terms
    'fig3a': ('fig3a', [], 50.0, 1.0, g_exponential, 135.0, 1.0),
    'fig3c': ('fig3c', [], 50.0, 0.1, g_exponential, 135.0, 1.0),
    'fig3e': ('fig3e', [], 500.0, 1.0, g_exponential, 135.0, 1.0),
    'fig4a': ('fig4a', [], 50.0, 1.0, g_power, 10.0, 2.0),
    'fig4e': ('fig4e', [], 500.0, 1.0, g_power, 10.0, 2.0),
    # off the paper: another level, amplitude and gain
    'kc120_A0.4_k60_mu2': ('fig3a', ['plant.kc=[120.0]', 'reference.amplitude=[0.4]',
                                     'estimator.k=[60.0]', 'estimator.mu=[2.0]'],
                           120.0, 0.4, g_exponential, 60.0, 2.0),
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_simulate_equals_the_equations_written_out(case):
    name, overrides, kc, amplitude, g, k, mu = CASES[case]
    scenario = load_scenario(name, overrides, duration=3.0)
    trace = simulate(scenario)
    want = closed_loop(kc=kc, amplitude=amplitude, g=g, k=k, mu=mu, steps=scenario.steps)
    got = np.column_stack([trace.x[:, 0], trace.v[:, 0], trace.khat[:, 0], trace.u[:, 0]])
    diff = np.abs(got - want)
    worst = np.unravel_index(np.argmax(diff), diff.shape)
    assert diff.max() <= 1e-12, (f'{case}: {("x", "v", "khat", "u")[worst[1]]} differs by '
                                 f'{diff.max():g} at step {worst[0]}')
    # the case exercised what it is for: rest (with learning), and motion but on fig4e,
    # where Friedland-Park's g'(0) = 0 never frees the mass (section 5)
    assert np.any(want[:, 1] == 0.0)
    assert bool(np.any(want[:, 1] != 0.0)) == (case != 'fig4e')
