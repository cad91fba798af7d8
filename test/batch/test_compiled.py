"""
The compiled plants (numba) against the numpy batch plants and the scalar code.

:mod:`sim_plant.arm_kernel` is the scalar plant's arm step written as loops over runs and
compiled, :mod:`sim_plant.coulomb_kernel` its Coulomb step (the compiled arm terms:
test/core/test_arm_terms_loop.py).  Expected values come from the scalar plant's general
code (``ClosedLoop.run(fast=False)``, lists of floats) and from the numpy batch plant
(``compiled=False``); the random settings cover every friction law, viscous and Stribeck
terms, saturation and 1, 4 or 10 substeps, and are checked to stick, break away and
reverse, which the kernel's event loop and stick/slip test decide.
"""

from __future__ import annotations

from adaptive_friction_ros.batch.engine import run_group
from adaptive_friction_ros.batch.groups import build_group
from adaptive_friction_ros.batch.runner import plan
from adaptive_friction_ros.core import compiled
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import build_closed_loop, simulate
from afr_testing import level_at_least_zero
import numpy as np
import pytest
from sim_plant import arm_kernel

numba = pytest.importorskip('numba')

LAWS = ['constant', 'time_periodic', 'position_periodic']


def _arm_settings(rng: np.random.Generator) -> list[str]:
    """Return fig5 overrides: a friction law, kc, viscous, Stribeck, limits, motions."""
    law = rng.choice(LAWS)
    kc = [rng.uniform(0.0, 600.0), rng.uniform(0.0, 200.0)]
    sets = [f'plant.friction_law={law}', f'plant.kc=[{kc[0]!r}, {kc[1]!r}]',
            *level_at_least_zero(law, min(kc)),
            f'plant.substeps={int(rng.choice([1, 4, 10]))}',
            f'plant.initial_velocity=[{float(rng.choice([0.0, rng.uniform(-1, 1)]))!r}, '
            f'{float(rng.choice([0.0, rng.uniform(-1, 1)]))!r}]',
            f'reference.amplitude=[{rng.uniform(0.02, 1.5)!r}, {rng.uniform(0.02, 5.0)!r}]',
            f'reference.shape={rng.choice(["sine", "square", "constant"])}',
            f'estimator.k=[{rng.uniform(1.0, 300.0)!r}, {rng.uniform(1.0, 300.0)!r}]',
            f'estimator.khat_initial=[{rng.uniform(0.0, 500.0)!r}, 0.0]',
            f'controller.kp={rng.uniform(50.0, 400.0)!r}']
    if rng.uniform() < 0.5:
        sets.append(f'plant.viscous=[{rng.uniform(0.0, 20.0)!r}, {rng.uniform(0.0, 5.0)!r}]')
    if rng.uniform() < 0.5:
        sets += [f'plant.stribeck_excess=[{rng.uniform(0.0, 80.0)!r}, '
                 f'{rng.uniform(0.0, 30.0)!r}]',
                 f'plant.stribeck_velocity={rng.uniform(0.005, 0.2)!r}']
    if rng.uniform() < 0.4:
        sets.append(f'plant.effort_limit=[{rng.uniform(100.0, 900.0)!r}, '
                    f'{rng.uniform(50.0, 300.0)!r}]')
    return sets


@pytest.fixture(scope='module')
def random_arms() -> list:
    rng = np.random.default_rng(20261221)
    return [load_scenario('fig5', _arm_settings(rng), duration=0.4) for _ in range(36)]


def _groups(scenarios: list) -> list[list]:
    return [[scenarios[i] for i in chunk] for chunk in plan(scenarios).chunks]


def test_simulate_of_random_arms_steps_the_compiled_plant_to_the_bit(random_arms):
    for scenario in random_arms[:12]:
        got = build_closed_loop(scenario).run(scenario.steps, compiled=True)
        assert np.array_equal(got.x, simulate(scenario).x)
        expected = build_closed_loop(scenario).run(scenario.steps, compiled=False)
        for name in ('x', 'v', 'khat', 'u', 'kc'):
            assert np.array_equal(getattr(got, name), getattr(expected, name)), name


def test_the_arm_plant_is_compiled_when_numba_is_installed():
    scenarios = [load_scenario('fig5')]
    assert build_group(scenarios)['plant'].compiled
    assert not build_group(scenarios, compiled=False)['plant'].compiled


