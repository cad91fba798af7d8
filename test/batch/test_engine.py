"""
The batch engine equals ``simulate`` run by run: paper scenarios and 200 random settings.

The expected values come from the independent scalar implementation
(:func:`adaptive_friction_ros.simulator.simulate`, one run at a time, lists of floats); the
tolerance is 1e-12 relative to the field's magnitude (at least 1).  The random settings are
checked to contain what makes the loop hard: runs that stick, break away, reverse and
saturate (counted on the simulate traces).
"""

from __future__ import annotations

from adaptive_friction_ros.batch.groups import batch_key, fallback_reason
from adaptive_friction_ros.batch.runner import plan, run_all
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
from afr_testing import level_at_least_zero
import numpy as np
import pytest

FIELDS = ('khat', 'x', 'v', 'u', 'xd', 'kc')
BATCHED = ['fig2_nocomp', 'fig2_nofriction', 'fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c',
           'fig4e']
ARM = ['fig5', 'fig5_fast', 'fig5_nocomp']
SECTION4 = ['fig6', 'fig6_gradient', 'fig8', 'fig8_gradient']
FALLBACK = ['fig3a_encoder', 'fig3a_noisy', 'fig3e_noisy', 'fig5_encoder', 'fig3a_mujoco',
            'fig5_mujoco', 'arm3_mujoco']


def _worst(trace, expected) -> dict[str, float]:
    """Return per field max |batch - simulate| / max(1, max |simulate|)."""
    out = {}
    for name in FIELDS:
        ref = getattr(expected, name)
        got = getattr(trace, name)
        assert got.shape == ref.shape, name
        out[name] = float(np.max(np.abs(got - ref))) / max(1.0, float(np.max(np.abs(ref))))
    return out


def test_paper_scenarios_batched_together_equal_simulate():
    scenarios = [load_scenario(name) for name in BATCHED]
    assert all(batch_key(s) is not None for s in scenarios)
    seen = set()
    for i, trace, engine in run_all(scenarios):
        assert engine == 'batch'
        seen.add(i)
        worst = _worst(trace, simulate(scenarios[i]))
        assert max(worst.values()) <= 1e-12, (BATCHED[i], worst)
        assert np.array_equal(trace.t, simulate(scenarios[i]).t)
    assert seen == set(range(len(BATCHED)))


def test_arm_scenarios_batched_equal_simulate():
    scenarios = [load_scenario(name) for name in ARM]
    assert len(plan(scenarios).chunks) == 2         # fig5 and fig5_fast step together
    for i, trace, engine in run_all(scenarios):
        assert engine == 'batch'
        worst = _worst(trace, simulate(scenarios[i]))
        assert max(worst.values()) <= 1e-12, (ARM[i], worst)


@pytest.mark.parametrize('name', SECTION4)
def test_section4_scenarios_batched_equal_simulate(name):
    scenario = load_scenario(name)              # 30 s each
    (i, trace, engine), = run_all([scenario])
    assert engine == 'batch'
    worst = _worst(trace, simulate(scenario))
    assert max(worst.values()) <= 1e-12, (name, worst)


def _random_section4(rng: np.random.Generator) -> tuple[str, list[str]]:
    """Return fig6 or fig8 with random gains, limits, grids and tables (section-4 laws)."""
    name = str(rng.choice(['fig6', 'fig8']))
    law = str(rng.choice(['gradient', 'periodic' if name == 'fig6' else 'state_periodic']))
    alpha, lam, mass = rng.uniform(3.0, 20.0), rng.uniform(3.0, 20.0), rng.uniform(0.5, 2.0)
    limit = float(rng.choice([0.0, rng.uniform(40.0, 200.0)]))
    plant_mass, kc = rng.uniform(0.5, 2.0), rng.uniform(0.0, 100.0)
    sets = [f'estimator.law={law}', f'estimator.alpha={alpha!r}', f'controller.alpha={alpha!r}',
            f'estimator.lambda={lam!r}', f'controller.lambda={lam!r}',
            f'estimator.mass={mass!r}', f'controller.mass={mass!r}',
            f'plant.mass={plant_mass!r}', f'plant.kc={kc!r}',
            *level_at_least_zero('time_periodic' if name == 'fig6' else 'position_periodic', kc),
            f'controller.effort_limit={limit!r}', f'estimator.effort_limit={limit!r}',
            f'estimator.gain_P={rng.uniform(10.0, 300.0)!r}',
            f'estimator.gradient_gain={rng.uniform(10.0, 300.0)!r}',
            f'estimator.khat_initial={rng.uniform(0.0, 60.0)!r}',
            f'estimator.sign_mode={rng.choice(["intent", "velocity"])}',
            f'controller.sign_mode={rng.choice(["intent", "velocity"])}',
            f'estimator.memory_projection={bool(rng.uniform() < 0.3)}',
            f'reference.amplitude={rng.uniform(0.02, 1.5)!r}',
            f'reference.shape={rng.choice(["sine", "square"])}']
    if law == 'periodic':
        sets += [f'estimator.period_T={float(rng.choice([2.0, rng.uniform(0.5, 3.0)]))!r}',
                 f'estimator.memory_filter={bool(rng.uniform() < 0.5)}']
    if law == 'state_periodic':
        sets += [f'estimator.cell_size={rng.uniform(0.001, 0.05)!r}',
                 f'estimator.position_period={float(rng.choice([0.0, 1.0, 0.37]))!r}']
    return name, sets


