"""
The fused one-joint loop equals the general n-joint loop to the bit.

It is chosen only where it covers the objects (adaptive_friction_ros/fastloop/,
sim_plant/scalar_mass.py).

The reference is the general loop, ``ClosedLoop.run(fast=False)``: the core objects' own
methods, step by step (itself checked against independent implementations in
test_closed_loop_independent.py).  The overrides drive the runs through sticking, breakaway,
reversal, saturation of the plant and of the controller, every shape and sign mode, the
substepped friction laws and the periodic law's off-grid samples.
"""

from __future__ import annotations

from adaptive_friction_ros.core.control import FeedbackLinearization
from adaptive_friction_ros.core.scenarios import list_scenarios, load_scenario
from adaptive_friction_ros.core.trace import FIELDS
from adaptive_friction_ros.fastloop.scalar_loop import scalar_loop
from adaptive_friction_ros.simulator import build_closed_loop
import numpy as np
import pytest

#: the scenarios under config/scenarios/ the fused loop covers; the rest run the general loop
COVERED = {'fig2_nocomp', 'fig2_nofriction', 'fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c',
           'fig4e', 'fig6', 'fig6_gradient', 'fig8_gradient'}

#: (scenario, overrides, duration s): sticking, breakaway, reversal, saturation, every branch
CASES = [
    ('fig3a', [], 3.0),
    ('fig3a', ['plant.effort_limit=[60.0]'], 2.0),               # plant saturates: sticks
    ('fig3a', ['controller.effort_limit=[70.0]'], 2.0),          # the command saturates
    ('fig3a', ['estimator.shape=[log_sigmoid]', 'estimator.stuck_learning=both'], 2.0),
    ('fig3a', ['estimator.stuck_learning=hold', 'estimator.khat_max=[40.0]'], 2.0),
    ('fig3a', ['estimator.sign_mode=velocity', 'controller.sign_mode=velocity'], 2.0),
    ('fig3a', ['controller.compensate=false'], 1.0),
    ('fig3a', ['reference.shape=[sine]', 'reference.offset=[0.3]'], 2.0),
    ('fig3a', ['reference.shape=[constant]', 'reference.offset=[0.5]'], 1.0),
    ('fig3a', ['plant.viscous=[3.0]'], 2.0),                     # substeps, kc constant
    ('fig3a', ['plant.stribeck_excess=[20.0]', 'plant.viscous=[1.0]'], 2.0),
    ('fig3a', ['plant.initial_velocity=[-0.5]', 'plant.initial_position=[0.4]'], 1.0),
    ('fig3c', [], 3.0),                                          # starts stuck, breaks away
    ('fig3e', [], 3.0),
    ('fig4a', [], 2.0),
    ('fig4c', [], 2.0),                                          # stays stuck
    ('fig4e', [], 2.0),
    ('fig2_nocomp', [], 2.0),
    ('fig2_nofriction', [], 2.0),
    ('fig6', [], 5.0),                                           # kc(t) switches at 4 s
    ('fig6', ['estimator.memory_filter=true'], 3.0),
    ('fig6', ['estimator.memory_projection=true', 'estimator.khat_max=[60.0]'], 3.0),
    ('fig6', ['estimator.period_T=2.0005'], 3.0),                # samples off the grid
    ('fig6', ['plant.effort_limit=[70.0]', 'controller.effort_limit=[65.0]',
              'estimator.effort_limit=[65.0]'], 3.0),            # anti-windup holds
    ('fig6', ['plant.viscous=[2.0]'], 2.0),
    ('fig6', ['estimator.sign_mode=velocity', 'controller.sign_mode=velocity'], 2.0),
    ('fig6_gradient', [], 3.0),
    ('fig6_gradient', ['plant.effort_limit=[70.0]', 'controller.effort_limit=[65.0]',
                       'estimator.effort_limit=[65.0]'], 2.0),
    ('fig8_gradient', [], 3.0),                                  # kc(x) in the substeps
]


def _general(scenario):
    return build_closed_loop(scenario).run(scenario.steps, fast=False)


