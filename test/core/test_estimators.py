"""Estimators: the exact digital Lyapunov recursion, hold rules, projection, periodic laws."""

from __future__ import annotations

import math
import random

from adaptive_friction_ros.core import estimators as est_mod
from adaptive_friction_ros.core.estimators import (
    FixedEstimate, GradientLaw, LyapunovEstimator, make_estimator, PeriodicAdaptiveLaw,
    StatePeriodicLaw)
from adaptive_friction_ros.core.params import validate_section
from adaptive_friction_ros.core.shaping import make_shaping
from adaptive_friction_ros.core.sliding import sliding_error
import pytest
from sim_plant.models import make_plant

DT_NS = 1_000_000
DT = 1e-3
ZERO_REF = ([0.0], [0.0], [0.0])


def _section(n=1, **values):
    values.setdefault('joints', [f'j{i}' for i in range(n)])
    return validate_section('estimator', values)


def _lyapunov(**values):
    return make_estimator(_section(law='lyapunov', **values))


def _feed(est, t, x, v, u, dt=DT, ref=ZERO_REF):
    return est.update(t=t, dt=dt, x=[x], v=[v], u=[u], ref=ref)


# -- the exact recursion e_{k+1} = (1 - sigma_k dt / m) e_k ------------------------------

@pytest.mark.parametrize('shape,k,mu', [('exponential', 135.0, 1.0), ('power', 10.0, 2.0),
                                        ('log_sigmoid', 270.0, 1.0), ('power', 3.0, 1.0)])
@pytest.mark.parametrize('mass,direction', [(1.0, 1.0), (2.5, -1.0)])
def test_digital_recursion_is_exact_on_a_moving_mass(shape, k, mu, mass, direction):
    """
    Plant moving without reversal: every step obeys e_{k+1} = (1 - sigma_k dt/m) e_k.

    Derivation from the update: khat_{k+1} = khat_k + sigma [(s u - khat_k) dt/m - d|v|]
    and the plant gives d|v| = (s u - kc) dt/m exactly, so e_{k+1} = (1 - sigma dt/m) e_k
    with sigma the chord slope of g between |v_k| and |v_{k+1}|.
    """
    kc = 50.0
    plant = make_plant(validate_section('plant', {
        'joints': ['j'], 'kc': [kc], 'mass': mass, 'initial_velocity': [0.05 * direction]}))
    est = _lyapunov(shape=[shape], k=[k], mu=[mu], mass=mass, khat_initial=[3.0])
    g = make_shaping(shape, k, mu)
    rng = random.Random(7)
    khat = _feed(est, 0.0, plant.x[0], plant.v[0], 0.0)[0]
    worst, steps, moved = 0.0, 3000, 0.0
    for n in range(1, steps + 1):
        # keep |v| between 0.05 and ~3 without a reversal: accelerate, then brake
        speed = abs(plant.v[0])
        push = rng.uniform(1.0, 20.0) if speed < 1.0 else rng.uniform(-15.0, 5.0)
        u = direction * (kc + push * mass)
        v0 = plant.v[0]
        plant.step([u], DT_NS)
        v1 = plant.v[0]
        assert v1 * direction > 0.0, 'the plant reversed; the test data is wrong'
        e0 = kc - khat
        khat = _feed(est, n * DT, plant.x[0], v1, plant.u_applied[0])[0]
        sigma = g.chord(abs(v0), abs(v1))
        assert 0.0 < sigma * DT / mass < 1.0
        residual = abs((kc - khat) - (1.0 - sigma * DT / mass) * e0)
        worst = max(worst, residual)
        moved = max(moved, abs(v1))
    assert worst <= 1e-12, f'recursion residual {worst:.3g}'
    assert moved > 1.0
    assert abs(kc - khat) < abs(kc - 3.0)  # and the estimate did converge towards kc


def test_breakaway_step_obeys_the_recursion():
    """From rest to moving, the chord from |v| = 0 keeps the recursion exact."""
    kc, mass = 50.0, 1.0
    plant = make_plant(validate_section('plant', {'joints': ['j'], 'kc': [kc]}))
    est = _lyapunov(khat_initial=[20.0])
    g = make_shaping('exponential', 135.0, 1.0)
    _feed(est, 0.0, 0.0, 0.0, 0.0)
    u = 75.0
    plant.step([u], DT_NS)
    assert plant.v[0] > 0.0
    khat = _feed(est, DT, plant.x[0], plant.v[0], u)[0]
    sigma = g.chord(0.0, plant.v[0])
    assert kc - khat == pytest.approx((1.0 - sigma * DT / mass) * (kc - 20.0), abs=1e-12)


def test_dead_beat_cap_for_unbounded_slope():
    """Cap: power mu < 1 has g'(0) = inf: sigma dt / m is capped at 1, so e_1 = 0."""
    kc = 50.0
    plant = make_plant(validate_section('plant', {'joints': ['j'], 'kc': [kc]}))
    est = _lyapunov(shape=['power'], k=[1000.0], mu=[0.5], khat_initial=[0.0])
    _feed(est, 0.0, 0.0, 0.0, 0.0)
    plant.step([60.0], DT_NS)
    khat = _feed(est, DT, plant.x[0], plant.v[0], 60.0)[0]
    assert make_shaping('power', 1000.0, 0.5).chord(0.0, plant.v[0]) * DT > 1.0
    assert khat == pytest.approx(kc, abs=1e-9)