def test_random_section4_settings_equal_simulate():
    rng = np.random.default_rng(11)
    scenarios = [load_scenario(*_random_section4(rng), duration=3.0) for _ in range(30)]
    assert len(plan(scenarios).fallback) == 0
    laws = set()
    for i, trace, engine in run_all(scenarios):
        assert engine == 'batch'
        err = _worst(trace, simulate(scenarios[i]))
        assert max(err.values()) <= 1e-12, (i, err)
        laws.add(scenarios[i].params['estimator']['law'])
    assert laws == {'gradient', 'periodic', 'state_periodic'}


@pytest.mark.parametrize('name', FALLBACK)
def test_other_scenarios_fall_back_with_a_reason(name):
    scenario = load_scenario(name, duration=0.05)
    assert batch_key(scenario) is None
    assert fallback_reason(scenario)
    (i, trace, engine), = run_all([scenario])
    assert engine == 'simulate'
    assert max(_worst(trace, simulate(scenario)).values()) == 0.0


def test_a_mujoco_plant_is_never_stepped_with_the_native_physics():
    """Without the dead zone the MuJoCo slider's settings look batchable: the backend says no."""
    scenario = load_scenario('fig3a_mujoco', ['estimator.v_eps=[0.0]', 'controller.v_eps=[0.0]'],
                             duration=0.05)
    assert fallback_reason(scenario) == 'mujoco plant'
    native = load_scenario('fig5', ['estimator.model_source=mujoco',
                                    'estimator.model_file=models/two_link.xml'], duration=0.05)
    assert fallback_reason(native) == 'M and V + G from MuJoCo'


def _random_overrides(rng: np.random.Generator) -> list[str]:
    """Return settings that stick, break away, reverse and saturate (every shape and mode)."""
    shape = str(rng.choice(['exponential', 'power', 'log_sigmoid']))
    ref = str(rng.choice(['square', 'sine', 'constant']))
    law = str(rng.choice(['feedback_linearization', 'sliding_surface']))
    sets = [f'plant.kc={rng.uniform(0.0, 600.0)!r}',
            f'plant.mass={rng.uniform(0.3, 3.0)!r}',
            f'plant.initial_velocity={float(rng.choice([0.0, rng.uniform(-2.0, 2.0)]))!r}',
            f'plant.initial_position={rng.uniform(-0.5, 0.5)!r}',
            f'reference.shape={ref}', f'reference.amplitude={rng.uniform(0.02, 2.0)!r}',
            f'reference.period={rng.uniform(0.3, 2.0)!r}',
            f'reference.offset={rng.uniform(-0.3, 0.3)!r}',
            f'estimator.law={rng.choice(["lyapunov", "lyapunov", "lyapunov", "fixed"])}',
            f'estimator.shape={shape}', f'estimator.k={rng.uniform(1.0, 300.0)!r}',
            f'estimator.mu={rng.uniform(0.5, 3.0)!r}',
            f'estimator.mass={rng.uniform(0.3, 3.0)!r}',
            f'estimator.sign_mode={rng.choice(["intent", "velocity"])}',
            f'estimator.stuck_learning={rng.choice(["both", "raise_only", "hold"])}',
            f'estimator.khat_initial={rng.uniform(0.0, 400.0)!r}',
            f'estimator.khat_max={float(rng.choice([1e4, rng.uniform(50.0, 700.0)]))!r}',
            f'controller.law={law}', f'controller.sign_mode={rng.choice(["intent", "velocity"])}',
            f'controller.compensate={bool(rng.uniform() < 0.9)}',
            f'controller.g1={rng.uniform(50.0, 400.0)!r}',
            f'controller.g2={rng.uniform(5.0, 40.0)!r}',
            f'controller.alpha={rng.uniform(2.0, 20.0)!r}',
            f'controller.lambda={rng.uniform(2.0, 20.0)!r}',
            f'controller.mass={rng.uniform(0.3, 3.0)!r}']
    if rng.uniform() < 0.4:
        sets.append(f'plant.effort_limit={rng.uniform(20.0, 400.0)!r}')
    if rng.uniform() < 0.4:
        sets.append(f'controller.effort_limit={rng.uniform(20.0, 400.0)!r}')
    if shape == 'power' and rng.uniform() < 0.3:
        sets.append(f'estimator.mu={float(rng.choice([1.0, 0.5, 2.0]))!r}')
    return sets


