"""Lyapunov estimator: multi-joint holds, restart, the per-joint arm form, caps and floors."""

from __future__ import annotations

import math

from adaptive_friction_ros.core.dynamics import ArmDynamics
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.params import validate_section
import pytest

DT = 1e-3


def _lyapunov(n=1, **values):
    values.setdefault('joints', [f'j{i}' for i in range(n)])
    return make_estimator(validate_section('estimator', dict(law='lyapunov', **values)))


def _exp_chord(k, mu, s0, s1):
    """Chord slope of g = -k exp(-mu s) between speeds s0 and s1 (s0 != s1)."""
    return (-k * math.exp(-mu * s1) + k * math.exp(-mu * s0)) / (s1 - s0)


def _arm():
    return ArmDynamics(masses=[2.0, 1.0], lengths=[2.0, 1.0], gravity=9.81)


def test_label_of_the_single_mass_form():
    assert _lyapunov().label == 'lyapunov exponential k=135 mu=1, stuck: raise only'
    assert _lyapunov(stuck_learning='both').label == 'lyapunov exponential k=135 mu=1'


def test_a_held_joint_does_not_stop_the_next_one():
    """Two single masses: joint 0 reverses (held), joint 1 moves on and is updated."""
    est = _lyapunov(n=2, shape=['exponential'] * 2, k=[135.0] * 2, mu=[1.0] * 2,
                    khat_initial=[10.0, 10.0])
    est.update(t=0.0, dt=0.0, x=[0.0, 0.0], v=[0.5, 0.5], u=[0.0, 0.0], ref=None)
    khat = est.update(t=DT, dt=DT, x=[0.0, 0.0], v=[-0.2, 0.6], u=[0.0, 80.0], ref=None)
    sigma = _exp_chord(135.0, 1.0, 0.5, 0.6)
    assert khat[0] == 10.0
    assert khat[1] == pytest.approx(10.0 + sigma * ((80.0 - 10.0) * DT - 0.1), rel=1e-9)


def test_restart_makes_the_next_sample_a_hold():
    est = _lyapunov(khat_initial=[10.0])
    est.update(t=0.0, dt=0.0, x=[0.0], v=[0.5], u=[0.0], ref=None)
    moved = est.update(t=DT, dt=DT, x=[0.0], v=[0.6], u=[80.0], ref=None)
    assert moved != [10.0]
    est.restart()
    assert est.update(t=2 * DT, dt=DT, x=[0.0], v=[0.7], u=[80.0], ref=None) == moved
    # and the step after it updates again, from the sample after the restart
    sigma = _exp_chord(135.0, 1.0, 0.7, 0.8)
    k = est.update(t=3 * DT, dt=DT, x=[0.0], v=[0.8], u=[80.0], ref=None)[0]
    assert k == pytest.approx(moved[0] + sigma * ((80.0 - moved[0]) * DT - 0.1), rel=1e-9)


def test_held_steps_leave_the_estimate_as_it_is():
    """A reversal, or rest with no push, holds khat exactly, even above a lowered khat_max."""
    est = _lyapunov(khat_initial=[50.0])
    est.retune(validate_section('estimator', {'joints': ['j0'], 'khat_max': [20.0]}))
    assert est.khat == [50.0]
    est.update(t=0.0, dt=0.0, x=[0.0], v=[0.5], u=[0.0], ref=None)
    assert est.update(t=DT, dt=DT, x=[0.0], v=[-0.2], u=[30.0], ref=None) == [50.0]
    est.update(t=2 * DT, dt=DT, x=[0.0], v=[0.0], u=[0.0], ref=None)
    assert est.update(t=3 * DT, dt=DT, x=[0.0], v=[0.0], u=[0.0], ref=None) == [50.0]


def test_per_joint_arm_form_uses_the_joint_torque_with_unit_inertia():
    """
    With coupled = false on the arm: z' = g' (tau_i - V_i - G_i - khat_i s_i) s_i per joint.

    The naive law of EQUATIONS.md section 3 (it ignores M^-1): the scalar recursion with
    m = 1 and the drive tau - V - G of the joint.
    """
    k, mu = [10.0, 100.0], [1.0, 1.0]
    est = _lyapunov(n=2, model='two_link', coupled=False, shape=['exponential'] * 2, k=k,
                    mu=mu, khat_initial=[300.0, 40.0])
    assert est.label == ('lyapunov per-joint exponential k=10 mu=1; exponential k=100 mu=1, '
                         'stuck: raise only')
    th, w0, w1, tau = [0.3, -0.4], [0.8, -1.2], [0.81, -1.21], [700.0, -50.0]
    est.update(t=0.0, dt=0.0, x=th, v=w0, u=tau, ref=None)
    khat = est.update(t=DT, dt=DT, x=th, v=w1, u=tau, ref=None)
    bias = _arm().bias(th, w0)
    for i, (k0, s) in enumerate(((300.0, 1.0), (40.0, -1.0))):
        sigma = _exp_chord(k[i], mu[i], abs(w0[i]), abs(w1[i]))
        drive = tau[i] - bias[i]
        want = k0 + sigma * (s * (drive - s * k0) * DT - (abs(w1[i]) - abs(w0[i])))
        assert khat[i] == pytest.approx(want, rel=1e-9), i