# -- hold rules, intent sign at rest, projection -------------------------------------------

def test_hold_on_first_sample_and_non_positive_dt():
    est = _lyapunov(khat_initial=[7.0])
    assert _feed(est, 0.0, 0.0, 0.1, 80.0) == [7.0]
    assert _feed(est, 0.0, 0.0, 0.2, 80.0, dt=0.0) == [7.0]
    assert _feed(est, 0.0, 0.0, 0.3, 80.0, dt=-1e-3) == [7.0]


@pytest.mark.parametrize('v0,v1', [(0.5, -0.2), (-0.3, 0.01), (0.4, 0.0), (-0.2, 0.0)])
def test_hold_when_a_moving_mass_reverses_or_stops(v0, v1):
    est = _lyapunov(khat_initial=[12.5])
    _feed(est, 0.0, 0.0, v0, 0.0)
    assert _feed(est, DT, 0.0, v1, 30.0) == [12.5]
    if v1 != 0.0:
        # the next step in the new direction updates again
        assert _feed(est, 2 * DT, 0.0, 1.01 * v1, 30.0 * math.copysign(1.0, v1)) != [12.5]


def test_intent_sign_learns_while_stuck():
    """At rest at both ends: s = sgn(u), sigma = g'(0) = k mu; the estimate rises."""
    est = _lyapunov(khat_initial=[10.0], sign_mode='intent')
    _feed(est, 0.0, 0.0, 0.0, 0.0)
    k0 = 10.0
    for n, u in enumerate([40.0, -40.0, 25.0], start=1):
        k1 = _feed(est, n * DT, 0.0, 0.0, u)[0]
        s = math.copysign(1.0, u)
        assert k1 == pytest.approx(k0 + 135.0 * (s * u - k0) * DT, rel=1e-15)
        assert k1 > k0
        k0 = k1
    # no push (u = 0): s = 0, hold
    assert _feed(est, 4 * DT, 0.0, 0.0, 0.0) == [k0]


def test_raise_only_stuck_learning_never_lowers_the_estimate():
    """Sticking proves kc >= |u|: raise_only learns upwards as `both` does, never down."""
    both = _lyapunov(khat_initial=[30.0], stuck_learning='both')
    raise_only = _lyapunov(khat_initial=[30.0])          # the default
    assert raise_only.raise_only and not both.raise_only
    for est in (both, raise_only):
        _feed(est, 0.0, 0.0, 0.0, 0.0)
    k_both = k_raise = 30.0
    for n, u in enumerate([10.0, -20.0, 45.0, -5.0, 60.0], start=1):
        k_both = _feed(both, n * DT, 0.0, 0.0, u)[0]
        before = k_raise
        k_raise = _feed(raise_only, n * DT, 0.0, 0.0, u)[0]
        if abs(u) > before:    # the same step as the law of EQUATIONS.md
            assert k_raise == pytest.approx(before + 135.0 * (abs(u) - before) * DT,
                                            rel=1e-15)
        else:                  # |u| <= khat: no evidence against khat, hold
            assert k_raise == before
    assert k_both < k_raise    # `both` was pulled down while |u| < khat
    # moving steps are unaffected (the recursion of EQUATIONS.md)
    a = _lyapunov(khat_initial=[30.0], stuck_learning='both')
    b = _lyapunov(khat_initial=[30.0], stuck_learning='raise_only')
    for est in (a, b):
        _feed(est, 0.0, 0.0, 0.2, 0.0)
    for n in range(1, 50):
        assert _feed(a, n * DT, 0.0, 0.2 + 0.01 * n, 90.0) == \
            _feed(b, n * DT, 0.0, 0.2 + 0.01 * n, 90.0)


def _delayed_loop(stuck_learning, delay_steps, steps=6000):
    """fig3e (kc = 500) with the command applied ``delay_steps`` steps late; return khat."""
    from collections import deque

    from adaptive_friction_ros.core.scenarios import load_scenario
    from adaptive_friction_ros.simulator import build_closed_loop

    loop = build_closed_loop(load_scenario(
        'fig3e', [f'estimator.stuck_learning={stuck_learning}']))
    plant, ref, est, ctl = loop.plant, loop.reference, loop.estimator, loop.controller
    pending = deque([[0.0]] * delay_steps)
    khats = []
    for n in range(steps):
        t = n * DT
        r = ref.sample(t)
        khat = est.update(t=t, dt=DT if n else 0.0, x=plant.x, v=plant.v,
                          u=plant.u_applied, ref=r)
        pending.append(ctl.compute(x=plant.x, v=plant.v, ref=r, khat=khat))
        plant.step(pending.popleft(), DT_NS)
        khats.append(khat[0])
    return khats


def test_a_lagging_command_drags_khat_down_at_reversals_unless_raise_only():
    """One cycle of command lag (realtime): `both` dips ~10 % at each switch, raise_only not."""
    both = _delayed_loop('both', 1)
    raise_only = _delayed_loop('raise_only', 1)
    after = slice(1000, None)   # after the first switch at t = 1 s
    assert min(both[after]) < 0.95 * 500.0
    assert min(raise_only[after]) > 0.999 * 500.0
    # without lag the two are the same run (the paper's single-mass scenarios do not change)
    assert _delayed_loop('both', 0, 3000) == _delayed_loop('raise_only', 0, 3000)


