"""
Replaying estimators over recorded states (core/replay.py, core/lyapunov_batch.py).

The expectations come from elsewhere: the closed loop's own estimate (the simulator fed the
same states to the same law), the scalar estimator objects (for the batch over settings),
and the error recursion e_{k+1} = (1 - sigma_k dt / m) e_k written out again here (EQUATIONS.md
section 2) on states integrated here.
"""

from __future__ import annotations

import functools
import math

from adaptive_friction_ros.bag.from_trace import applied_effort
from adaptive_friction_ros.core.params import validate_section
from adaptive_friction_ros.core.replay import replay, replay_one, replay_times, ReplayError
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np
import pytest


@functools.lru_cache(maxsize=None)
def _run(name: str):
    scenario = load_scenario(name)
    trace = simulate(scenario)
    u = applied_effort(np.asarray(trace.u), scenario.params['plant']['effort_limit'])
    stamps = np.arange(len(trace.t), dtype=np.int64) * scenario.dt_ns
    return scenario, trace, stamps, np.asarray(trace.x), np.asarray(trace.v), u


def _variant(section, **values):
    p = dict(section)
    n = len(p['joints'])
    for key, value in values.items():
        p[key] = value if not isinstance(value, (int, float)) or key in ('coupled',) \
            else [float(value)] * n
    return p


@pytest.mark.parametrize('name', ['fig3a', 'fig3c', 'fig4c', 'fig4e', 'fig5', 'fig3a_encoder'])
def test_replay_reproduces_the_closed_loops_estimate(name):
    """The replayed states are what the estimator saw in the loop: the same khat, exactly."""
    scenario, trace, stamps, x, v, u = _run(name)
    t, dt, restart = replay_times(stamps)
    got = replay_one(scenario.params['estimator'], t, dt, restart, x, v, u)
    assert np.array_equal(got, np.asarray(trace.khat))
    assert replay([scenario.params['estimator']], stamps, x, v, u).methods == ['loop']
    batched = replay([scenario.params['estimator']] * 2, stamps, x, v, u)
    np.testing.assert_allclose(batched.khat[1], trace.khat, rtol=1e-12, atol=1e-9)
    expected = 'loop' if name == 'fig3a_encoder' else 'batch'   # difference velocity
    assert batched.methods == [expected] * 2


@pytest.mark.parametrize('name', ['fig3a', 'fig3e', 'fig4c', 'fig5'])
def test_batch_equals_one_estimator_per_setting(name):
    scenario, _, stamps, x, v, u = _run(name)
    base = scenario.params['estimator']
    sections = [_variant(base, shape=[shape] * len(base['joints']), k=k, mu=mu,
                         khat_initial=k0, khat_max=kmax)
                for shape in ('exponential', 'power', 'log_sigmoid')
                for k in (10.0, 150.0) for mu in (0.5, 2.0)
                for k0, kmax in ((0.0, 1e4), (80.0, 60.0))]
    batched = replay(sections, stamps, x, v, u)
    looped = replay(sections, stamps, x, v, u, batch=False)
    assert set(batched.methods) == {'batch'} and set(looped.methods) == {'loop'}
    np.testing.assert_allclose(batched.khat, looped.khat, rtol=1e-12, atol=1e-9)


def _random_states(rng, steps: int, n: int):
    """States with stuck spans (v exactly 0), reversals, stops, noise-sized speeds."""
    v = rng.normal(0.0, 1.0, (steps, n))
    v[rng.random((steps, n)) < 0.25] = 0.0
    v[rng.random((steps, n)) < 0.1] *= 1e-4
    for j in range(n):                    # a few long stuck spans
        start = int(rng.integers(0, steps - 20))
        v[start:start + int(rng.integers(3, 20)), j] = 0.0
    x = np.cumsum(v, axis=0) * 1e-3 + rng.normal(0.0, 0.3, (1, n))
    u = rng.normal(0.0, 80.0, (steps, n))
    dt = np.full(steps, 1_000_000, dtype=np.int64)
    dt[rng.random(steps) < 0.05] = 2_500_000          # late samples
    return np.cumsum(dt) - dt[0], x, v, u


def _random_sections(rng, count: int, n: int, model: str):
    base = {'joints': [f'j{i}' for i in range(n)], 'law': 'lyapunov', 'model': model}
    if model == 'two_link':
        base.update(link_masses=[2.0, 1.0], link_lengths=[2.0, 1.0])
    groups = []
    for shared in ({'stuck_learning': 'raise_only'}, {'stuck_learning': 'both'},
                   {'stuck_learning': 'hold'}, {'sign_mode': 'velocity'},
                   {'v_eps': [0.05] * n}, {'mass': 2.5, 'coupled': False}):
        common = dict(base, **shared)
        if model == 'two_link':
            common.pop('mass', None)
        groups.append(common)
    sections = []
    for i in range(count):
        common = groups[i % len(groups)]
        values = dict(common, shape=[str(rng.choice(['power', 'exponential', 'log_sigmoid']))
                                     for _ in range(n)],
                      k=[float(rng.uniform(1.0, 400.0)) for _ in range(n)],
                      mu=[float(rng.choice([0.5, 1.0, 2.0, 3.0])) for _ in range(n)],
                      khat_initial=[float(rng.uniform(0.0, 120.0)) for _ in range(n)],
                      khat_max=[float(rng.choice([1e4, 90.0])) for _ in range(n)])
        sections.append(validate_section('estimator', values))
    return sections