def test_random_settings_equal_simulate():
    rng = np.random.default_rng(20261216)
    scenarios = [load_scenario('fig3a', _random_overrides(rng), duration=2.0)
                 for _ in range(200)]
    assert len(plan(scenarios).fallback) == 0
    assert len(plan(scenarios).chunks) > 10       # many structures, grouped automatically
    stuck = breakaway = reversal = saturated = 0
    worst = 0.0
    for i, trace, engine in run_all(scenarios):
        assert engine == 'batch'
        expected = simulate(scenarios[i])
        err = _worst(trace, expected)
        assert max(err.values()) <= 1e-12, (i, err)
        worst = max(worst, max(err.values()))
        v = expected.v[:, 0]
        rest = v == 0.0
        stuck += bool(rest[1:].any())
        breakaway += bool(np.any(rest[:-1] & ~rest[1:]))
        sv = np.sign(v[v != 0.0])
        reversal += bool(np.any(sv[1:] != sv[:-1]))
        limits = [lim for lim in (scenarios[i].params['plant']['effort_limit'][0],
                                  scenarios[i].params['controller']['effort_limit'][0]) if lim]
        saturated += bool(limits) and bool(np.any(np.abs(expected.u[:, 0]) >= min(limits)))
    assert min(stuck, breakaway, reversal, saturated) >= 20, \
        (stuck, breakaway, reversal, saturated)


def _random_general(rng: np.random.Generator) -> tuple[str, list[str]]:
    """Return a scenario and settings for the substep plant: the arm or varying friction."""
    if rng.uniform() < 0.5:
        sets = [f'plant.kc=[{rng.uniform(0.0, 600.0)!r}, {rng.uniform(0.0, 200.0)!r}]',
                f'plant.initial_velocity=[{float(rng.choice([0.0, rng.uniform(-1, 1)]))!r}, '
                f'0.0]',
                f'reference.amplitude=[{rng.uniform(0.02, 1.5)!r}, {rng.uniform(0.02, 5.0)!r}]',
                f'reference.shape={rng.choice(["sine", "square", "constant"])}',
                f'estimator.law={rng.choice(["lyapunov", "lyapunov", "fixed"])}',
                f'estimator.k=[{rng.uniform(1.0, 300.0)!r}, {rng.uniform(1.0, 300.0)!r}]',
                f'estimator.mu={rng.uniform(0.5, 3.0)!r}',
                f'estimator.shape=[{rng.choice(SHAPES)}, {rng.choice(SHAPES)}]',
                f'estimator.coupled={bool(rng.uniform() < 0.7)}',
                f'estimator.stuck_learning={rng.choice(["both", "raise_only", "hold"])}',
                f'estimator.sign_mode={rng.choice(["intent", "velocity"])}',
                f'estimator.khat_initial=[{rng.uniform(0.0, 500.0)!r}, 0.0]',
                f'controller.sign_mode={rng.choice(["intent", "velocity"])}',
                f'controller.kp={rng.uniform(50.0, 400.0)!r}',
                f'controller.kv={rng.uniform(5.0, 40.0)!r}']
        if rng.uniform() < 0.4:
            sets.append(f'plant.effort_limit=[{rng.uniform(100.0, 900.0)!r}, '
                        f'{rng.uniform(50.0, 300.0)!r}]')
        if rng.uniform() < 0.3:
            sets.append(f'plant.viscous=[{rng.uniform(0.0, 20.0)!r}, 0.0]')
        return 'fig5', sets
    law = str(rng.choice(['time_periodic', 'position_periodic', 'constant']))
    kc = rng.uniform(0.0, 300.0)
    sets = [f'plant.friction_law={law}', f'plant.kc={kc!r}', *level_at_least_zero(law, kc),
            f'plant.viscous={float(rng.choice([0.0, rng.uniform(0.0, 30.0)]))!r}',
            f'plant.stribeck_excess={float(rng.choice([0.0, rng.uniform(0.0, 50.0)]))!r}',
            f'plant.stribeck_velocity={rng.uniform(0.005, 0.2)!r}',
            f'plant.substeps={int(rng.choice([1, 4, 10]))}',
            f'reference.shape={rng.choice(["sine", "square"])}',
            f'reference.amplitude={rng.uniform(0.02, 1.5)!r}',
            f'estimator.shape={rng.choice(SHAPES)}', f'estimator.k={rng.uniform(1, 300)!r}',
            f'estimator.mu={rng.uniform(0.5, 3.0)!r}',
            f'controller.law={rng.choice(["feedback_linearization", "sliding_surface"])}']
    if rng.uniform() < 0.4:
        sets.append(f'plant.effort_limit={rng.uniform(20.0, 400.0)!r}')
    return 'fig3a', sets


SHAPES = ['exponential', 'power', 'log_sigmoid']


def test_random_arm_and_varying_friction_settings_equal_simulate():
    rng = np.random.default_rng(5)
    scenarios = [load_scenario(*_random_general(rng), duration=0.5) for _ in range(40)]
    assert len(plan(scenarios).fallback) == 0
    arm = stuck = 0
    for i, trace, engine in run_all(scenarios):
        assert engine == 'batch'
        expected = simulate(scenarios[i])
        err = _worst(trace, expected)
        assert max(err.values()) <= 1e-12, (i, err)
        arm += len(trace.joints) == 2
        stuck += bool(np.any(expected.v[1:] == 0.0))
    assert arm >= 10 and stuck >= 10, (arm, stuck)
