"""
Property-based checks (hypothesis) of the two exact rules the results rest on.

* The digital Lyapunov recursion (EQUATIONS.md section 2): on a step where the mass keeps
  moving one way, e = kc - khat obeys e_{k+1} = (1 - sigma dt / m) e_k, sigma the chord of
  g between the step's two speeds (capped at m / dt: a dead-beat step).
* The plant's stick/slip rule (section 1): from rest the mass stays exactly at rest while
  |u| <= kc, else moves with a = (u - kc sgn u) / m; a mass that stops inside the step and
  is then held by friction ends exactly at rest, at x0 + v0 t_stop / 2.

The expected values are the formulas above, written here; the data are drawn over masses,
friction levels, efforts, speeds, steps and every shape.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.params import validate_section
from adaptive_friction_ros.core.shaping import make_shaping
from hypothesis import assume, given, settings, strategies as st
import pytest
from sim_plant.models import make_plant

SHAPES = [('exponential', 135.0, 1.0), ('exponential', 20.0, 3.0), ('power', 10.0, 2.0),
          ('power', 3.0, 1.0), ('log_sigmoid', 270.0, 1.0)]
masses = st.floats(0.1, 10.0)
levels = st.floats(0.5, 1000.0)
steps_ns = st.sampled_from([100_000, 500_000, 1_000_000, 2_000_000])


def _plant(mass: float, kc: float, v0: float = 0.0):
    return make_plant(validate_section('plant', {
        'joints': ['j'], 'kc': [kc], 'mass': mass, 'initial_velocity': [v0]}))


@settings(max_examples=300, deadline=None)
@given(mass=masses, kc=levels, ratio=st.floats(0.0, 2.0), shape=st.sampled_from(SHAPES),
       v0=st.floats(0.01, 5.0), accel=st.floats(-50.0, 50.0), direction=st.sampled_from([-1, 1]),
       dt_ns=steps_ns)
def test_lyapunov_error_recursion_on_a_moving_step(mass, kc, ratio, shape, v0, accel,
                                                   direction, dt_ns):
    dt = dt_ns / 1e9
    assume(v0 + accel * dt > 1e-3)          # no stop or reversal inside the step
    v0 *= direction
    u = direction * (kc + accel * mass)      # the effort that gives that acceleration
    plant = _plant(mass, kc, v0)
    name, k, mu = shape
    khat0 = ratio * kc
    est = make_estimator(validate_section('estimator', {
        'joints': ['j'], 'law': 'lyapunov', 'shape': [name], 'k': [k], 'mu': [mu],
        'mass': mass, 'khat_initial': [khat0], 'khat_max': [1e9]}))
    est.update(t=0.0, dt=0.0, x=plant.x, v=plant.v, u=[0.0], ref=None)
    plant.step([u], dt_ns)
    v1 = plant.v[0]
    assert v1 * direction > 0.0
    khat1 = est.update(t=dt, dt=dt, x=plant.x, v=plant.v, u=plant.u_applied, ref=None)[0]
    sigma = min(make_shaping(name, k, mu).chord(abs(v0), abs(v1)), mass / dt)
    e0, e1 = kc - khat0, kc - khat1
    want = (1.0 - sigma * dt / mass) * e0
    assert e1 == pytest.approx(want, abs=1e-9 * (kc + abs(e0)))
    assert abs(e1) <= abs(e0) + 1e-9 * kc       # the error never grows


@settings(max_examples=300, deadline=None)
@given(mass=masses, kc=levels, share=st.floats(-3.0, 3.0), dt_ns=steps_ns)
def test_stick_slip_rule_from_rest(mass, kc, share, dt_ns):
    u = share * kc
    plant = _plant(mass, kc)
    plant.step([u], dt_ns)
    dt = dt_ns / 1e9
    if abs(u) <= kc:
        assert plant.x == [0.0] and plant.v == [0.0]
    else:
        a = (u - math.copysign(kc, u)) / mass
        assert plant.v[0] == pytest.approx(a * dt, rel=1e-12)
        assert plant.x[0] == pytest.approx(0.5 * a * dt * dt, rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(mass=masses, kc=levels, share=st.floats(-1.0, 1.0), stop=st.floats(0.01, 0.99),
       dt_ns=steps_ns)
def test_a_mass_that_stops_inside_the_step_sticks_exactly(mass, kc, share, stop, dt_ns):
    u = share * kc                           # |u| <= kc: friction holds it once stopped
    a = (u - kc) / mass                      # sliding forwards, friction -kc
    assume(a < 0.0)
    dt = dt_ns / 1e9
    t_stop = stop * dt                       # it stops at this time inside the step
    v0 = -a * t_stop
    plant = _plant(mass, kc, v0)
    plant.step([u], dt_ns)
    assert plant.v == [0.0]
    assert plant.x[0] == pytest.approx(0.5 * v0 * t_stop, rel=1e-9)
