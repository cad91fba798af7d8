"""
The estimator's and the controller's settings for real sensors, worked out by hand.

``v_eps`` (a reported |v| below it is rest), ``stuck_learning: hold``, the estimator's
``velocity_estimate: difference`` (a backward-difference velocity's change answers to the
mean of the last two efforts, or to the last one over half a step after a rest), and the
controller's ``direction`` (measured, reference, smooth) with ``rest_push_min``.  Expected
values come from EQUATIONS.md section 2 written out here, not from the code.
"""

from __future__ import annotations

import math
import re

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.params import check_section, ParameterError, validate_section
from adaptive_friction_ros.core.scenarios import load_scenario, ScenarioError
from adaptive_friction_ros.simulator import simulate
import numpy as np
import pytest

DT = 1e-3
K, MU = 135.0, 1.0


def g(speed: float) -> float:
    """Return the exponential shape -k exp(-mu |v|) at ``speed`` = |v|."""
    return -K * math.exp(-MU * speed)


def chord(a: float, b: float) -> float:
    """(g(b) - g(a)) / (b - a), or g'(a) at equal speeds."""
    return K * MU * math.exp(-MU * a) if a == b else (g(b) - g(a)) / (b - a)


def estimator(**values):
    params = validate_section('estimator', {'joints': ['j'], 'khat_initial': [50.0], **values})
    check_section('estimator', params)
    return make_estimator(params)


def feed(est, steps):
    """Feed (v, u) pairs one step apart; return the estimates after each."""
    out = []
    for k, (v, u) in enumerate(steps):
        out.append(est.update(t=k * DT, dt=0.0 if k == 0 else DT, x=[0.0], v=[v], u=[u],
                              ref=([0.0], [0.0], [0.0]))[0])
    return out


def test_inside_the_dead_zone_a_step_is_a_stuck_step():
    # 0.005 -> 0.004 m/s with v_eps 0.01: rest at both ends, intent sign of u = +1,
    # sigma = g'(0), no speed change: khat += g'(0) (u - khat) dt (raise only: it rises)
    got = feed(estimator(v_eps=[0.01]), [(0.005, 60.0), (0.004, 60.0)])[-1]
    assert got == pytest.approx(50.0 + K * MU * (60.0 - 50.0) * DT, abs=1e-12)
    # without the dead zone the same step is motion: chord slope, speed change -0.001
    moving = feed(estimator(), [(0.005, 60.0), (0.004, 60.0)])[-1]
    sigma = chord(0.005, 0.004)
    assert moving == pytest.approx(50.0 + sigma * ((60.0 - 50.0) * DT + 0.001), abs=1e-12)
    # hold: no learning at rest
    held = feed(estimator(v_eps=[0.01], stuck_learning='hold'), [(0.005, 60.0), (0.004, 60.0)])
    assert held[-1] == 50.0


def test_leaving_the_dead_zone_counts_the_whole_speed_change_along_s():
    # -0.003 (rest, either sign) -> +0.2: a breakaway, s = +1, speed change s (v1 - v0)
    got = feed(estimator(v_eps=[0.01]), [(-0.003, 70.0), (0.2, 70.0)])[-1]
    sigma = chord(0.0, 0.2)
    assert got == pytest.approx(50.0 + sigma * ((70.0 - 50.0) * DT - 0.203), abs=1e-12)
    # a reversal out of the zone's far side holds
    assert feed(estimator(v_eps=[0.01]), [(0.3, 70.0), (-0.2, 70.0)])[-1] == 50.0


def test_difference_velocity_pairs_with_the_mean_of_the_last_two_efforts():
    est = estimator(velocity_estimate='difference')
    got = feed(est, [(0.5, 60.0), (0.6, 80.0), (0.7, 100.0)])
    k1 = 50.0 + chord(0.5, 0.6) * ((70.0 - 50.0) * DT - 0.1)        # mean of 60 and 80
    k2 = k1 + chord(0.6, 0.7) * ((90.0 - k1) * DT - 0.1)            # mean of 80 and 100
    assert got[1] == pytest.approx(k1, abs=1e-12) and got[2] == pytest.approx(k2, abs=1e-12)
    # after a step at rest: the last effort over half a step (the previous had no motion)
    away = feed(estimator(velocity_estimate='difference'), [(0.0, 40.0), (0.05, 90.0)])[-1]
    assert away == pytest.approx(50.0 + chord(0.0, 0.05) * ((90.0 - 50.0) * DT / 2 - 0.05),
                                 abs=1e-12)


