"""Control laws: corrected signs, the intent sign at rest, effort limit (EQUATIONS.md 1, 3, 4)."""

from __future__ import annotations

from adaptive_friction_ros.core.control import (
    ComputedTorque, FeedbackLinearization, make_controller, SlidingSurfaceLaw)
from adaptive_friction_ros.core.dynamics import ArmDynamics
from adaptive_friction_ros.core.params import validate_section
import pytest


def _ctrl(n=1, **values):
    values.setdefault('joints', [f'j{i}' for i in range(n)])
    return make_controller(validate_section('controller', values))


def test_a_new_controller_has_no_direction_and_is_not_saturated():
    c = _ctrl(n=2, law='sliding_surface')
    assert c.direction == [0.0, 0.0] and c.saturated is False
    assert c.label == 'sliding_surface'          # exact sensor: no direction suffix


def test_a_speed_at_v_eps_is_moving():
    """|v| = v_eps exactly is outside the dead zone: s = sgn(v), not the rest push (-100)."""
    c = _ctrl(v_eps=[0.01])
    c.compute(x=[0.5], v=[0.01], ref=([0.0], [0.0], [0.0]), khat=[0.0])
    assert c.direction == [1.0]


def test_a_rest_push_of_exactly_rest_push_min_sets_the_direction():
    """Push -200 (x - xd) = 6.25 exactly at rest_push_min 6.25: a new direction (+1)."""
    c = _ctrl(rest_push_min=6.25)
    ref = ([0.0], [0.0], [0.0])
    c.compute(x=[-0.03125], v=[-1.0], ref=ref, khat=[0.0])
    assert c.direction == [-1.0]
    c.compute(x=[-0.03125], v=[0.0], ref=ref, khat=[0.0])
    assert c.direction == [1.0]


def test_feedback_linearization_formula_and_signs():
    c = _ctrl(g1=[200.0], g2=[20.0])
    assert isinstance(c, FeedbackLinearization)
    ref = ([1.0], [0.0], [0.0])
    # moving: u = khat sgn(v) - g1 (x - xd) - g2 v
    assert c.compute(x=[0.2], v=[0.5], ref=ref, khat=[30.0]) == \
        [pytest.approx(30.0 - 200.0 * (0.2 - 1.0) - 20.0 * 0.5)]
    assert c.compute(x=[0.2], v=[-0.5], ref=ref, khat=[30.0]) == \
        [pytest.approx(-30.0 - 200.0 * (0.2 - 1.0) + 20.0 * 0.5)]
    # the loop is stable with these signs: the push is towards the target
    assert c.compute(x=[2.0], v=[0.0], ref=ref, khat=[0.0])[0] < 0.0


def test_intent_sign_at_rest_follows_the_feedback_push():
    ref = ([0.1], [0.0], [0.0])
    intent = _ctrl(sign_mode='intent')
    # at rest, below the target: u_fb = 20 > 0, compensation adds +khat (total 520 > kc)
    assert intent.compute(x=[0.0], v=[0.0], ref=ref, khat=[500.0]) == [pytest.approx(520.0)]
    assert intent.compute(x=[0.2], v=[0.0], ref=ref, khat=[500.0]) == [pytest.approx(-520.0)]
    # exactly on target at rest: no push, no compensation
    assert intent.compute(x=[0.1], v=[0.0], ref=ref, khat=[500.0]) == [0.0]
    velocity = _ctrl(sign_mode='velocity')
    # the paper's literal sgn(0) = 0: the stuck mass gets only u_fb = 20 < kc
    assert velocity.compute(x=[0.0], v=[0.0], ref=ref, khat=[500.0]) == [pytest.approx(20.0)]


def test_compensation_switch_and_effort_limit():
    ref = ([1.0], [0.0], [0.0])
    off = _ctrl(compensate=False)
    assert off.compute(x=[0.0], v=[0.1], ref=ref, khat=[50.0]) == [pytest.approx(198.0)]
    assert 'no compensation' in off.label
    lim = _ctrl(effort_limit=[100.0])
    assert lim.compute(x=[0.0], v=[0.1], ref=ref, khat=[50.0]) == [100.0]
    assert lim.saturated
    assert lim.compute(x=[0.0], v=[0.1], ref=([-1.0], [0.0], [0.0]), khat=[50.0]) == [-100.0]
    assert lim.compute(x=[0.99], v=[0.0], ref=ref, khat=[0.0]) == [pytest.approx(2.0)]
    assert not lim.saturated