def test_velocity_sign_holds_while_stuck():
    """The paper's literal sgn(0) = 0 never learns at rest (why Fig. 4c/e stay stuck)."""
    est = _lyapunov(khat_initial=[10.0], sign_mode='velocity')
    _feed(est, 0.0, 0.0, 0.0, 0.0)
    for n in range(1, 100):
        assert _feed(est, n * DT, 0.0, 0.0, 40.0) == [10.0]


def test_friedland_park_cannot_learn_while_stuck():
    """Friedland-Park mu = 2: g'(0) = 0, so the intent sign does not help either."""
    est = _lyapunov(shape=['power'], k=[10.0], mu=[2.0], khat_initial=[0.0])
    _feed(est, 0.0, 0.0, 0.0, 0.0)
    for n in range(1, 100):
        assert _feed(est, n * DT, 0.0, 0.0, 20.0) == [0.0]


def test_projection_to_zero_and_khat_max():
    est = _lyapunov(khat_initial=[5.0], khat_max=[60.0])
    _feed(est, 0.0, 0.0, 1.0, 0.0)
    # |v| jumps up far more than the effort explains: the update goes negative -> 0
    assert _feed(est, DT, 0.0, 3.0, 0.0) == [0.0]
    # |v| falls far more than friction explains: the update overshoots -> khat_max
    assert _feed(est, 2 * DT, 0.0, 0.1, 0.0) == [60.0]
    assert make_estimator(_section(law='fixed', khat_initial=[90.0], khat_max=[60.0])).khat \
        == [60.0]


def test_reset_and_retune_keep_the_contract():
    est = _lyapunov(khat_initial=[4.0])
    _feed(est, 0.0, 0.0, 0.0, 0.0)
    _feed(est, DT, 0.0, 0.0, 50.0)
    assert est.khat != [4.0]
    current = list(est.khat)
    est.retune(_section(law='lyapunov', k=[50.0]))
    assert est.khat == current and est.shapes[0].k == 50.0
    est.reset()
    assert est.khat == [4.0]
    assert _feed(est, 2 * DT, 0.0, 0.0, 50.0) == [4.0]  # first sample after reset: hold


# -- the coupled arm form reduces to the scalar law for a decoupled diagonal M ------------

class _Diagonal:
    """A decoupled plant model: M = diag(m), V = G = 0."""

    def __init__(self, masses):
        self.masses = list(masses)
        self.n = len(masses)

    def bias(self, th, w):
        return [0.0] * self.n

    def inertia(self, th):
        return [[m if i == j else 0.0 for j, _ in enumerate(self.masses)]
                for i, m in enumerate(self.masses)]

    def inverse_inertia(self, th):
        return [[1.0 / m if i == j else 0.0 for j, _ in enumerate(self.masses)]
                for i, m in enumerate(self.masses)]


def _closed_loop_data(mass, kc, amplitude, shape, k, mu, steps=4000):
    """Run a single mass under feedback linearisation + its scalar estimator."""
    plant = make_plant(validate_section('plant', {'joints': ['j'], 'kc': [kc], 'mass': mass}))
    est = _lyapunov(shape=[shape], k=[k], mu=[mu], mass=mass)
    rows, khats = [], []
    for n in range(steps):
        t = n * DT
        xd = amplitude if (t % 2.0) < 1.0 else -amplitude
        x, v, ua = plant.x[0], plant.v[0], plant.u_applied[0]
        khat = est.update(t=t, dt=DT if n else 0.0, x=[x], v=[v], u=[ua], ref=ZERO_REF)[0]
        rows.append((t, x, v, ua))
        khats.append(khat)
        fb = -200.0 * (x - xd) - 20.0 * v
        s = math.copysign(1.0, v) if v else (math.copysign(1.0, fb) if fb else 0.0)
        plant.step([fb + khat * s], DT_NS)
    return rows, khats


def test_coupled_form_reduces_to_scalar_for_diagonal_inertia():
    masses = [1.0, 3.0]
    a_rows, a_khat = _closed_loop_data(masses[0], 50.0, 1.0, 'exponential', 135.0, 1.0)
    b_rows, b_khat = _closed_loop_data(masses[1], 120.0, 0.2, 'log_sigmoid', 200.0, 2.0)
    params = _section(n=2, law='lyapunov', model='two_link', coupled=True,
                      shape=['exponential', 'log_sigmoid'], k=[135.0, 200.0], mu=[1.0, 2.0])
    est = make_estimator(params)
    assert not est._scalar
    est.dynamics = _Diagonal(masses)
    worst, stuck_steps, moving_steps = 0.0, 0, 0
    for n, (ra, rb) in enumerate(zip(a_rows, b_rows)):
        khat = est.update(t=ra[0], dt=DT if n else 0.0, x=[ra[1], rb[1]], v=[ra[2], rb[2]],
                          u=[ra[3], rb[3]], ref=None)
        for got, want in zip(khat, (a_khat[n], b_khat[n])):
            worst = max(worst, abs(got - want) / max(1.0, abs(want)))
        stuck_steps += ra[2] == 0.0
        moving_steps += ra[2] != 0.0
    assert worst < 1e-12, f'coupled vs scalar: {worst:.3g}'
    # the data exercised sticking (intent learning, holds) and motion
    assert stuck_steps > 10 and moving_steps > 1000
    assert a_khat[-1] == pytest.approx(50.0, rel=1e-3)
    assert b_khat[-1] == pytest.approx(120.0, rel=1e-3)