def test_coupled_dead_beat_cap_is_the_joint_effective_inertia():
    """
    Breakaway of both arm joints with g' unbounded at 0: sigma is capped at 1 / ((M^-1)_ii dt).

    Then khat_1 = khat_0 + cap (s (a0 - M^-1 S khat)_i dt - |w_1|) with a0 = M^-1 (tau - V - G).
    """
    est = _lyapunov(n=2, model='two_link', shape=['power'] * 2, k=[1e5, 1e5], mu=[0.5, 0.5],
                    khat_initial=[300.0, 40.0])
    th, w1, tau = [0.3, -0.4], [0.01, -0.02], [900.0, -150.0]
    est.update(t=0.0, dt=0.0, x=th, v=[0.0, 0.0], u=tau, ref=None)
    khat = est.update(t=DT, dt=DT, x=th, v=w1, u=tau, ref=None)
    arm = _arm()
    minv, bias = arm.inverse_inertia(th), arm.bias(th, [0.0, 0.0])
    s = [1.0, -1.0]
    drive = [tau[j] - bias[j] for j in range(2)]
    for i in range(2):
        cap = 1.0 / (minv[i][i] * DT)
        assert 1e5 * abs(w1[i]) ** -0.5 > cap          # the chord slope is capped
        a0 = sum(minv[i][j] * drive[j] for j in range(2))
        predicted = a0 - sum(minv[i][j] * s[j] * [300.0, 40.0][j] for j in range(2))
        want = [300.0, 40.0][i] + cap * (s[i] * predicted * DT - abs(w1[i]))
        assert khat[i] == pytest.approx(want, rel=1e-9), i


def test_coupled_stuck_step_raise_only_never_lowers():
    """Both arm joints stuck, a small push: `both` lowers the estimates, raise_only holds."""
    th = [0.3, -0.4]
    tau = [g + 1.0 for g in _arm().bias(th, [0.0, 0.0])]
    out = {}
    for mode in ('both', 'raise_only'):
        est = _lyapunov(n=2, model='two_link', shape=['exponential'] * 2, k=[10.0, 100.0],
                        mu=[1.0, 1.0], khat_initial=[300.0, 40.0], stuck_learning=mode)
        est.update(t=0.0, dt=0.0, x=th, v=[0.0, 0.0], u=tau, ref=None)
        out[mode] = est.update(t=DT, dt=DT, x=th, v=[0.0, 0.0], u=tau, ref=None)
    assert out['both'][0] < 300.0 and out['both'][1] < 40.0
    assert out['raise_only'] == [300.0, 40.0]


def _arm_law(**values):
    return _lyapunov(n=2, model='two_link', shape=['exponential'] * 2, k=[10.0, 100.0],
                     mu=[1.0, 1.0], khat_initial=[300.0, 40.0], **values)


def _arm_step(est, th, v0, v1, u0, u1):
    est.update(t=0.0, dt=0.0, x=th, v=v0, u=u0, ref=None)
    return est.update(t=DT, dt=DT, x=th, v=v1, u=u1, ref=None)


def _arm_want(th, v0, v1, drive_u, h, s, k=(10.0, 100.0), khat=(300.0, 40.0)):
    """khat_i + sigma_i (s_i (a0 - M^-1 S khat)_i h_i - s_i (v1 - v0)_i), a0 = M^-1 (u - V - G)."""
    arm = _arm()
    minv, bias = arm.inverse_inertia(th), arm.bias(th, v0)
    drive = [drive_u[j] - bias[j] for j in range(2)]
    out = []
    for i in range(2):
        sigma = (k[i] if v0[i] == v1[i] == 0.0 else
                 _exp_chord(k[i], 1.0, abs(v0[i]), abs(v1[i])))
        a0 = sum(minv[i][j] * drive[j] for j in range(2))
        predicted = a0 - sum(minv[i][j] * s[j] * khat[j] for j in range(2))
        change = s[i] * (v1[i] - v0[i]) if v1[i] != 0.0 else 0.0
        out.append(khat[i] + sigma * (s[i] * predicted * h[i] - change))
    return out


