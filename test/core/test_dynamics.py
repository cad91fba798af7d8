"""
The two-link arm's M, V and G against eqs. (31)-(33) written out here, not taken from the code.

The expected values below are the paper's formulas typed again, term by term, with other
masses and lengths than the paper's (so a swapped m1/m2 or l1/l2 shows), at random states;
the plant's accelerations are checked against M^-1 (tau - V - G - F) solved here with
numpy, and the single mass against a / m.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.dynamics import ArmDynamics, make_dynamics, MassDynamics
from adaptive_friction_ros.core.params import validate_section
import numpy as np
import pytest
from sim_plant.models import make_plant

ARMS = [{'m1': 2.0, 'm2': 1.0, 'l1': 2.0, 'l2': 1.0, 'g': 9.81},    # the paper's arm
        {'m1': 0.7, 'm2': 3.1, 'l1': 0.45, 'l2': 1.3, 'g': 9.81},   # every constant differs
        {'m1': 1.5, 'm2': 0.4, 'l1': 1.1, 'l2': 0.6, 'g': 1.62}]    # and another gravity


def _paper_terms(a: dict, th1: float, th2: float, w1: float, w2: float):
    """Return (M, V, G) of eqs. (31)-(33), typed from the paper."""
    m1, m2, l1, l2, g = a['m1'], a['m2'], a['l1'], a['l2'], a['g']
    c1, c2, s2, c12 = math.cos(th1), math.cos(th2), math.sin(th2), math.cos(th1 + th2)
    M = np.array([
        [l2 ** 2 * m2 + 2 * l1 * l2 * m2 * c2 + l1 ** 2 * (m1 + m2),
         l2 ** 2 * m2 + l1 * l2 * m2 * c2],
        [l2 ** 2 * m2 + l1 * l2 * m2 * c2, l2 ** 2 * m2]])
    V = np.array([-m2 * l1 * l2 * s2 * w2 ** 2 - 2 * m2 * l1 * l2 * s2 * w1 * w2,
                  m2 * l1 * l2 * s2 * w1 ** 2])
    G = np.array([m2 * l2 * g * c12 + (m1 + m2) * l1 * g * c1, m2 * l2 * g * c12])
    return M, V, G


def _states(seed: int, n: int = 200):
    rng = np.random.default_rng(seed)
    th = rng.uniform(-math.pi, math.pi, (n, 2))
    w = rng.uniform(-6.0, 6.0, (n, 2))
    return th, w


@pytest.mark.parametrize('arm', ARMS)
def test_mass_matrix_bias_and_inverse_follow_eqs_31_to_33(arm):
    dyn = ArmDynamics(masses=[arm['m1'], arm['m2']], lengths=[arm['l1'], arm['l2']],
                      gravity=arm['g'])
    th, w = _states(31)
    for (th1, th2), (w1, w2) in zip(th, w):
        M, V, G = _paper_terms(arm, th1, th2, w1, w2)
        scale = 1.0 + np.abs(M).max()
        np.testing.assert_allclose(dyn.inertia([th1, th2]), M, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(dyn.bias([th1, th2], [w1, w2]), V + G, rtol=1e-12,
                                   atol=1e-12 * (1.0 + np.abs(V + G).max()))
        np.testing.assert_allclose(np.array(dyn.inverse_inertia([th1, th2])) @ M, np.eye(2),
                                   atol=1e-10)


@pytest.mark.parametrize('arm', ARMS)
def test_coriolis_and_gravity_parts_separately(arm):
    # at zero velocity the bias is G alone; at th = (.., 0) the Coriolis terms vanish
    # (sin th2 = 0) and only gravity is left; the Coriolis term of joint 1 has its factor 2
    dyn = ArmDynamics(masses=[arm['m1'], arm['m2']], lengths=[arm['l1'], arm['l2']],
                      gravity=arm['g'])
    th1, th2 = 0.3, 1.1
    _, _, G = _paper_terms(arm, th1, th2, 0.0, 0.0)
    np.testing.assert_allclose(dyn.bias([th1, th2], [0.0, 0.0]), G, rtol=1e-13)
    h = arm['m2'] * arm['l1'] * arm['l2'] * math.sin(th2)
    w1, w2 = 1.7, -0.9
    coriolis = np.array(dyn.bias([th1, th2], [w1, w2])) - G
    np.testing.assert_allclose(coriolis, [-h * w2 * w2 - 2.0 * h * w1 * w2, h * w1 * w1],
                               rtol=1e-12)
    # gravity pulls the links down: an arm stretched horizontally (th = 0) needs positive
    # torque on both joints to hold it
    assert dyn.bias([0.0, 0.0], [0.0, 0.0])[0] > 0.0 and dyn.bias([0.0, 0.0], [0.0, 0.0])[1] > 0.0


@pytest.mark.parametrize('arm', ARMS[:2])
def test_plant_accelerations_solve_the_equations_of_motion(arm):
    """Check tau = M th'' + V + G + F, F = kc sgn(th') (eq. 30), for joints that slide."""
    plant = make_plant(validate_section('plant', {
        'joints': ['a', 'b'], 'model': 'two_link', 'kc': [37.0, 11.0],
        'link_masses': [arm['m1'], arm['m2']], 'link_lengths': [arm['l1'], arm['l2']],
        'gravity': arm['g']}))
    rng = np.random.default_rng(30)
    th, w = _states(33, 100)
    for (th1, th2), (w1, w2) in zip(th, w):
        tau = rng.uniform(-300.0, 300.0, 2)
        modes = [math.copysign(1.0, w1), math.copysign(1.0, w2)]
        acc = plant._accelerations([th1, th2], [w1, w2], list(tau), modes, [37.0, 11.0])
        M, V, G = _paper_terms(arm, th1, th2, w1, w2)
        F = np.array([37.0 * modes[0], 11.0 * modes[1]])
        want = np.linalg.solve(M, tau - V - G - F)
        np.testing.assert_allclose(acc, want, rtol=1e-9, atol=1e-9)


def test_arm_constants_are_read_from_the_parameters():
    # the plant's model follows its parameters, not the paper's constants
    base = {'joints': ['a', 'b'], 'model': 'two_link', 'kc': [0.0, 0.0]}
    a = make_plant(validate_section('plant', base))
    b = make_plant(validate_section('plant', dict(base, link_masses=[2.0, 2.0])))
    for plant in (a, b):
        plant.step([0.0, 0.0], 1_000_000)
    assert a.v != b.v


def test_single_mass_is_newtons_law():
    dyn = MassDynamics(2.5, 1)
    assert dyn.inertia([0.3]) == [[2.5]] and dyn.inverse_inertia([0.3]) == [[0.4]]
    assert dyn.bias([0.3], [4.0]) == [0.0]


@pytest.mark.parametrize('arm', ARMS[1:])
def test_plant_accelerations_with_a_joint_held_and_viscous_friction(arm):
    """A held joint (mode 0) does not accelerate; the other obeys M_ii a_i = tau_i - b_i - F_i."""
    kc, visc = [37.0, 11.0], [3.0, 0.5]
    plant = make_plant(validate_section('plant', {
        'joints': ['a', 'b'], 'model': 'two_link', 'kc': kc, 'viscous': visc,
        'link_masses': [arm['m1'], arm['m2']], 'link_lengths': [arm['l1'], arm['l2']],
        'gravity': arm['g']}))
    rng = np.random.default_rng(34)
    th, w = _states(35, 20)
    for (th1, th2), (w1, w2) in zip(th, w):
        tau = list(rng.uniform(-300.0, 300.0, 2))
        s = [math.copysign(1.0, w1), math.copysign(1.0, w2)]
        M, V, G = _paper_terms(arm, th1, th2, w1, w2)
        F = np.array([kc[0] * s[0] + visc[0] * w1, kc[1] * s[1] + visc[1] * w2])
        r = np.array(tau) - V - G - F
        both = plant._accelerations([th1, th2], [w1, w2], tau, s, kc)
        np.testing.assert_allclose(both, np.linalg.solve(M, r), rtol=1e-9, atol=1e-9)
        first = plant._accelerations([th1, th2], [w1, w2], tau, [s[0], 0.0], kc)
        np.testing.assert_allclose(first, [r[0] / M[0, 0], 0.0], rtol=1e-12, atol=1e-12)
        assert first[1] == 0.0
        second = plant._accelerations([th1, th2], [w1, w2], tau, [0.0, s[1]], kc)
        np.testing.assert_allclose(second, [0.0, r[1] / M[1, 1]], rtol=1e-12, atol=1e-12)
        assert second[0] == 0.0
        assert plant._accelerations([th1, th2], [w1, w2], tau, [0.0, 0.0], kc) == [0.0, 0.0]


def test_independent_masses_have_a_diagonal_mass_matrix():
    dyn = MassDynamics(2.5, 3)
    assert dyn.inertia([0.1, 0.2, 0.3]) == [[2.5, 0.0, 0.0], [0.0, 2.5, 0.0], [0.0, 0.0, 2.5]]
    assert dyn.inverse_inertia([0.1, 0.2, 0.3]) == [[0.4, 0.0, 0.0], [0.0, 0.4, 0.0],
                                                    [0.0, 0.0, 0.4]]
    assert dyn.bias([0.1, 0.2, 0.3], [1.0, -2.0, 3.0]) == [0.0, 0.0, 0.0]


def test_two_link_model_needs_two_joints():
    params = {'model': 'two_link', 'link_masses': [2.0, 1.0], 'link_lengths': [2.0, 1.0],
              'gravity': 9.81, 'mass': 1.0}
    with pytest.raises(ValueError, match=r'^model two_link needs exactly 2 joints, got 3$'):
        make_dynamics(params, 3)
    assert isinstance(make_dynamics(params, 2), ArmDynamics)
    single = make_dynamics(dict(params, model='single_mass', mass=2.5), 3)
    assert isinstance(single, MassDynamics) and single.mass == 2.5 and single.n == 3