def test_arm_coupled_estimator_error_dynamics():
    """Coupled form on the arm, one moving step: e_1 = (I - dt D S M^-1 S) e_0 to O(dt^2)."""
    from adaptive_friction_ros.core.dynamics import ArmDynamics

    dyn = ArmDynamics(masses=[2.0, 1.0], lengths=[2.0, 1.0], gravity=9.81)
    kc = [500.0, 100.0]
    params = _section(n=2, law='lyapunov', model='two_link', coupled=True,
                      shape=['exponential', 'exponential'], k=[10.0, 100.0], mu=[1.0, 1.0],
                      khat_initial=[300.0, 40.0])
    est = make_estimator(params)
    th, w = [0.3, -0.4], [0.8, -1.2]
    tau = [700.0, -50.0]
    # one explicit Euler step of the true dynamics (the estimator is exact to O(dt^2) here)
    h = 1e-6
    minv = dyn.inverse_inertia(th)
    bias = dyn.bias(th, w)
    s = [1.0, -1.0]
    net = [tau[i] - bias[i] - kc[i] * s[i] for i in range(2)]
    acc = [sum(minv[i][j] * net[j] for j in range(2)) for i in range(2)]
    w1 = [w[i] + h * acc[i] for i in range(2)]
    est.update(t=0.0, dt=0.0, x=th, v=w, u=tau, ref=None)
    khat = est.update(t=h, dt=h, x=th, v=w1, u=tau, ref=None)
    e0 = [kc[0] - 300.0, kc[1] - 40.0]
    d = [make_shaping('exponential', 10.0, 1.0).slope(0.8),
         make_shaping('exponential', 100.0, 1.0).slope(1.2)]
    for i in range(2):
        de = -h * d[i] * s[i] * sum(minv[i][j] * s[j] * e0[j] for j in range(2))
        # chord vs slope and the O(h) change of M: relative 1e-4 of the change
        assert kc[i] - khat[i] == pytest.approx(e0[i] + de, abs=1e-4 * abs(de))
        # ignoring the off-diagonal terms of M^-1 would be far outside that tolerance
        diagonal_only = -h * d[i] * minv[i][i] * e0[i]
        assert abs(diagonal_only - de) > 100 * 1e-4 * abs(de)


# -- coupled arm: a joint that stops or reverses holds every joint it is coupled to --------

def _arm_estimator(khat=(300.0, 40.0)):
    return make_estimator(_section(n=2, law='lyapunov', model='two_link', coupled=True,
                                   shape=['exponential', 'exponential'], k=[10.0, 100.0],
                                   mu=[1.0, 1.0], khat_initial=list(khat)))


@pytest.mark.parametrize('w0,w1', [
    ([0.3, 0.5], [0.0, 0.52]),        # joint 1 stops while joint 2 moves on
    ([0.3, 0.5], [-0.01, 0.52]),      # joint 1 reverses inside the step
    ([0.3, 0.5], [0.31, 0.0]),        # joint 2 stops while joint 1 moves on
    ([-0.005, 0.0], [0.0, 0.013]),    # issue 9: joint 1 stops as joint 2 breaks away
])
def test_coupled_arm_holds_both_joints_when_one_stops_or_reverses(w0, w1):
    """
    The recursion e' = -D S M^-1 S e needs S (every joint's direction) valid over the step.

    On a step where one joint stops or reverses, its sgn(v) is not valid over the step and
    (M^-1)_12 != 0 couples it into the other joint's prediction: both estimates are held.
    """
    est = _arm_estimator()
    th, tau = [0.3, -0.4], [700.0, -50.0]
    est.update(t=0.0, dt=0.0, x=th, v=w0, u=tau, ref=None)
    assert est.update(t=DT, dt=DT, x=th, v=w1, u=tau, ref=None) == [300.0, 40.0]


def test_coupled_arm_updates_both_joints_when_both_move_on():
    """The control case of the hold test: the same step without a stop changes both."""
    est = _arm_estimator()
    th, tau = [0.3, -0.4], [700.0, -50.0]
    est.update(t=0.0, dt=0.0, x=th, v=[0.3, 0.5], u=tau, ref=None)
    khat = est.update(t=DT, dt=DT, x=th, v=[0.31, 0.52], u=tau, ref=None)
    assert khat[0] != 300.0 and khat[1] != 40.0