def test_difference_velocity_keeps_the_error_recursion_exact_in_closed_loop():
    """A finite-difference sensor on fig3a: e_k = (1 - sigma h) e_{k-1} on every moving step."""
    scn = load_scenario('fig3a', ['plant.sensor_velocity=difference',
                                  'estimator.velocity_estimate=difference'], duration=1.5)
    tr = simulate(scn)
    v, e = tr.v[:, 0], tr.kc[:, 0] - tr.khat[:, 0]
    checked = 0
    for k in range(2, tr.n_steps - 1):
        # whole steps of motion in one direction only: moving before, over and after the
        # step (a stop inside step k still reports a mean v_k != 0, and v_{k+1} = 0)
        run = v[k - 2:k + 2]
        if np.any(run == 0.0) or not (np.all(run > 0) or np.all(run < 0)):
            continue
        a, b = v[k - 1], v[k]
        if e[k - 1] == 0.0 or tr.khat[k, 0] <= 0.0:
            continue
        sigma = chord(abs(a), abs(b))
        assert e[k] == pytest.approx((1.0 - sigma * DT) * e[k - 1], rel=1e-6, abs=1e-9), k
        checked += 1
    assert checked > 300
    # the paper's literal pairing on the same sensor breaks it at the breakaways
    literal = simulate(load_scenario('fig3a', ['plant.sensor_velocity=difference'],
                                     duration=1.5))
    assert abs(literal.khat[-1, 0] - 50.0) > 10 * abs(tr.khat[-1, 0] - 50.0)


def controller(**values):
    params = validate_section('controller', {'joints': ['j'], 'g1': [200.0], 'g2': [20.0],
                                             **values})
    check_section('controller', params)
    return make_controller(params)


def command(ctrl, x, v, xd=0.0, vd=0.0, khat=50.0):
    return ctrl.compute(x=[x], v=[v], ref=([xd], [vd], [0.0]), khat=[khat])[0]


def test_measured_direction_inside_the_dead_zone_takes_the_rest_push():
    # x = 0.1 above xd = 0, creeping up at 0.005 m/s: push at rest -200 * 0.1 = -20
    u = command(controller(v_eps=[0.01]), 0.1, 0.005)
    assert u == pytest.approx(-50.0 - 20.0 - 20.0 * 0.005)          # s = -1
    assert command(controller(), 0.1, 0.005) == pytest.approx(50.0 - 20.0 - 0.1)   # sgn(v)
    assert command(controller(v_eps=[0.01]), 0.1, 0.02) == pytest.approx(50.0 - 20.0 - 0.4)


def test_reference_and_smooth_directions():
    ref = controller(direction='reference')
    assert command(ref, 0.1, 0.3, vd=-0.2) == pytest.approx(-50.0 - 20.0 - 6.0)   # sgn(xd')
    assert command(ref, -0.1, 0.3, vd=0.0) == pytest.approx(50.0 + 20.0 - 6.0)    # intent
    smooth = controller(direction='smooth', v_eps=[0.01])
    assert command(smooth, 0.0, 0.005) == pytest.approx(50.0 * math.tanh(0.5) - 0.1)
    assert command(smooth, 0.1, 0.0) == pytest.approx(-50.0 - 20.0)      # v = 0: intent


def test_rest_push_min_keeps_the_direction_against_a_weak_push():
    ctrl = controller(v_eps=[0.01], rest_push_min=30.0)
    assert command(ctrl, -0.5, 0.2) == pytest.approx(50.0 + 100.0 - 4.0)   # moving: s = +1
    # at rest 0.1 past the target: a push of -20 (< 30) keeps s = +1, no hunting
    assert command(ctrl, 0.1, 0.0) == pytest.approx(50.0 - 20.0)
    # a push of -40 (> 30) turns it
    assert command(ctrl, 0.2, 0.0) == pytest.approx(-50.0 - 40.0)
    assert ctrl.direction == [-1.0]
    fresh = controller(v_eps=[0.01], rest_push_min=30.0)          # no last direction yet
    assert command(fresh, 0.1, 0.0) == pytest.approx(-50.0 - 20.0)