def test_coupled_difference_velocity_after_a_breakaway():
    """
    With velocity_estimate = difference on the arm, joint 0 breaks away (to v = 1 exactly).

    A breakaway's change answers to the last effort over half a step; a joint moving on to
    the mean of the last two efforts over a whole step (EQUATIONS.md section 2 digital form).
    """
    th, v0, v1 = [0.3, -0.4], [0.0, -1.2], [1.0, -1.21]
    u0, u1 = [650.0, -40.0], [700.0, -50.0]
    khat = _arm_step(_arm_law(velocity_estimate='difference'), th, v0, v1, u0, u1)
    want = _arm_want(th, v0, v1, [700.0, -45.0], [0.5 * DT, DT], [1.0, -1.0])
    assert khat == [pytest.approx(w, rel=1e-9) for w in want]


def test_coupled_difference_velocity_with_a_stuck_joint():
    """Joint 0 stuck at both ends takes the applied effort over dt; joint 1 the mean."""
    th, v0, v1 = [0.3, -0.4], [0.0, -1.2], [0.0, -1.21]
    u0, u1 = [650.0, -40.0], [700.0, -50.0]
    est = _arm_law(velocity_estimate='difference', stuck_learning='both')
    khat = _arm_step(est, th, v0, v1, u0, u1)
    arm = _arm()
    minv, bias = arm.inverse_inertia(th), arm.bias(th, v0)
    a0_stuck = sum(minv[0][j] * (u1[j] - bias[j]) for j in range(2))
    s0 = 1.0 if a0_stuck > 0.0 else -1.0
    stuck = _arm_want(th, v0, v1, u1, [DT, DT], [s0, -1.0])[0]
    moving = _arm_want(th, v0, v1, [0.5 * (a + b) for a, b in zip(u0, u1)], [DT, DT],
                       [s0, -1.0])[1]
    assert khat == [pytest.approx(stuck, rel=1e-9), pytest.approx(moving, rel=1e-9)]


def test_coupled_dead_zone_stuck_step_ignores_the_reported_speed_change():
    """Both joints inside v_eps: a stuck step (intent sign, g'(0)) with no speed term."""
    th, v0, v1, tau = [0.3, -0.4], [0.001, -0.002], [0.003, 0.001], [900.0, -150.0]
    est = _arm_law(v_eps=[0.01, 0.01], stuck_learning='both')
    khat = _arm_step(est, th, v0, v1, tau, tau)
    arm = _arm()
    minv, bias = arm.inverse_inertia(th), arm.bias(th, v0)
    a0 = [sum(minv[i][j] * (tau[j] - bias[j]) for j in range(2)) for i in range(2)]
    s = [1.0 if a > 0.0 else -1.0 for a in a0]
    # sigma = g'(0) = k mu, V at the reported v0, no speed-change term
    drive = [tau[j] - bias[j] for j in range(2)]
    want = [kh + k * (s[i] * (sum(minv[i][j] * drive[j] for j in range(2))
                              - sum(minv[i][j] * s[j] * [300.0, 40.0][j] for j in range(2)))
                      * DT)
            for i, (kh, k) in enumerate(((300.0, 10.0), (40.0, 100.0)))]
    assert khat == [pytest.approx(w, rel=1e-9) for w in want]


def test_scalar_difference_velocity_stuck_step_takes_the_applied_effort():
    """Stuck at both ends (40 then 60 N): the stuck update uses u = 60, not the mean 50."""
    est = _lyapunov(khat_initial=[10.0], velocity_estimate='difference')
    est.update(t=0.0, dt=0.0, x=[0.0], v=[0.0], u=[40.0], ref=None)
    k = est.update(t=DT, dt=DT, x=[0.0], v=[0.0], u=[60.0], ref=None)[0]
    assert k == pytest.approx(10.0 + 135.0 * (60.0 - 10.0) * DT, rel=1e-12)


def test_a_speed_at_v_eps_is_outside_the_dead_zone():
    """|v| = v_eps exactly is moving: 0.5 -> 0.01 is an ordinary step, not a stop (hold)."""
    est = _lyapunov(khat_initial=[10.0], v_eps=[0.01])
    est.update(t=0.0, dt=0.0, x=[0.0], v=[0.5], u=[0.0], ref=None)
    k = est.update(t=DT, dt=DT, x=[0.0], v=[0.01], u=[20.0], ref=None)[0]
    sigma = _exp_chord(135.0, 1.0, 0.5, 0.01)
    assert k == pytest.approx(10.0 + sigma * ((20.0 - 10.0) * DT - (0.01 - 0.5)), rel=1e-9)