def test_fig5_no_estimate_changes_on_a_step_where_any_joint_stops_or_reverses():
    """Over the whole fig5 run: every step with a stop or reversal of either joint holds."""
    from afr_testing import offline_run

    tr = offline_run('fig5').trace
    v, khat = tr.v, tr.khat
    held = moving = 0
    for k in range(1, tr.n_steps):
        stop = [v[k - 1, j] != 0.0 and (v[k, j] == 0.0 or (v[k - 1, j] > 0) != (v[k, j] > 0))
                for j in range(2)]
        if any(stop):
            held += 1
            assert list(khat[k]) == list(khat[k - 1]), f'step {k} (t = {tr.t[k]:.3f} s)'
        elif all(v[k - 1] != 0.0) and all(v[k] != 0.0):
            moving += list(khat[k]) != list(khat[k - 1])
    # the run has such steps (reversals of the sine references, stops at them), and the
    # estimate does move on the ordinary steps
    assert held >= 10 and moving > 5000


# -- periodic law in time: memory indexing and the [1/4 1/2 1/4] filter --------------------

def _periodic(filtered, size=10):
    return make_estimator(_section(law='periodic', period_T=size * DT, gain_P=100.0,
                                   memory_filter=filtered, **{'lambda': 10.0}))


def _increments(n):
    rng = random.Random(3)
    return [rng.uniform(0.5, 2.0) for _ in range(n)]


def _drive(est, increments):
    """Feed states whose update increment -P s E is exactly d_k (x below xd, v = +1e-3)."""
    out = []
    for n, d in enumerate(increments):
        v = 1e-3                     # s = +1
        # E = v + lambda (x - xd) = -d / P  ->  -P s E = d
        x = (-d / 100.0 - v) / 10.0
        out.append(est.update(t=n * DT, dt=DT, x=[x], v=[v], u=[0.0], ref=ZERO_REF)[0])
    return out


def test_periodic_law_reads_the_value_one_period_ago():
    size = 10
    d = _increments(4 * size)
    khat = _drive(_periodic(False, size), d)
    for n in range(len(d)):
        previous = khat[n - size] if n >= size else 0.0   # khat = 0 on [-T, 0)
        assert khat[n] == pytest.approx(previous + d[n], rel=1e-12)


def test_periodic_law_memory_filter_is_centred_on_the_previous_period():
    size = 10
    d = _increments(4 * size)
    khat = _drive(_periodic(True, size), d)

    def old(j):
        return khat[j] if j >= 0 else 0.0

    for n in range(len(d)):
        m = n - size
        recalled = 0.25 * old(m - 1) + 0.5 * old(m) + 0.25 * old(m + 1)
        assert khat[n] == pytest.approx(recalled + d[n], rel=1e-12)


def _state_for(d):
    v = 1e-3
    return [(-d / 100.0 - v) / 10.0], [v]


def _sample(est, t, d):
    """Feed one state at time t whose increment -P s E is d (moving, s = +1)."""
    x, v = _state_for(d)
    return est.update(t=t, dt=DT, x=x, v=v, u=[0.0], ref=ZERO_REF)[0]


def test_periodic_law_doubled_and_late_samples():
    """
    The time-based rule on hand-made samples (T = 10 ms, w = 1 ms, P s E = -d).

    First period: every cell holds 1.  Second period: a sample on grid point 13, then a
    duplicate of it and an early one at 13.4 ms (no new grid point: the memory is not
    touched again, each returns the law at its own time), then a late one at 16 ms that
    covers grid points 14, 15, 16 with d interpolated in time between 13.4 and 16 ms.
    """
    size = 10
    est = _periodic(False, size)
    for n in range(size):
        _sample(est, n * DT, 1.0)
    assert est.memory[0] == pytest.approx([1.0] * size, rel=1e-15)
    for n in (10, 11, 12):
        assert _sample(est, n * DT, 2.0) == pytest.approx(3.0, rel=1e-15)
    assert _sample(est, 13 * DT, 2.0) == pytest.approx(3.0, rel=1e-15)
    assert _sample(est, 13 * DT, 5.0) == pytest.approx(1.0 + 5.0, rel=1e-15)   # duplicate
    # early sample at 13.4 ms: recalled memory interpolated between grid points 3 and 4
    assert _sample(est, 13.4 * DT, 4.0) == pytest.approx(1.0 + 4.0, rel=1e-12)
    assert est.memory[0][3] == pytest.approx(3.0, rel=1e-15)     # P s E added once
    assert est.memory[0][4] == pytest.approx(1.0, rel=1e-15)     # not reached yet
    # late sample at 16 ms after 13.4 ms: d(t) linear from 4 (13.4 ms) to 1 (16 ms)
    assert _sample(est, 16 * DT, 1.0) == pytest.approx(1.0 + 1.0, rel=1e-12)
    for cell, t in ((4, 14.0), (5, 15.0), (6, 16.0)):
        d = 4.0 + (1.0 - 4.0) * (t - 13.4) / (16.0 - 13.4)
        assert est.memory[0][cell] == pytest.approx(1.0 + d, rel=1e-12), cell
    assert est.memory[0][7] == pytest.approx(1.0, rel=1e-15)


def test_periodic_law_index_follows_the_phase():
    """Cell = phase t mod T on the grid of the nominal step, whatever t the law starts at."""
    est = _periodic(False, 10)
    first = _sample(est, 0.003, 99.9)
    assert first == pytest.approx(99.9) and est.memory[0][3] == first
    assert sum(1 for r in est.memory[0] if r) == 1          # the first sample: one cell
    # consecutive samples up to one period later: the same cell recalls the first value
    for t in (0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.010, 0.011, 0.012):
        _sample(est, t, 0.0)
    again = _sample(est, 0.013, 99.9)
    assert again == pytest.approx(2 * first) and est.memory[0][3] == again
    est.reset()
    assert not any(est.memory[0]) and est.khat == [0.0]