def test_compiled_arm_plant_equals_the_numpy_plant_to_the_bit(random_arms):
    groups = _groups(random_arms)
    laws = {g[0].params['plant']['friction_law'] for g in groups}
    assert laws == set(LAWS)
    for group in groups:
        fast, slow = run_group(group, compiled=True), run_group(group, compiled=False)
        for name in ('x', 'v', 'khat', 'u', 'kc'):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name


def test_compiled_arm_plant_equals_the_general_loop_through_sticks_and_reversals(
        random_arms):
    stuck = breakaway = reversal = saturated = 0
    for group in _groups(random_arms):
        out = run_group(group, compiled=True)
        for i, scenario in enumerate(group):
            expected = build_closed_loop(scenario).run(scenario.steps, fast=False)
            for name in ('x', 'v', 'khat', 'u'):
                assert np.array_equal(getattr(out, name)[:, i, :], getattr(expected, name)), \
                    (name, scenario.params['plant']['friction_law'])
            for j in range(2):
                v = expected.v[:, j]
                rest = v == 0.0
                stuck += bool(rest[1:].any())
                breakaway += bool(np.any(rest[:-1] & ~rest[1:]))
                signs = np.sign(v[v != 0.0])
                reversal += bool(np.any(signs[1:] != signs[:-1]))
            limit = scenario.params['plant']['effort_limit']
            saturated += any(lim > 0.0 and np.any(np.abs(expected.u[:, j]) > lim)
                             for j, lim in enumerate(limit))
    assert min(stuck, breakaway, reversal) >= 10 and saturated >= 3, \
        (stuck, breakaway, reversal, saturated)


def test_without_numba_the_numpy_plant_serves_and_asking_for_the_compiled_one_fails(
        monkeypatch):
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    masses = [load_scenario('fig3a', duration=0.05)]
    assert not build_group(masses)['plant'].compiled
    with pytest.raises(compiled.UnavailableError, match='the compiled Coulomb step'):
        build_group(masses, compiled=True)
    scenarios = [load_scenario('fig5', duration=0.05)]
    assert not build_group(scenarios)['plant'].compiled
    with pytest.raises(compiled.UnavailableError, match='pip install numba'):
        build_group(scenarios, compiled=True)
    plant = build_group(scenarios, compiled=False)['plant']
    fr = plant.friction
    arguments = arm_kernel.kernel_arguments(
        law=fr.law, arm=plant.arm, kc=fr.kc, viscous=fr.viscous, excess=fr.excess, vs=1.0,
        amp0=0.0, amp1=0.0, switch=0.0, omega=0.0, harmonics=[], period=1.0, runs=1)
    with pytest.raises(compiled.UnavailableError, match='the compiled arm step'):
        arm_kernel.arm_steps(plant._th, plant._w, np.zeros((2, 1)), 0.0, 1e-4, 1, arguments)


@pytest.mark.parametrize('tau, want', [
    # joint 1 alone slides (a2 = 200 - 100); both would give a1 = (1 (600 - 500) - 3 (200 -
    # 100)) / 8 < 0 against its direction
    ((600.0, 200.0), (0.0, 100.0)),
    # joint 1 slides back; holding joint 0 would take 300 + 3 100 = 600 > 500: it is dragged
    # forward, a = M^-1 (300 - 500, -200 + 100) = (12.5, -137.5)
    ((300.0, -200.0), (12.5, -137.5)),
    # joint 0 breaks away forward, then joint 1: together a1 = (1000 - 3 700) / 8 < 0, so
    # joint 0 is held again (forward barred); it would take 1500 - 3 700 = -600: it slides
    # backwards, a = M^-1 (1500 + 500, 800 - 100) = (-12.5, 737.5)
    ((1500.0, 800.0), (-12.5, 737.5)),
])
def test_compiled_stick_slip_of_the_arm_from_rest(tau, want):
    """
    No gravity, th = 0, links 2 / 1 kg, 2 / 1 m: M = [[17, 3], [3, 1]]; kc = 500 / 100.

    One 1 ms step from rest of two runs at once: the velocities are a dt (M and V change
    little in 1 ms); a joint that stays stuck is exactly at rest.
    """
    sets = ['plant.kc=[500.0, 100.0]', 'plant.gravity=0.0', 'plant.initial_position=[0, 0]',
            'plant.initial_velocity=[0, 0]', 'plant.link_masses=[2.0, 1.0]',
            'plant.link_lengths=[2.0, 1.0]']
    scenarios = [load_scenario('fig5', sets, duration=0.01)] * 2
    plant = build_group(scenarios, compiled=True)['plant']
    assert plant.compiled
    plant.step(np.array([tau, tau]), 1_000_000)
    for run in (0, 1):
        assert plant.v[run].tolist() == [pytest.approx(a * 1e-3, rel=1e-5, abs=1e-300)
                                         for a in want], run


