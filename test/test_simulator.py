"""Offline closed loop: lockstep step order, determinism, traces (DESIGN.md timing modes)."""

from __future__ import annotations

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.references import make_reference
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import build_closed_loop, simulate
from adaptive_friction_ros.core.trace import FIELDS, Trace
import numpy as np
import pytest
from sim_plant.models import make_plant


def test_closed_loop_is_the_lockstep_step_order():
    """Re-run the four core objects by hand in the documented order: bit-identical."""
    scenario = load_scenario('fig3a', duration=0.5)
    trace = simulate(scenario)
    p = scenario.params
    plant, ref = make_plant(p['plant']), make_reference(p['reference'])
    est, ctrl = make_estimator(p['estimator']), make_controller(p['controller'])
    assert trace.n_steps == scenario.steps == 500
    for k in range(scenario.steps):
        t = plant.t_ns / 1e9
        assert plant.t_ns == k * scenario.dt_ns and trace.t[k] == t
        sample = ref.sample(t)
        khat = est.update(t=t, dt=0.0 if k == 0 else 1e-3, x=plant.x, v=plant.v,
                          u=plant.u_applied, ref=sample)
        u = ctrl.compute(x=plant.x, v=plant.v, ref=sample, khat=khat)
        assert trace.x[k, 0] == plant.x[0] and trace.v[k, 0] == plant.v[0]
        assert trace.xd[k, 0] == sample[0][0] and trace.khat[k, 0] == khat[0]
        assert trace.u[k, 0] == u[0] and trace.kc[k, 0] == plant.true_kc()[0]
        plant.step(u, scenario.dt_ns)


def test_runs_are_deterministic_and_the_trace_round_trips(tmp_path):
    scenario = load_scenario('fig5', duration=0.3)
    a, b = simulate(scenario), simulate(scenario)
    for name in ('t',) + FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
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