def test_periodic_memory_starts_at_khat_initial():
    """The memory starts at khat_initial on [-T, 0): a law switched in does not jump to 0."""
    size = 10
    est = make_estimator(_section(law='periodic', period_T=size * DT, gain_P=100.0,
                                  **{'lambda': 10.0}), initial=[40.0])
    d = _increments(2 * size)
    out = [_sample(est, n * DT, d[n]) for n in range(2 * size)]
    for n in range(2 * size):
        assert out[n] == pytest.approx((40.0 if n < size else out[n - size]) + d[n],
                                       rel=1e-12)


def test_periodic_law_is_exact_without_projection():
    """Default: no clip; khat goes below 0 and that value is replayed one period later."""
    size = 10
    exact = _periodic(False, size)
    clipped = make_estimator(_section(law='periodic', period_T=size * DT, gain_P=100.0,
                                      memory_projection=True, **{'lambda': 10.0}))
    d = [-2.0] * size + [0.5] * size
    a = [_sample(exact, n * DT, d[n]) for n in range(2 * size)]
    b = [_sample(clipped, n * DT, d[n]) for n in range(2 * size)]
    assert a == pytest.approx([-2.0] * size + [-1.5] * size, rel=1e-12)
    assert b == pytest.approx([0.0] * size + [0.5] * size, rel=1e-12)


def _linear_e_state(t, a=0.02, b=0.3, v=0.5):
    """State (x, v) with ref = 0, moving (s = +1), whose sliding variable is E = a + b t."""
    return [((a + b * t) - v) / 10.0], [v]


def _irregular_times(end, h, seed=11):
    """Jittered, doubled (same time twice, or two samples in one cell) and dropped samples."""
    rng = random.Random(seed)
    out = [0.0]
    kinds = {'jitter': 0, 'duplicate': 0, 'same_cell': 0, 'dropped': 0}
    while True:
        p, t = rng.random(), out[-1]
        if p < 0.08:
            kind, t_next = 'duplicate', t
        elif p < 0.16:
            kind, t_next = 'same_cell', t + 0.3 * h
        elif p < 0.26:
            kind, t_next = 'dropped', t + h * rng.randint(2, 6)
        else:
            kind, t_next = 'jitter', t + h * rng.uniform(0.55, 1.45)
        if t_next > end:
            break
        out.append(t_next)
        kinds[kind] += 1
    out.append(end)            # end on a grid point, as the regular run does
    return out, kinds


@pytest.mark.parametrize('filtered', [False, True])
def test_irregular_samples_give_the_memory_of_regular_ones(filtered):
    """
    An open-loop feed with E(t) = a + b t (s = +1): the exact memory is known in closed form.

    Every grid point t_n = n w holds mu_n = R_n - P E(t_n) with R_n = mu_{n-N} (or filtered),
    mu = 0 before the start.  Linear interpolation of a linear E is exact, so the irregular
    sequence (jittered, duplicated, two-per-cell and dropped samples) must give that memory
    to rounding, as the regular sequence does.  A law that adds P s E per sample, skips the
    points a late sample jumps over, or takes E at the sample time instead of the grid time
    is off by about P b w = 0.03 or more.
    """
    size, h, periods, gain = 20, DT, 6, 100.0
    end = periods * size * h

    def law():
        return make_estimator(_section(law='periodic', period_T=size * h, gain_P=gain,
                                       memory_filter=filtered, **{'lambda': 10.0}))

    regular, irregular = law(), law()
    for n in range(periods * size + 1):
        x, v = _linear_e_state(n * h)
        regular.update(t=n * h, dt=h, x=x, v=v, u=[0.0], ref=ZERO_REF)
    times, kinds = _irregular_times(end, h)
    assert min(kinds.values()) >= 5, kinds
    for k, t in enumerate(times):
        x, v = _linear_e_state(t)
        irregular.update(t=t, dt=t - times[k - 1] if k else 0.0, x=x, v=v, u=[0.0],
                         ref=ZERO_REF)
    # the closed form, grid point by grid point
    mu = {}
    for n in range(periods * size + 1):
        def old(j):
            return mu.get(j, 0.0)
        m = n - size
        recalled = (0.25 * old(m - 1) + 0.5 * old(m) + 0.25 * old(m + 1)) if filtered \
            else old(m)
        mu[n] = recalled - gain * (0.02 + 0.3 * n * h)
    last = periods * size
    want = [mu[n] for n in range(last - size + 1, last + 1)]
    want = [want[(c - (last + 1)) % size] for c in range(size)]   # by cell n mod N
    assert regular.memory[0] == pytest.approx(want, rel=1e-12, abs=1e-12)
    assert irregular.memory[0] == pytest.approx(want, rel=1e-9, abs=1e-9)