def _mass_settings(rng: np.random.Generator) -> list[str]:
    """Return fig3a overrides for the closed-form Coulomb plant: sticks, stops, limits."""
    sets = [f'plant.kc={rng.uniform(0.0, 800.0)!r}', f'plant.mass={rng.uniform(0.2, 5.0)!r}',
            f'plant.initial_velocity={float(rng.choice([0.0, rng.uniform(-2, 2)]))!r}',
            f'reference.amplitude={rng.uniform(0.01, 1.5)!r}',
            f'reference.shape={rng.choice(["sine", "square", "constant"])}',
            f'estimator.k={rng.uniform(1.0, 300.0)!r}']
    if rng.uniform() < 0.4:
        sets.append(f'plant.effort_limit={rng.uniform(20.0, 600.0)!r}')
    return sets


def test_compiled_coulomb_plant_equals_the_numpy_plant_and_the_scalar_one():
    rng = np.random.default_rng(11)
    scenarios = [load_scenario('fig3a', _mass_settings(rng), duration=0.5) for _ in range(40)]
    assert build_group(scenarios[:1])['plant'].compiled
    stuck = breakaway = 0
    for group in _groups(scenarios):
        fast, slow = run_group(group, compiled=True), run_group(group, compiled=False)
        for name in ('x', 'v', 'khat', 'u'):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
        for i, scenario in enumerate(group):
            expected = build_closed_loop(scenario).run(scenario.steps, fast=False)
            assert np.array_equal(fast.x[:, i, :], expected.x)
            assert np.array_equal(fast.v[:, i, :], expected.v)
            rest = expected.v[:, 0] == 0.0
            stuck += bool(rest[1:].any())
            breakaway += bool(np.any(rest[:-1] & ~rest[1:]))
    assert stuck >= 10 and breakaway >= 10, (stuck, breakaway)


@pytest.mark.parametrize('x0, v0, u, kc, m, dt, want', [
    # moving on: a = (30 - 50) / 2 = -10, no stop within 0.01 s from v = 1
    (0.0, 1.0, 30.0, 50.0, 2.0, 0.01, (0.01 - 0.5 * 10 * 1e-4, 1.0 - 0.1)),
    # stops at t_s = 1 / 50 = 0.02 (at x = 0.01) and |u| = 0 <= kc holds it
    (0.0, 1.0, 0.0, 50.0, 1.0, 0.1, (0.01, 0.0)),
    # from rest, |u| = 60 > 50 breaks away: a = 10 / 2
    (1.0, 0.0, 60.0, 50.0, 2.0, 0.1, (1.0 + 0.5 * 5.0 * 0.01, 0.5)),
    # from rest within kc: held exactly
    (1.0, 0.0, -50.0, 50.0, 2.0, 0.1, (1.0, 0.0)),
    # backwards at 1 m/s, u = 100: a = 150 until t_s = 1/150, then a = 50 for the rest
    (0.0, -1.0, 100.0, 50.0, 1.0, 0.1,
     (-0.5 / 150 + 25.0 * (0.1 - 1 / 150) ** 2, 50.0 * (0.1 - 1 / 150))),
])
def test_compiled_coulomb_step_has_the_closed_form_motion(x0, v0, u, kc, m, dt, want):
    from sim_plant.coulomb_kernel import coulomb_steps

    rows = [np.full((2, 3), value) for value in (x0, v0, u, kc, m)]
    x, v = coulomb_steps(*rows, dt)
    assert x.shape == v.shape == (2, 3)
    assert x.tolist() == [[pytest.approx(want[0], rel=1e-12, abs=1e-15)] * 3] * 2
    assert v.tolist() == [[pytest.approx(want[1], rel=1e-12, abs=1e-15)] * 3] * 2
    # a joint-major (Fortran) input gives the same values in its own layout
    fx, fv = coulomb_steps(*(np.asfortranarray(r) for r in rows), dt)
    assert np.array_equal(fx, x) and np.array_equal(fv, v)