def _assert_same(fast, general):
    for name in ('t',) + FIELDS:
        a, b = getattr(fast, name), getattr(general, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        assert np.array_equal(a, b), (name, np.max(np.abs(a - b)))
    assert fast.meta == general.meta and fast.joints == general.joints
    assert fast.dt == general.dt and fast.scenario == general.scenario


@pytest.mark.parametrize('name, overrides, duration', CASES,
                         ids=[f'{c[0]}-{i}' for i, c in enumerate(CASES)])
@pytest.mark.parametrize('compiled', [False, True], ids=['floats', 'compiled'])
def test_fused_loop_equals_the_general_loop(name, overrides, duration, compiled):
    """``compiled``: kc(t)'s moving substeps and kc column by numba (sim_plant.mass_kernel)."""
    if compiled:
        pytest.importorskip('numba')
    scenario = load_scenario(name, overrides, duration=duration)
    loop = build_closed_loop(scenario)
    assert scalar_loop(loop) is not None, 'the case should be covered'
    _assert_same(loop.run(scenario.steps, compiled=compiled), _general(scenario))


def test_the_cases_stick_break_away_reverse_and_saturate():
    """The cases above do reach the branches they are there for (else they test less)."""
    stuck = load_scenario('fig3c', duration=3.0)
    trace = build_closed_loop(stuck).run(stuck.steps)
    v = trace.v[:, 0]
    assert np.sum(v == 0.0) > 10 and np.sum(v > 0.0) > 10 and np.sum(v < 0.0) > 10
    sat = load_scenario('fig3a', ['plant.effort_limit=[60.0]'], duration=2.0)
    loop = build_closed_loop(sat)
    trace = loop.run(sat.steps)
    assert np.max(np.abs(trace.u)) > 60.0 and loop.plant.saturated in (True, False)
    off = load_scenario('fig6', ['estimator.period_T=2.0005'], duration=0.01)
    width = off.params['estimator']['period_T'] / round(off.params['estimator']['period_T']
                                                        * 1000.0)
    q = np.arange(10) * 1e-3 / width
    assert np.max(np.abs(q - np.round(q))) > 1e-6          # really off the grid


@pytest.mark.parametrize('name', list_scenarios())
def test_every_scenario_runs_the_same_either_way(name):
    scenario = load_scenario(name, duration=1.0)
    loop = build_closed_loop(scenario)
    assert (scalar_loop(loop) is not None) == (name in COVERED), name
    _assert_same(loop.run(scenario.steps), _general(scenario))


@pytest.mark.parametrize('name', ['fig3a', 'fig6', 'fig6_gradient', 'fig3c'])
def test_the_fused_loop_leaves_the_objects_where_the_general_one_does(name):
    """Two fused half runs equal one general run, and the objects end in the same state."""
    scenario = load_scenario(name, duration=0.6)
    general = build_closed_loop(scenario)
    whole = general.run(600, fast=False)
    loop = build_closed_loop(scenario)
    first, second = loop.run(300), loop.run(300)
    for field in ('t',) + FIELDS:
        joined = np.concatenate([getattr(first, field), getattr(second, field)])
        assert np.array_equal(joined, getattr(whole, field)), field
    for part in ('plant', 'estimator', 'controller'):
        a, b = vars(getattr(loop, part)), vars(getattr(general, part))
        for key, value in b.items():
            if key in ('_substeps', '_accelerations', '_substep', 'shapes', 'dynamics',
                       'friction'):
                continue
            assert a[key] == value, (part, key)
    assert loop._last_ns == general._last_ns


@pytest.mark.parametrize('compiled', [False, True], ids=['floats', 'compiled'])
def test_a_negative_kc_t_built_around_the_checks_holds_a_joint_under_no_force(compiled):
    """
    The parameter checks refuse kc(t) < 0; core objects built past them still agree.

    kc(t) = 5 + 8 sin(pi t) < 0 for t in (1.22, 1.78) s, the joint at rest at its constant
    target with u = 0: Plant._modes gives sgn(0) = 0 (held), and so must the fused plant.
    """
    if compiled:
        pytest.importorskip('numba')
    scenario = load_scenario('fig6', ['plant.kc=[5.0]', 'plant.kc_time_amplitudes=[5.0, 5.0]',
                                      'reference.shape=[constant]'], duration=2.0)
    loops = [build_closed_loop(scenario) for _ in range(2)]
    for loop in loops:
        loop.plant.friction.time_amplitudes = (8.0, 8.0)
    fast = loops[0].run(scenario.steps, compiled=compiled)
    _assert_same(fast, loops[1].run(scenario.steps, fast=False))
    assert np.min(fast.kc) < -2.0 and np.all(fast.v == 0.0)


def test_a_spy_or_a_subclass_falls_back_to_the_general_loop():
    scenario = load_scenario('fig3a', duration=0.05)
    loop = build_closed_loop(scenario)
    seen = []
    update = loop.estimator.update

    def spy(**kw):
        seen.append(kw['t'])
        return update(**kw)
    loop.estimator.update = spy
    assert scalar_loop(loop) is None
    loop.run(scenario.steps)
    assert len(seen) == scenario.steps

    class Louder(FeedbackLinearization):
        pass
    loop = build_closed_loop(scenario)
    loop.controller = Louder(scenario.params['controller'])
    assert scalar_loop(loop) is None
    _assert_same(loop.run(scenario.steps), _general(scenario))


@pytest.mark.parametrize('name, overrides', [
    ('fig3a_encoder', []),                                 # sensor model, dead zone
    ('fig3e_noisy', []),
    ('fig8', []),                                          # the state-periodic law
    ('fig5', []),                                          # two joints
    ('fig3a', ['estimator.v_eps=[0.01]']),                 # the estimator's dead zone
    ('fig3a', ['controller.v_eps=[0.01]']),                # a real sensor's direction
    ('fig3a', ['estimator.velocity_estimate=difference']),
])
def test_what_is_not_covered_runs_the_general_loop(name, overrides):
    scenario = load_scenario(name, overrides, duration=0.3)
    loop = build_closed_loop(scenario)
    assert scalar_loop(loop) is None
    _assert_same(loop.run(scenario.steps), _general(scenario))


def test_progress_and_an_empty_run_are_the_general_loops():
    scenario = load_scenario('fig3a', duration=0.1)
    calls = {True: [], False: []}
    for fast in (True, False):
        build_closed_loop(scenario).run(100, progress=lambda k, n, fast=fast:
                                        calls[fast].append((k, n)), fast=fast)
    assert calls[True] == calls[False] and calls[True][-1] == (100, 100)
    assert len(calls[True]) == 21           # every 5th step and the last
    _assert_same(build_closed_loop(scenario).run(0),
                 build_closed_loop(scenario).run(0, fast=False))