def _e_loop(times, *, period, kc0, kc1, khat_initial, alpha=10.0, lam=10.0, gain=100.0,
            v=0.5):
    """
    Close a minimal loop around a periodic law: E' = -alpha E - (kc(t) - khat) (s = +1, m = 1).

    kc(t) = kc0 + kc1 sin(2 pi t / period); khat is held between samples (zero-order hold),
    and E is integrated exactly over each interval (closed form for a sine).  Return the
    law's memory after the last sample.
    """
    w = 2.0 * math.pi / period
    est = make_estimator(_section(law='periodic', period_T=period, gain_P=gain,
                                  khat_initial=[khat_initial], alpha=alpha,
                                  **{'lambda': lam}))

    def forced(t0, t1):
        # int_t0^t1 exp(-alpha (t1 - tau)) kc(tau) dtau
        def prim(tau):
            return math.exp(-alpha * (t1 - tau)) * (
                kc0 / alpha + kc1 * (alpha * math.sin(w * tau) - w * math.cos(w * tau))
                / (alpha ** 2 + w ** 2))
        return prim(t1) - prim(t0)

    e_big, khat, t_prev = 0.0, khat_initial, None
    for t in times:
        if t_prev is not None and t > t_prev:
            decay = math.exp(-alpha * (t - t_prev))
            e_big = e_big * decay - forced(t_prev, t) + khat * (1.0 - decay) / alpha
        x = [(e_big - v) / lam]
        khat = est.update(t=t, dt=0.0 if t_prev is None else t - t_prev, x=x, v=[v],
                          u=[0.0], ref=ZERO_REF)[0]
        t_prev = t
    return est.memory[0]


def test_irregular_sampling_converges_to_the_regular_memory():
    """
    Irregular samples in closed loop: the memory converges to the regular one within 1 %.

    In closed loop the memory converges to kc(phase) (to about kc' dt / 2 for the hold);
    under jittered, doubled and dropped samples to the same memory within 0.5 N (1 %).

    The sampled law this replaced (one slot per sample, slots a late sample skipped filled
    with the newest estimate, memory starting at 0) ends 30 N away from its regular memory
    on this sequence (measured); this law 0.35 N.
    """
    period, h, periods = 2.0, DT, 12
    end = periods * period
    regular = _e_loop([n * h for n in range(int(round(end / h)) + 1)], period=period,
                      kc0=50.0, kc1=25.0, khat_initial=50.0)
    times, kinds = _irregular_times(end, h, seed=3)
    assert min(kinds.values()) >= 100, kinds
    irregular = _e_loop(times, period=period, kc0=50.0, kc1=25.0, khat_initial=50.0)
    size = len(regular)
    kc = [50.0 + 25.0 * math.sin(2.0 * math.pi * (c + 0.5) / size) for c in range(size)]
    assert max(abs(a - b) for a, b in zip(regular, kc)) < 0.1
    assert max(abs(a - b) for a, b in zip(regular, irregular)) < 0.5


# -- state-periodic law: position-indexed table ---------------------------------------------

def _state_law(**values):
    values.setdefault('position_period', 1.0)
    return make_estimator(_section(law='state_periodic', gain_P=100.0, cell_size=0.1,
                                   **values))


def test_state_law_reads_the_value_stored_on_the_previous_pass():
    est = _state_law()
    assert isinstance(est, StatePeriodicLaw) and len(est._table[0]) == 10
    ref = ZERO_REF

    def step(x, e_value):
        # v = E - lambda x with xd = 0 -> E = e_value; s = sgn(v)
        v = e_value - 10.0 * x
        return est.update(t=0.0, dt=DT, x=[x], v=[v], u=[0.0], ref=ref)[0], v

    # three samples inside cell 3 ([0.3, 0.4)): each uses the value at entry (0), not the
    # value written a sample ago
    outs = []
    for x in (0.31, 0.33, 0.35):
        k, v = step(x, 0.02)
        assert v < 0.0
        outs.append(k)
    assert outs == pytest.approx([2.0] * 3)  # -P s E = -100 (-1) 0.02 = 2 each
    # leave to cell 4, come back: the entry snapshot is the last value written (2)
    step(0.45, 0.02)
    k, _ = step(0.32, 0.01)
    assert k == pytest.approx(2.0 + 1.0)
    # x + period maps to the same cell
    k, _ = step(1.32, 0.01)
    assert k == pytest.approx(2.0 + 1.0)  # same cell, same snapshot
    assert est._index(0.32) == est._index(1.32) == est._index(-0.68) == 3


def test_state_law_plain_table_clamps_at_the_ends():
    est = _state_law(position_period=0.0, position_min=-1.0, position_max=1.0)
    assert len(est._table[0]) == 20
    assert est._index(-5.0) == 0 and est._index(5.0) == 19 and est._index(0.05) == 10
    with pytest.raises(ValueError, match='position_max'):
        _state_law(position_period=0.0, position_min=1.0, position_max=0.0)