def test_sliding_surface_law_gives_the_error_dynamics():
    """With u = khat s + m(-alpha E - lambda e_v + xd''): m E' = -m alpha E - (kc - khat) s."""
    m, alpha, lam = 2.0, 10.0, 10.0
    c = _ctrl(law='sliding_surface', mass=m, alpha=alpha, **{'lambda': lam})
    assert isinstance(c, SlidingSurfaceLaw)
    x, v, xd, vd, ad, khat, kc = 0.3, 0.7, 0.5, 1.1, -2.0, 40.0, 55.0
    u = c.compute(x=[x], v=[v], ref=([xd], [vd], [ad]), khat=[khat])[0]
    ev, ex = v - vd, x - xd
    big_e = ev + lam * ex
    accel = (u - kc) / m                       # moving with v > 0
    e_dot = (accel - ad) + lam * ev            # E' = e_v' + lambda e_x'
    assert m * e_dot == pytest.approx(-m * alpha * big_e - (kc - khat), rel=1e-12)


def test_computed_torque_linearises_the_arm():
    """With khat = kc: M^-1 (tau - V - G - F) = th_d'' + Kv E' + Kp E (eq. 37 corrected)."""
    c = _ctrl(n=2, law='computed_torque', model='two_link', kp=[200.0, 150.0],
              kv=[20.0, 25.0])
    assert isinstance(c, ComputedTorque)
    dyn = ArmDynamics(masses=[2.0, 1.0], lengths=[2.0, 1.0], gravity=9.81)
    th, w = [0.4, -1.1], [0.6, -0.9]
    ref = ([0.5, -1.0], [0.2, 0.1], [1.5, -3.0])
    kc = [500.0, 100.0]
    tau = c.compute(x=th, v=w, ref=ref, khat=kc)
    bias = dyn.bias(th, w)
    f = [kc[0], -kc[1]]   # friction opposes the motion
    minv = dyn.inverse_inertia(th)
    net = [tau[i] - bias[i] - f[i] for i in range(2)]
    acc = [sum(minv[i][j] * net[j] for j in range(2)) for i in range(2)]
    kp, kv = [200.0, 150.0], [20.0, 25.0]
    for i in range(2):
        e, e_dot = ref[0][i] - th[i], ref[1][i] - w[i]
        assert acc[i] == pytest.approx(ref[2][i] + kv[i] * e_dot + kp[i] * e, rel=1e-12)


def test_arm_dynamics_inverse_and_symmetry():
    dyn = ArmDynamics(masses=[2.0, 1.0], lengths=[2.0, 1.0], gravity=9.81)
    th = [0.3, 0.8]
    m = dyn.inertia(th)
    minv = dyn.inverse_inertia(th)
    assert m[0][1] == m[1][0]
    for i in range(2):
        for j in range(2):
            prod = sum(m[i][k] * minv[k][j] for k in range(2))
            assert prod == pytest.approx(1.0 if i == j else 0.0, abs=1e-14)
    # G at th = 0 (links horizontal): (m1 + m2) l1 g + m2 l2 g, m2 l2 g
    assert dyn.bias([0.0, 0.0], [0.0, 0.0]) == [pytest.approx(6 * 9.81 + 9.81),
                                                pytest.approx(9.81)]


def test_sliding_push_is_the_one_home_of_the_feedback():
    """The sliding-surface push is core.sliding.sliding_push bit for bit (estimators use it)."""
    from adaptive_friction_ros.core.sliding import sliding_error, sliding_push

    m, alpha, lam = 2.0, 7.0, 11.0
    c = _ctrl(law='sliding_surface', mass=m, alpha=alpha, **{'lambda': lam})
    x, v, xd, vd, ad = 0.3, -0.7, 0.5, 1.1, -2.0
    u, push = c.feedback([x], [v], ([xd], [vd], [ad]))
    assert u[0] == push[0] == sliding_push(x, v, xd, vd, ad, alpha=alpha, lam=lam, mass=m)
    ev, ex = v - vd, x - xd
    assert sliding_error(x, v, xd, vd, lam) == pytest.approx(ev + lam * ex, rel=1e-15)
    assert push[0] == pytest.approx(m * (-alpha * (ev + lam * ex) - lam * ev + ad), rel=1e-14)


def test_controller_reports_its_compensation_direction():
    """``direction`` is the s of the last compute: sgn(v) moving, sgn(push) at rest."""
    c = _ctrl(law='sliding_surface', alpha=10.0, **{'lambda': 10.0})
    ref = ([0.1], [0.0], [0.0])
    c.compute(x=[0.0], v=[-0.2], ref=ref, khat=[5.0])
    assert c.direction == [-1.0]
    u = c.compute(x=[0.0], v=[0.0], ref=ref, khat=[5.0])    # push = 10 (x below xd)
    assert c.direction == [1.0] and u == [pytest.approx(15.0)]
    c.compute(x=[0.1], v=[0.0], ref=ref, khat=[5.0])        # on target: no push, s = 0
    assert c.direction == [0.0]
