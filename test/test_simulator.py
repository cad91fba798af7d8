"""Offline closed loop: step order, determinism, traces (docs/CONTRACTS.md, timing modes)."""

from __future__ import annotations

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.core.trace import FIELDS, Trace
from adaptive_friction_ros.simulator import build_closed_loop, simulate
import numpy as np
import pytest


def test_the_trace_round_trips(tmp_path):
    """Save and load a trace (the loop itself: test_closed_loop_independent.py)."""
    a = simulate(load_scenario('fig5', duration=0.3))
    assert a.joints == ['joint1', 'joint2'] and a.x.shape == (300, 2)
    path = a.save(tmp_path / 'trace.npz')
    back = Trace.load(path)
    for name in ('t',) + FIELDS:
        assert np.array_equal(getattr(a, name), getattr(back, name)), name
    assert back.meta == a.meta and back.scenario == 'fig5' and back.dt == a.dt
    assert 'coupled' in a.meta['estimator']


def test_run_continues_where_it_stopped():
    """Two half runs of one ClosedLoop equal one full run (state carried over)."""
    scenario = load_scenario('fig6', duration=0.4)
    full = simulate(scenario)
    loop = build_closed_loop(scenario)
    first, second = loop.run(200), loop.run(200)
    assert np.array_equal(np.concatenate([first.khat, second.khat]), full.khat)
    assert np.array_equal(np.concatenate([first.t, second.t]), full.t)


def test_estimate_sees_the_effort_applied_over_the_last_step():
    """Saturated plant: the estimator's u is the clipped effort, as in JointState.effort."""
    scenario = load_scenario('fig3a', ['plant.effort_limit=[120.0]'], duration=0.3)
    loop = build_closed_loop(scenario)
    seen = []
    update = loop.estimator.update

    def spy(**kw):
        seen.append(kw['u'][0])
        return update(**kw)

    loop.estimator.update = spy
    trace = loop.run(scenario.steps)
    assert seen[0] == 0.0
    applied = np.clip(trace.u[:-1, 0], -120.0, 120.0)
    assert np.array_equal(np.array(seen[1:]), applied)
    assert np.max(np.abs(trace.u[:, 0])) > 120.0   # the command did saturate


def test_substeps_do_not_change_the_arm_at_the_fine_step():
    """At dt = 1e-4 the arm is integrated with 1 substep in the 1e-4 tests; 10 agree."""
    runs = [simulate(load_scenario('fig5', [f'plant.substeps={n}'], dt=1e-4, duration=0.5))
            for n in (1, 10)]
    assert np.max(np.abs(runs[0].x - runs[1].x)) < 1e-6
    assert np.max(np.abs(runs[0].khat - runs[1].khat)) < 1e-3


@pytest.mark.parametrize('name', ['fig2_nofriction', 'fig3a'])
def test_friction_free_floor(name):
    """The friction-free loop's steady-state error is the floor (EQUATIONS.md sec. 5)."""
    trace = simulate(load_scenario(name, duration=4.0))
    last = (np.mod(trace.t, 1.0) >= 0.9) & (trace.t >= 2.0)
    assert np.mean(np.abs(trace.error[last, 0])) < 2e-4


@pytest.mark.parametrize('name', ['fig6', 'fig6_gradient', 'fig8', 'fig8_gradient'])
def test_section4_estimators_learn_in_the_controllers_direction(name):
    """
    The estimator's s_k is the controller's s_k at every step, rests and reversals included.

    At rest the controller compensates in the direction of its sliding-surface push; the
    effort applied over the previous step (what the estimators used before) points the other
    way at the first rest sample after a reversal, so the runs must contain such steps.
    """
    loop = build_closed_loop(load_scenario(name, duration=6.0))
    plant, ref, est, ctrl = loop.plant, loop.reference, loop.estimator, loop.controller
    rests = disagreeing_effort = reversals = 0
    v_last = 0.0
    for k in range(6000):
        t = plant.t_ns / 1e9
        sample = ref.sample(t)
        khat = est.update(t=t, dt=0.0 if k == 0 else 1e-3, x=plant.x, v=plant.v,
                          u=plant.u_applied, ref=sample)
        u = ctrl.compute(x=plant.x, v=plant.v, ref=sample, khat=khat)
        assert est.direction == ctrl.direction, f'{name} step {k}'
        v = plant.v[0]
        if v == 0.0:
            rests += 1
            applied = plant.u_applied[0]
            disagreeing_effort += (applied > 0.0) != (ctrl.direction[0] > 0.0)
        reversals += v * v_last < 0.0 or (v_last != 0.0 and v == 0.0)
        v_last = v
        plant.step(u, loop.dt_ns)
    assert rests >= 5 and reversals >= 5, (rests, reversals)
    assert disagreeing_effort >= 5, 'too few steps where the two rules for s differ'


@pytest.mark.slow
def test_fig8_position_friction_10_substeps_match_40():
    """kc(x) is integrated to second order: fig8's RMS e [15, 30] at 10 substeps within 0.1 %."""
    def rms(substeps):
        trace = simulate(load_scenario('fig8', [f'plant.substeps={substeps}']))
        window = trace.window(15.0, 30.0)
        return float(np.sqrt(np.mean(trace.error[window, 0] ** 2)))
    assert rms(10) == pytest.approx(rms(40), rel=1e-3)


@pytest.mark.parametrize('name', ['fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c', 'fig4e'])
def test_raise_only_default_is_bit_identical_on_the_paper_single_mass_runs(name):
    """stuck_learning defaults to raise_only; in lockstep it changes no paper run."""
    from afr_testing import offline_run

    default = offline_run(name)
    assert default.scenario.params['estimator']['stuck_learning'] == 'raise_only'
    both = offline_run(name, None, ('estimator.stuck_learning=both',))
    assert np.array_equal(default.trace.khat, both.trace.khat)
    assert np.array_equal(default.trace.x, both.trace.x)


def _fig6_recursion_residual(trace, gain=100.0, alpha=10.0, lam=10.0, mass=1.0, size=2000):
    """Worst |khat_k - (khat_{k-N} - P s_k E_k)| over a trace, E and s derived here."""
    x, v = trace.x[:, 0], trace.v[:, 0]
    ev = v - trace.vd[:, 0]
    big_e = ev + lam * (x - trace.xd[:, 0])
    push = mass * (-alpha * big_e - lam * ev + trace.ad[:, 0])
    s = np.where(v != 0.0, np.sign(v), np.sign(push))      # the controller's s, intent mode
    previous = np.concatenate([np.zeros(size), trace.khat[:-size, 0]])   # khat = 0 on [-T, 0)
    return float(np.max(np.abs(trace.khat[:, 0] - (previous - gain * s * big_e))))


def test_periodic_law_recursion_is_exact_in_closed_loop():
    """
    fig6 (P = 100, T = 2 s): khat_k = khat_{k-N} - P s_k E_k at every step, with no clip.

    The exact law dips below 0 here (the start, reversals), so a projected memory could
    not satisfy the recursion: with memory_projection it is violated, as it must be.
    """
    exact = simulate(load_scenario('fig6', duration=6.0))
    assert float(np.min(exact.khat)) < -10.0
    assert _fig6_recursion_residual(exact) < 1e-9
    clipped = simulate(load_scenario('fig6', ['estimator.memory_projection=true'],
                                     duration=6.0))
    assert float(np.min(clipped.khat)) == 0.0
    assert _fig6_recursion_residual(clipped) > 1.0