def test_state_law_writes_every_cell_a_late_sample_crossed():
    """A jump from cell 2 to cell 6 writes cells 3, 4, 5 (d interpolated) and 6 (d_k)."""
    def sample(est, x, d):
        # v > 0 (s = +1) and E = -d / P: the increment -P s E is d
        e_value = -d / 100.0
        v = 2.0
        ref = ([x - (e_value - v) / 10.0], [0.0], [0.0])
        return est.update(t=0.0, dt=DT, x=[x], v=[v], u=[0.0], ref=ref)[0]

    est = _state_law()                   # 10 cells of 0.1 over x mod 1
    assert sample(est, 0.25, 1.0) == pytest.approx(1.0)
    assert sample(est, 0.65, 5.0) == pytest.approx(5.0)
    table = est.memory[0]
    for cell, j in ((3, 1), (4, 2), (5, 3)):
        assert table[cell] == pytest.approx(1.0 + (5.0 - 1.0) * j / 4, rel=1e-12), cell
    assert table[6] == pytest.approx(5.0) and table[7] == 0.0 and table[1] == 0.0
    # backwards over the wrap of x mod 1: from cell 1 (x = 1.15) to cell 8 (x = 0.85)
    est = _state_law()
    sample(est, 1.15, 2.0)
    assert sample(est, 0.85, 6.0) == pytest.approx(6.0)
    table = est.memory[0]
    assert table[0] == pytest.approx(2.0 + (6.0 - 2.0) / 3, rel=1e-12)
    assert table[9] == pytest.approx(2.0 + 2 * (6.0 - 2.0) / 3, rel=1e-12)
    assert table[7] == 0.0 and table[2] == 0.0


def test_state_law_is_exact_without_projection():
    est = _state_law()
    ref = ([0.0], [0.0], [0.0])
    # E = v - lambda x... with x = 0.05, v = 1: E = 1 + 0.5 > 0, s = +1: -P s E = -150
    assert est.update(t=0.0, dt=DT, x=[0.05], v=[1.0], u=[0.0], ref=ref) == \
        [pytest.approx(-150.0)]
    clipped = _state_law(memory_projection=True)
    assert clipped.update(t=0.0, dt=DT, x=[0.05], v=[1.0], u=[0.0], ref=ref) == [0.0]


# -- section-4 laws: s at rest is the controller's intent sign -----------------------------

@pytest.mark.parametrize('law,expected', [
    ('periodic', 100.0), ('state_periodic', 100.0), ('gradient', 50.0 * DT)])
def test_section4_laws_take_s_at_rest_from_the_sliding_push(law, expected):
    """
    At rest the section-4 laws use the controller's intent sign, not the applied effort's.

    At rest, x = 0 below xd = 0.1: E = lambda (x - xd) = -1 and the sliding-surface push
    m(-alpha E - lambda e_v + xd'') = +10, so s = +1 although the effort applied over the
    last step was negative (a reversal): khat = 0 - P (+1)(-1) = 100 (gradient: gamma dt).
    """
    from adaptive_friction_ros.core.control import make_controller

    extra = {'gradient': {'gradient_gain': 50.0}, 'periodic': {'gain_P': 100.0},
             'state_periodic': {'gain_P': 100.0, 'cell_size': 0.1}}[law]
    est = make_estimator(_section(law=law, alpha=10.0, **{'lambda': 10.0}, **extra))
    ref = ([0.1], [0.0], [0.0])
    khat = est.update(t=0.0, dt=DT, x=[0.0], v=[0.0], u=[-30.0], ref=ref)
    assert khat == [pytest.approx(expected, rel=1e-12)] and est.direction == [1.0]
    ctrl = make_controller(validate_section('controller', {
        'joints': ['j0'], 'law': 'sliding_surface', 'alpha': 10.0, 'lambda': 10.0}))
    ctrl.compute(x=[0.0], v=[0.0], ref=ref, khat=khat)
    assert ctrl.direction == est.direction
    # the paper's literal sgn(0) = 0: no update at rest
    still = make_estimator(_section(law=law, sign_mode='velocity', **extra))
    assert still.update(t=0.0, dt=DT, x=[0.0], v=[0.0], u=[-30.0], ref=ref) == [0.0]


# -- baselines ------------------------------------------------------------------------------

def test_gradient_law_integrates_minus_gamma_s_e():
    est = make_estimator(_section(law='gradient', gradient_gain=50.0, khat_initial=[10.0]))
    assert isinstance(est, GradientLaw)
    x, v = -0.2, 0.5
    err = sliding_error(x, v, 0.0, 0.0, 10.0)
    assert err == pytest.approx(-1.5)
    k = est.update(t=0.0, dt=DT, x=[x], v=[v], u=[0.0], ref=ZERO_REF)[0]
    assert k == pytest.approx(10.0 + 50.0 * 1.5 * DT, rel=1e-14)
    assert est.update(t=0.0, dt=0.0, x=[x], v=[v], u=[0.0], ref=ZERO_REF)[0] == k


def test_fixed_estimate_and_factory():
    est = make_estimator(_section(law='fixed', khat_initial=[42.0]))
    assert isinstance(est, FixedEstimate)
    for n in range(10):
        assert _feed(est, n * DT, 0.1 * n, 1.0, 99.0) == [42.0]
    assert set(est_mod.LAWS) == {'lyapunov', 'periodic', 'state_periodic', 'gradient',
                                 'fixed'}
    assert isinstance(make_estimator(_section(law='periodic')), PeriodicAdaptiveLaw)
    assert isinstance(make_estimator(_section()), LyapunovEstimator)
    assert make_estimator(_section(law='periodic')).needs_reference
    assert not make_estimator(_section()).needs_reference