def test_bad_combinations_are_refused():
    with pytest.raises(ParameterError, match=r'^controller\.v_eps: \[0\.0\]: direction smooth '
                                             r'\(tanh\(v / v_eps\)\) needs v_eps > 0'):
        controller(direction='smooth')
    whole = ('controller.direction: estimator law periodic learns in the direction of the '
             "controller's exact-sensor rule: it needs direction measured, v_eps 0 and "
             'rest_push_min 0')
    # the error names controller.direction: from the file, unless that was overridden
    for override, where in (('controller.rest_push_min=0.1', 'fig6.yaml'),
                            ('controller.v_eps=[0.01]', 'fig6.yaml'),
                            ('controller.direction=reference', 'override')):
        with pytest.raises(ScenarioError, match=f'^{where}: {re.escape(whole)}$'):
            load_scenario('fig6', [override])
    load_scenario('fig6')                                    # the exact-sensor controller


def test_seeded_sensor_scenarios_meet_their_claims_offline():
    """fig3e_noisy: within 5 % from 1 s on, < 10 reversals/s, sse < 3x fig3e's (README)."""
    from adaptive_friction_ros.core.metrics import compute_metrics
    exact = compute_metrics(simulate(load_scenario('fig3e')), source='o', mode='o')
    tr = simulate(load_scenario('fig3e_noisy'))
    m = compute_metrics(tr, source='o', mode='o')
    after = tr.window(1.0)
    assert np.max(np.abs(tr.khat[after, 0] - 500.0)) < 25.0
    assert m['friction_reversals_per_s'][0] < 10.0
    assert m['steady_state_error'][0] < 3.0 * exact['steady_state_error'][0]


def test_difference_velocity_over_unequal_steps_weights_the_efforts_by_their_steps():
    # u0 = 60 held 1 ms, u1 = 90 held 3 ms: the change answers to (60 * 1 + 90 * 3) / 4 over 2 ms
    est = estimator(velocity_estimate='difference')
    est.update(t=0.0, dt=0.0, x=[0.0], v=[0.5], u=[0.0], ref=([0.0], [0.0], [0.0]))
    k1 = est.update(t=1e-3, dt=1e-3, x=[0.0], v=[0.6], u=[60.0], ref=([0.0], [0.0], [0.0]))[0]
    k2 = est.update(t=4e-3, dt=3e-3, x=[0.0], v=[0.7], u=[90.0], ref=([0.0], [0.0], [0.0]))[0]
    want1 = 50.0 + chord(0.5, 0.6) * ((30.0 - 50.0) * 1e-3 - 0.1)      # mean of 0 and 60
    assert k1 == pytest.approx(want1, abs=1e-12)
    effort = (60.0 * 1e-3 + 90.0 * 3e-3) / 4e-3
    want2 = want1 + chord(0.6, 0.7) * ((effort - want1) * 2e-3 - 0.1)
    assert k2 == pytest.approx(want2, abs=1e-12)


@pytest.mark.parametrize('name, kc', [('fig3a_encoder', 50.0), ('fig3e_noisy', 500.0)])
def test_a_2ms_measurement_delay_keeps_the_sensor_scenarios_converged(name, kc):
    """
    The sensor delays x, v and the effort alike: the estimate stays within 5 % from 1 s on.

    The Lyapunov update pairs each speed change with the effort over it, and a delay shifts
    both together; only the controller acts late (README, "Real sensors").
    """
    from adaptive_friction_ros.core.metrics import compute_metrics
    plain = simulate(load_scenario(name))
    late = simulate(load_scenario(name, ['plant.sensor_delay_steps=2']))
    # the delay is there: the first three reported states are the initial one
    assert np.all(late.x[:3, 0] == late.x[0, 0]) and not np.array_equal(late.x, plain.x)
    after = late.window(1.0)
    assert np.max(np.abs(late.khat[after, 0] - kc)) < 0.05 * kc
    assert compute_metrics(late, source='o', mode='o')['friction_reversals_per_s'][0] < 10.0


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_fig3a_noisy_meets_its_claim_on_other_noise_draws(seed):
    """Not one lucky draw: within 5 % from 1 s on, < 10 reversals/s, sse < 3x fig3a's."""
    from adaptive_friction_ros.core.metrics import compute_metrics
    exact = compute_metrics(simulate(load_scenario('fig3a')), source='o', mode='o')
    tr = simulate(load_scenario('fig3a_noisy', [f'plant.sensor_seed={seed}']))
    m = compute_metrics(tr, source='o', mode='o')
    after = tr.window(1.0)
    assert np.max(np.abs(tr.khat[after, 0] - 50.0)) < 2.5
    assert m['friction_reversals_per_s'][0] < 10.0
    assert m['steady_state_error'][0] < 3.0 * exact['steady_state_error'][0]
