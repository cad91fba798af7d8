"""
The arm's float forms equal the general n-joint code to the bit.

Covered: the coupled Lyapunov update and computed torque
(adaptive_friction_ros/fastloop/arm_laws.py), the two-link substeps in floats
(sim_plant/arm_substep.py, ``compiled=False``) and compiled (``sim_plant.arm_scalar_step.
scalar_arm_step``, with numba).

The reference is the general path: ``ClosedLoop.run(fast=False)`` (the core objects' own
update and compute) on a plant whose substeps are the general event loop (the instance's
float substeps removed, so ``Plant._substeps`` calls ``Plant._substep`` every substep).
"""

from __future__ import annotations

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.core.trace import FIELDS
from adaptive_friction_ros.fastloop.arm_laws import arm_controller, arm_estimator
from adaptive_friction_ros.simulator import build_closed_loop
import numpy as np
import pytest

CASES = [
    ('fig5', [], 4.0),                       # joint 1 sticks at every reversal
    ('fig5_fast', [], 2.0),
    ('fig5_nocomp', [], 2.0),
    ('fig5', ['estimator.coupled=false'], 2.0),
    ('fig5', ['estimator.stuck_learning=both', 'estimator.shape=[power, log_sigmoid]'], 2.0),
    ('fig5', ['estimator.stuck_learning=hold'], 2.0),
    ('fig5', ['estimator.sign_mode=velocity', 'controller.sign_mode=velocity'], 2.0),
    ('fig5', ['controller.effort_limit=[900.0, 150.0]'], 2.0),
    ('fig5', ['plant.effort_limit=[800.0, 120.0]'], 2.0),
    ('fig5', ['plant.viscous=[5.0, 1.0]', 'plant.stribeck_excess=[50.0, 10.0]'], 2.0),
    ('fig5', ['plant.friction_law=time_periodic'], 2.0),
    ('fig5', ['plant.friction_law=position_periodic'], 1.0),
    ('fig5', ['controller.compensate=false', 'estimator.khat_max=[300.0, 80.0]'], 2.0),
    ('fig5', ['reference.shape=[square, sine]'], 2.0),
    ('fig5', ['plant.initial_velocity=[0.5, -1.0]'], 1.0),
]


def _general(scenario):
    loop = build_closed_loop(scenario)
    if '_substeps' in vars(loop.plant):
        del loop.plant._substeps              # the class's loop over the general _substep
    return loop.run(scenario.steps, fast=False), loop


@pytest.mark.parametrize('compiled', [False, True], ids=['floats', 'compiled'])
@pytest.mark.parametrize('name, overrides, duration', CASES,
                         ids=[f'{c[0]}-{i}' for i, c in enumerate(CASES)])
def test_the_arm_float_forms_equal_the_general_code(name, overrides, duration, compiled):
    if compiled:
        pytest.importorskip('numba')
    scenario = load_scenario(name, overrides, duration=duration)
    loop = build_closed_loop(scenario)
    fast = loop.run(scenario.steps, compiled=compiled)
    general, reference = _general(scenario)
    for field in ('t',) + FIELDS:
        a, b = getattr(fast, field), getattr(general, field)
        assert np.array_equal(a, b), (field, np.max(np.abs(a - b)))
    assert fast.meta == general.meta
    for part in ('estimator', 'controller'):
        a, b = vars(getattr(loop, part)), vars(getattr(reference, part))
        for key in ('khat', '_x', '_v', '_u', '_dt', 'direction', 'saturated'):
            if key in b:
                assert a[key] == b[key], (part, key)
    assert loop.plant.x == reference.plant.x and loop.plant.v == reference.plant.v
    assert all(type(a) is float for a in loop.plant.x + loop.plant.v)
    for key in ('t_ns', 'u_applied', 'saturated'):
        assert getattr(loop.plant, key) == getattr(reference.plant, key), key


def test_the_cases_reach_sticking_breakaway_and_reversal():
    scenario = load_scenario('fig5', duration=4.0)
    trace = build_closed_loop(scenario).run(scenario.steps)
    v = trace.v[:, 0]
    assert np.sum(v == 0.0) > 50                         # stuck for whole steps
    assert np.sum(np.diff(np.sign(v[v != 0.0])) != 0) >= 3   # reversals


def test_the_compiled_arm_step_serves_only_a_bare_two_link_plant(monkeypatch):
    pytest.importorskip('numba')
    from adaptive_friction_ros.core import compiled
    from sim_plant.arm_scalar_step import scalar_arm_step

    assert scalar_arm_step(build_closed_loop(load_scenario('fig5', duration=0.1)).plant)
    assert scalar_arm_step(build_closed_loop(load_scenario('fig6', duration=0.1)).plant) \
        is None
    # a sensor model wraps the plant: the wrapper's step is not the plant's
    assert scalar_arm_step(build_closed_loop(load_scenario('fig5_encoder',
                                                           duration=0.1)).plant) is None
    spied = build_closed_loop(load_scenario('fig5', duration=0.1)).plant
    spied.step = spied.step
    assert scalar_arm_step(spied) is None
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    assert scalar_arm_step(build_closed_loop(load_scenario('fig5', duration=0.1)).plant) \
        is None


def test_what_the_arm_forms_do_not_cover_keeps_the_core_methods():
    single = build_closed_loop(load_scenario('fig3a', duration=0.1))
    assert arm_estimator(single.estimator) is None and arm_controller(single.controller) is None
    arm = build_closed_loop(load_scenario('fig5', ['estimator.v_eps=[0.01, 0.01]',
                                                   'controller.v_eps=[0.01, 0.01]'],
                                          duration=0.1))
    assert arm_estimator(arm.estimator) is None and arm_controller(arm.controller) is None
    arm = build_closed_loop(load_scenario('fig5', duration=0.1))
    assert arm_estimator(arm.estimator) is not None
    arm.estimator.update = arm.estimator.update          # an instance's own method: a spy
    assert arm_estimator(arm.estimator) is None


def test_asking_simulate_for_the_compiled_arm_without_numba_is_an_error(monkeypatch):
    from adaptive_friction_ros.core import compiled

    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    scenario = load_scenario('fig5', duration=0.01)
    with pytest.raises(compiled.UnavailableError, match='the compiled arm step'):
        build_closed_loop(scenario).run(scenario.steps, compiled=True)
    trace = build_closed_loop(scenario).run(scenario.steps)       # None: the floats serve
    assert trace.x.shape == (scenario.steps, 2)