@pytest.mark.parametrize('model, n', [('single_mass', 1), ('single_mass', 3), ('two_link', 2)])
def test_batch_equals_loop_on_random_settings_and_states(model, n):
    rng = np.random.default_rng(11 + n)
    stamps, x, v, u = _random_states(rng, 600, n)
    sections = _random_sections(rng, 200 if n != 3 else 60, n, model)
    batched = replay(sections, stamps, x, v, u, gap_ns=2_000_000)
    looped = replay(sections, stamps, x, v, u, gap_ns=2_000_000, batch=False)
    assert set(batched.methods) == {'batch'}
    np.testing.assert_allclose(batched.khat, looped.khat, rtol=1e-12, atol=1e-9)
    moved = np.abs(looped.khat[:, -1] - looped.khat[:, 0]) > 1.0
    assert moved.mean() > 0.5            # the updates ran (not a pair of constants)


def test_error_recursion_on_states_integrated_here():
    """Single mass moving forward: e_{k+1} = (1 - sigma_k dt / m) e_k, sigma the chord."""
    kc, m, dt, k, mu = 37.0, 2.0, 1e-3, 60.0, 1.5
    steps = 3000
    v = np.empty(steps)
    u = np.zeros(steps)
    v[0] = 1.0
    for i in range(1, steps):             # the effort over the step ending at t_i
        u[i] = kc + 1.5 * m * math.cos(3.0 * i * dt)
        v[i] = v[i - 1] + (u[i] - kc) * dt / m
    section = validate_section('estimator', {'law': 'lyapunov', 'mass': m,
                                             'shape': ['exponential'], 'k': [k], 'mu': [mu]})
    stamps = np.arange(steps, dtype=np.int64) * 1_000_000
    got = replay([section], stamps, np.zeros((steps, 1)), v[:, None], u[:, None]).khat[0, :, 0]
    e = kc
    expected = [kc - e]
    for i in range(1, steps):
        g0, g1 = -k * math.exp(-mu * v[i - 1]), -k * math.exp(-mu * v[i])
        e *= 1.0 - (g1 - g0) / (v[i] - v[i - 1]) * dt / m
        expected.append(kc - e)
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-7)
    assert abs(got[-1] - kc) < 1e-3 * kc


def test_replay_times_restart_after_a_gap():
    stamps = np.array([5_000, 1_005_000, 2_005_000, 60_005_000, 61_005_000], dtype=np.int64)
    t, dt, restart = replay_times(stamps, gap_ns=50_000_000)
    np.testing.assert_array_equal(t, [0.0, 0.001, 0.002, 0.06, 0.061])
    np.testing.assert_array_equal(dt, [0.0, 0.001, 0.001, 0.0, 0.001])
    np.testing.assert_array_equal(restart, [False, False, False, True, False])
    _, dt_all, none = replay_times(stamps)
    assert dt_all[3] == pytest.approx(0.058) and not none.any()


def test_laws_that_need_the_reference_are_refused():
    section = validate_section('estimator', {'law': 'gradient'})
    with pytest.raises(ReplayError, match='needs the reference'):
        replay([section], np.zeros(3, dtype=np.int64), np.zeros((3, 1)), np.zeros((3, 1)),
               np.zeros((3, 1)))


def test_fixed_law_replays_its_constant():
    section = validate_section('estimator', {'law': 'fixed', 'khat_initial': [12.5]})
    out = replay([section], np.arange(4, dtype=np.int64) * 10**6, np.zeros((4, 1)),
                 np.ones((4, 1)), np.ones((4, 1)))
    assert out.methods == ['loop'] and np.all(out.khat == 12.5)


def test_batches_are_split_into_chunks(monkeypatch):
    import adaptive_friction_ros.core.replay as module
    scenario, _, stamps, x, v, u = _run('fig3a')
    gains = (20.0, 60.0, 100.0, 140.0, 180.0)
    sections = [_variant(scenario.params['estimator'], k=k) for k in gains]
    whole = replay(sections, stamps[:2000], x[:2000], v[:2000], u[:2000])
    monkeypatch.setattr(module, 'BATCH_CHUNK', 2)
    split = replay(sections, stamps[:2000], x[:2000], v[:2000], u[:2000])
    assert split.methods == ['batch'] * 5
    np.testing.assert_array_equal(split.khat, whole.khat)
