"""
sim_plant/mass_kernel.py: a single mass's moving substeps under kc(t), interpreted and compiled.

Expected values come from the midpoint rule's closed form for a constant force (exact up to
rounding: the acceleration is constant inside a substep), from the index of the first
substep whose velocity would change sign (counted independently), from
``FrictionModel.level``, and from the general n-joint loop (``ClosedLoop.run(fast=False)``)
over random fig6 settings that stick, break away and reverse.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core import compiled
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.core.trace import FIELDS
from adaptive_friction_ros.simulator import build_closed_loop
import numpy as np
import pytest
from sim_plant import mass_kernel
from sim_plant.friction import FrictionModel

H, N = 1e-4, 10


def _forms() -> list:
    forms = [mass_kernel.moving_substeps]
    if compiled.AVAILABLE:
        forms.append(mass_kernel.compiled_moving_substeps())
    return forms


@pytest.mark.parametrize('form', _forms(), ids=['floats', 'compiled'][:len(_forms())])
def test_a_constant_level_is_the_closed_form_of_constant_acceleration(form):
    # kc 30 N, no amplitude, u 50 N, m 2 kg: a = 10 m/s^2 for the whole step
    th, w, k = form(0.25, 0.5, 50.0, 1.0, 0, H, N, 30.0, 0.0, 0.0, 4.0, math.pi, 2.0)
    t = N * H
    assert k == N
    assert w == pytest.approx(0.5 + 10.0 * t, rel=1e-13)
    assert th == pytest.approx(0.25 + 0.5 * t + 5.0 * t * t, rel=1e-13)
    # moving backwards the level pushes the other way: a = (u + kc) / m
    th, w, k = form(0.0, -0.5, 10.0, 1.0, 0, H, N, 30.0, 0.0, 0.0, 4.0, math.pi, 2.0)
    assert k == N and w == pytest.approx(-0.5 + 20.0 * t, rel=1e-13)


@pytest.mark.parametrize('form', _forms(), ids=['floats', 'compiled'][:len(_forms())])
def test_it_stops_before_the_substep_that_would_reverse_or_at_rest(form):
    # a = (0 - 40) / 1 = -40 m/s^2 from w = 0.013: w + (k + 1) h a < 0 first at k = 3
    w0, a = 0.013, -40.0
    first = next(k for k in range(N) if w0 + (k + 1) * H * a < 0.0)
    assert first == 3
    th, w, k = form(0.0, w0, 0.0, 0.0, 0, H, N, 40.0, 0.0, 0.0, 4.0, math.pi, 1.0)
    assert k == first
    assert w == pytest.approx(w0 + first * H * a, rel=1e-12)
    assert th == pytest.approx(w0 * first * H + 0.5 * a * (first * H) ** 2, rel=1e-12)
    # started at substep 5 of the step, or at rest: nothing taken
    assert form(0.1, 0.003, 0.0, 0.0, 5, H, N, 40.0, 0.0, 0.0, 4.0, math.pi, 1.0) == \
        (0.1, 0.003, 5)
    assert form(0.1, 0.0, 99.0, 0.0, 0, H, N, 40.0, 0.0, 0.0, 4.0, math.pi, 1.0) == \
        (0.1, 0.0, 0)
    assert form(0.1, 0.2, 0.0, 0.0, N, H, N, 40.0, 0.0, 0.0, 4.0, math.pi, 1.0) == \
        (0.1, 0.2, N)


@pytest.mark.parametrize('form', _forms(), ids=['floats', 'compiled'][:len(_forms())])
def test_the_amplitude_switches_at_the_midpoint_time(form):
    # kc(t) = 0 + a sin(pi/2 t / t) ... with omega t_m near pi / 2 the sine is about 1: the
    # early amplitude 0 and the late one 100 N tell the substeps before and after apart
    omega, t0 = math.pi / 2, 1.0
    switch = t0 + 4 * H + 0.5 * H           # substeps 0..4 early (t_m <= switch), 5..9 late
    th, w, k = form(0.0, 1.0, 0.0, t0, 0, H, N, 0.0, 0.0, 100.0, switch, omega, 1.0)
    expected = 1.0
    for j in range(N):
        tm = t0 + j * H + 0.5 * H
        expected -= H * (0.0 if tm <= switch else 100.0) * math.sin(omega * tm)
    assert k == N and w == pytest.approx(expected, rel=1e-13)
    assert 1.0 - w == pytest.approx(5 * H * 100.0, rel=1e-4)


@pytest.mark.skipif(not compiled.AVAILABLE, reason='numba is not installed')
def test_compiled_and_interpreted_are_the_same_bits():
    rng = np.random.default_rng(7)
    fast = mass_kernel.compiled_moving_substeps()
    for _ in range(2000):
        args = (rng.uniform(-1, 1), float(rng.choice([0.0, rng.uniform(-2, 2)])),
                rng.uniform(-200, 200), rng.uniform(0, 10), int(rng.integers(0, 11)),
                float(rng.choice([1e-4, 1e-3, 2.5e-4])), int(rng.choice([1, 4, 10])),
                rng.uniform(0, 100), rng.uniform(0, 30), rng.uniform(0, 30),
                rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(0.1, 5))
        assert fast(*args) == mass_kernel.moving_substeps(*args), args


def test_the_kc_column_is_the_friction_models_level():
    fr = FrictionModel(kc=[50.0], law='time_periodic', time_amplitudes=(5.0, 25.0),
                       time_switch=4.0, time_omega=math.pi)
    t = np.arange(0, 8000) * 1e-3
    out = np.empty_like(t)
    mass_kernel.time_levels(t, out, 50.0, 5.0, 25.0, 4.0, math.pi)
    assert out.tolist() == [fr.level(0, float(s), 0.0) for s in t]
    if compiled.AVAILABLE:
        again = np.empty_like(t)
        mass_kernel.compiled_time_levels()(t, again, 50.0, 5.0, 25.0, 4.0, math.pi)
        assert np.array_equal(again, out)


def _fig6_settings(rng: np.random.Generator) -> list[str]:
    kc = rng.uniform(0.0, 80.0)       # the amplitudes at most kc: kc(t) >= 0 (friction_params)
    sets = [f'plant.kc=[{kc!r}]',
            f'plant.kc_time_amplitudes=[{rng.uniform(0, kc)!r}, {rng.uniform(0, kc)!r}]',
            f'plant.kc_time_switch={rng.uniform(0.0, 1.0)!r}',
            f'plant.kc_time_omega={rng.uniform(0.5, 20.0)!r}',
            f'plant.substeps={int(rng.choice([1, 4, 10]))}',
            f'plant.initial_velocity=[{float(rng.choice([0.0, rng.uniform(-1, 1)]))!r}]',
            f'reference.amplitude=[{rng.uniform(0.01, 1.5)!r}]',
            f'reference.shape={rng.choice(["sine", "square", "constant"])}']
    if rng.uniform() < 0.4:
        limit = rng.uniform(40.0, 150.0)
        sets += [f'plant.effort_limit=[{limit!r}]', f'controller.effort_limit=[{limit!r}]']
    return sets


@pytest.mark.skipif(not compiled.AVAILABLE, reason='numba is not installed')
def test_random_kc_t_runs_compiled_are_the_general_loops_bits():
    rng = np.random.default_rng(20261222)
    stuck = reversals = 0
    for _ in range(12):
        scenario = load_scenario('fig6', _fig6_settings(rng), duration=1.2)
        fast = build_closed_loop(scenario).run(scenario.steps, compiled=True)
        general = build_closed_loop(scenario).run(scenario.steps, fast=False)
        for field in ('t',) + FIELDS:
            a, b = getattr(fast, field), getattr(general, field)
            assert np.array_equal(a, b), (scenario.params['plant'], field)
        v = fast.v[:, 0]
        stuck += int(np.sum(v == 0.0) > 5)
        reversals += int(np.sum(np.diff(np.sign(v[v != 0.0])) != 0) > 0)
    assert stuck >= 3 and reversals >= 6          # the event loop and stick/slip were reached


def test_asking_for_compiled_substeps_without_numba_is_an_error(monkeypatch):
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    scenario = load_scenario('fig6', duration=0.01)
    with pytest.raises(compiled.UnavailableError, match='the compiled plant substeps'):
        build_closed_loop(scenario).run(scenario.steps, compiled=True)
    with pytest.raises(compiled.UnavailableError, match='single-mass substeps'):
        mass_kernel.compiled_moving_substeps.__wrapped__()
    trace = build_closed_loop(scenario).run(scenario.steps)       # None: the floats serve
    assert trace.x.shape == (scenario.steps, 1)
