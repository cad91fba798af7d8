"""Plant models: exact stiction, breakaway and zero crossings inside a step (EQUATIONS.md 1)."""

from __future__ import annotations

import math
import random

from adaptive_friction_ros.core.dynamics import MassDynamics
from adaptive_friction_ros.core.params import validate_section
import pytest
from sim_plant.friction import FrictionModel
from sim_plant.models import make_plant, Plant

DT_NS = 1_000_000
DT = 1e-3

# closed form (plain Coulomb) and the general midpoint path with the same constant level
# (a time-periodic law with zero amplitudes is not "plain Coulomb", so it is substepped)
PATHS = {
    'closed_form': {},
    'substeps': {'friction_law': 'time_periodic', 'kc_time_amplitudes': [0.0, 0.0]},
}


def _plant(kc=50.0, mass=1.0, **extra):
    values = {'joints': ['j'], 'kc': [kc], 'mass': mass}
    values.update(extra)
    return make_plant(validate_section('plant', values))


@pytest.mark.parametrize('path', sorted(PATHS))
def test_at_rest_within_kc_stays_exactly_at_rest(path):
    plant = _plant(**PATHS[path])
    assert plant._closed_form == (path == 'closed_form')
    rng = random.Random(1)
    efforts = [50.0, -50.0, 0.0] + [rng.uniform(-50.0, 50.0) for _ in range(3000)]
    for u in efforts:
        plant.step([u], DT_NS)
        assert plant.x == [0.0] and plant.v == [0.0]  # bit-identical, every step
    assert plant.t_ns == len(efforts) * DT_NS


def test_stribeck_static_level_holds_above_kc():
    """With a Stribeck excess fs the mass holds up to kc + fs, then breaks away."""
    plant = _plant(stribeck_excess=[10.0])
    for _ in range(500):
        plant.step([59.999], DT_NS)
    assert plant.x == [0.0] and plant.v == [0.0]
    plant.step([60.5], DT_NS)
    assert plant.v[0] > 0.0 and plant.x[0] > 0.0


def test_arm_at_rest_holds_gravity_within_kc():
    """Two-link arm at th = 0: gravity torques 68.7 / 9.8 N m are below kc = 500 / 100."""
    plant = make_plant(validate_section('plant', {
        'joints': ['a', 'b'], 'model': 'two_link', 'kc': [500.0, 100.0]}))
    for _ in range(1000):
        plant.step([0.0, 0.0], DT_NS)
    assert plant.x == [0.0, 0.0] and plant.v == [0.0, 0.0]
    plant.step([600.0, 0.0], DT_NS)  # joint 1 breaks away, joint 2 is dragged or held
    assert plant.v[0] > 0.0


@pytest.mark.parametrize('path', sorted(PATHS))
@pytest.mark.parametrize('u', [50.5, 80.0, -50.5, -123.0])
@pytest.mark.parametrize('mass', [1.0, 2.5])
def test_breakaway_has_the_closed_form_motion(path, u, mass):
    """From rest with |u| > kc: a = (u - kc sgn u) / m, x = a t^2 / 2, v = a t."""
    kc = 50.0
    plant = _plant(kc=kc, mass=mass, **PATHS[path])
    a = (u - math.copysign(kc, u)) / mass
    for k in range(1, 201):
        plant.step([u], DT_NS)
        t = k * DT
        assert math.copysign(1.0, plant.v[0]) == math.copysign(1.0, u)
        assert plant.v[0] == pytest.approx(a * t, rel=1e-12)
        assert plant.x[0] == pytest.approx(0.5 * a * t * t, rel=1e-12)


def _moving(path, v0, kc=50.0, mass=1.0):
    plant = _plant(kc=kc, mass=mass, initial_velocity=[v0], initial_position=[0.25],
                   **PATHS[path])
    assert plant.v == [v0]
    return plant


@pytest.mark.parametrize('path', sorted(PATHS))
@pytest.mark.parametrize('v0,u', [(0.02, 10.0), (0.03, -50.0), (-0.015, 0.0), (-0.04, 49.0)])
def test_zero_crossing_stops_exactly_and_sticks(path, v0, u):
    """A decelerating mass stops at the crossing inside the step and sticks (|u| <= kc)."""
    kc, mass = 50.0, 1.0
    plant = _moving(path, v0, kc, mass)
    a = (u - math.copysign(kc, v0)) / mass
    t_stop = -v0 / a
    assert 0.0 < t_stop < 0.1
    steps_to_stop = math.ceil(t_stop / DT)
    for _ in range(steps_to_stop - 1):
        plant.step([u], DT_NS)
        assert plant.v[0] != 0.0 and math.copysign(1.0, plant.v[0]) == math.copysign(1.0, v0)
    plant.step([u], DT_NS)
    assert plant.v == [0.0]  # exactly zero, not a chattering residue
    x_stop = 0.25 - v0 * v0 / (2.0 * a)
    assert plant.x[0] == pytest.approx(x_stop, rel=1e-12, abs=1e-15)
    held = list(plant.x)
    for _ in range(1000):
        plant.step([u], DT_NS)
        assert plant.x == held and plant.v == [0.0]


@pytest.mark.parametrize('path', sorted(PATHS))
def test_zero_crossing_then_breakaway_inside_the_same_step(path):
    """|u| > kc against the motion: stop at t_stop, then slide back for dt - t_stop."""
    kc, mass, v0, u = 50.0, 2.0, 0.0375, -90.0
    plant = _moving(path, v0, kc, mass)
    a1 = (u - kc) / mass            # decelerating while v > 0
    a2 = (u + kc) / mass            # sliding back, v < 0
    t_stop = -v0 / a1               # 0.54 ms: inside the first step
    assert 0.0 < t_stop < DT
    plant.step([u], DT_NS)
    rest = DT - t_stop
    x1 = 0.25 + v0 * t_stop + 0.5 * a1 * t_stop ** 2 + 0.5 * a2 * rest ** 2
    assert plant.v[0] == pytest.approx(a2 * rest, rel=1e-12)
    assert plant.v[0] < 0.0
    assert plant.x[0] == pytest.approx(x1, rel=1e-12)


def test_effort_limit_saturates_the_applied_effort():
    plant = _plant(effort_limit=[60.0])
    plant.step([100.0], DT_NS)
    assert plant.u_applied == [60.0] and plant.saturated
    assert plant.v[0] == pytest.approx(10.0 * DT, rel=1e-12)
    plant.step([-20.0], DT_NS)
    assert plant.u_applied == [-20.0] and not plant.saturated


def test_viscous_term_slows_a_free_mass():
    """Free mass (kc = 0), viscous b: v(t) = v0 exp(-b t / m) (midpoint substeps)."""
    plant = _plant(kc=0.0, viscous=[3.0], initial_velocity=[1.0])
    for _ in range(500):
        plant.step([0.0], DT_NS)
    assert plant.v[0] == pytest.approx(math.exp(-3.0 * 0.5), rel=1e-7)


def test_friction_levels_of_the_paper():
    f_t = FrictionModel(kc=[50.0], law='time_periodic')
    assert f_t.level(0, 0.5, 0.0) == pytest.approx(55.0)
    assert f_t.level(0, 4.5, 0.0) == pytest.approx(75.0)
    assert f_t.level(0, 3.5, 0.0) == pytest.approx(45.0)
    f_x = FrictionModel(kc=[50.0], law='position_periodic')
    x = 0.1
    want = 50 + 5 * math.sin(2 * math.pi * x) + 2 * math.sin(4 * math.pi * x) \
        + math.sin(6 * math.pi * x)
    assert f_x.level(0, 0.0, x) == pytest.approx(want, rel=1e-14)
    assert f_x.level(0, 0.0, x + 3.0) == pytest.approx(want, rel=1e-12)
    assert FrictionModel(kc=[50.0]).is_plain_coulomb
    assert not FrictionModel(kc=[50.0], viscous=[1.0]).is_plain_coulomb
    assert FrictionModel(kc=[7.0], stribeck_excess=[2.0]).static_level(0, 0.0, 0.0) == 9.0


def test_time_varying_kc_is_reported_at_the_step_time():
    plant = _plant(friction_law='time_periodic')
    for _ in range(500):
        plant.step([0.0], DT_NS)
    assert plant.true_kc()[0] == pytest.approx(50.0 + 5.0 * math.sin(math.pi * 0.5))


def test_position_varying_friction_converges_at_second_order():
    """
    The substeps integrate kc(x) to second order (an exact energy relation as reference).

    kc(x) of Fig. 8 on a mass sliding forward under a constant effort u: energy gives

        v(x)^2 = v0^2 + (2/m) [u (x - x0) - (K(x) - K(x0))],  K' = kc,
        K(x) = 50 x - sum_j b_j / (2 pi j) cos(2 pi j x)   (b = 5, 2, 1; L = 1).

    The error of (x, v) against that relation must fall 4x per doubling of the substeps
    (second order).  kc taken at the substep's start position falls only 2x (first order).
    """
    def energy_error(substeps, u=45.0, v0=3.0, x0=0.1):
        plant = _plant(friction_law='position_periodic', initial_velocity=[v0],
                       initial_position=[x0], substeps=substeps)
        for _ in range(10):
            plant.step([u], 20_000_000)          # 10 steps of 20 ms, no reversal
        x, v = plant.x[0], plant.v[0]
        assert v > 1.0

        def big_k(y):
            return 50.0 * y - sum(b / (2.0 * math.pi * j) * math.cos(2.0 * math.pi * j * y)
                                  for j, b in ((1, 5.0), (2, 2.0), (3, 1.0)))
        return v - math.sqrt(v0 * v0 + 2.0 * (u * (x - x0) - (big_k(x) - big_k(x0))))

    errors = [energy_error(n) for n in (2, 4, 8, 16)]
    ratios = [a / b for a, b in zip(errors, errors[1:])]
    assert all(3.5 < r < 4.5 for r in ratios), (errors, ratios)
    assert abs(errors[-1]) < 2e-5


def test_breakaway_below_one_newton_uses_the_sign_of_the_effort():
    """From rest with kc = 0.25 and u = +-0.75: a = (u - kc sgn u) / m = +-0.5."""
    for u in (0.75, -0.75):
        plant = _plant(kc=0.25)
        plant.step([u], DT_NS)
        assert plant.v[0] == pytest.approx(math.copysign(0.5, u) * DT, rel=1e-12)
        assert plant.x[0] == pytest.approx(math.copysign(0.25, u) * DT * DT, rel=1e-12)


def test_a_stop_that_falls_on_the_end_of_the_step_leaves_the_mass_exactly_at_rest():
    """-v0 / a == dt in floating point: the step ends at the stop, v is +0.0 (not a residue)."""
    kc, u = 0.02, -0.03                    # |u| > kc: the stick/slip test would slide back
    a = (u - kc) / 1.0
    v0 = math.nextafter(-a * DT, 1.0)      # v0 + a dt is 7e-21, yet -v0 / a rounds to dt
    assert -v0 / a == DT and v0 + a * DT != 0.0
    plant = _plant(kc=kc, initial_velocity=[v0])
    plant.step([u], DT_NS)
    assert plant.v == [0.0] and math.copysign(1.0, plant.v[0]) == 1.0
    assert plant.x[0] == pytest.approx(0.5 * v0 * DT, rel=1e-12)
    plant.step([u], DT_NS)                 # then it breaks away backwards: a = (u + kc) / m
    assert plant.v[0] == pytest.approx((u + kc) * DT, rel=1e-12)


def test_a_zero_length_step_changes_nothing():
    plant = _plant(kc=50.0)
    plant.step([-80.0], 0)
    assert plant.x == [0.0] and plant.v == [0.0] and math.copysign(1.0, plant.v[0]) == 1.0
    assert plant.t_ns == 0 and plant.u_applied == [-80.0]


@pytest.mark.parametrize('path', sorted(PATHS))
@pytest.mark.parametrize('v0', [5e-324, -5e-324])
def test_a_creeping_mass_within_kc_stops_and_sticks(path, v0):
    """At the smallest subnormal speed a * v underflows to 0: the mass still stops."""
    plant = _plant(kc=50.0, initial_velocity=[v0], **PATHS[path])
    plant.step([math.copysign(49.5, v0)], DT_NS)
    assert plant.v == [0.0] and abs(plant.x[0]) < 1e-300


def test_independent_masses_slide_and_stick_separately_in_the_substeps():
    """Two masses, kc = 50 each: joint 0 slides (a = -50), joint 1 holds 20 N, then 70 N."""
    plant = _plant(joints=['a', 'b'], kc=50.0, initial_velocity=[1.0, 0.0],
                   **PATHS['substeps'])
    for _ in range(10):
        plant.step([0.0, 20.0], DT_NS)
    assert plant.v[0] == pytest.approx(1.0 - 50.0 * 0.01, rel=1e-12)
    assert plant.x[0] == pytest.approx(0.01 - 25.0 * 0.01 ** 2, rel=1e-12)
    assert plant.x[1] == 0.0 and plant.v[1] == 0.0
    for _ in range(10):
        plant.step([0.0, 70.0], DT_NS)       # joint 1 breaks away: a = 20
    assert plant.v[0] == pytest.approx(1.0 - 50.0 * 0.02, abs=1e-12)
    assert plant.v[1] == pytest.approx(20.0 * 0.01, rel=1e-12)
    assert plant.x[1] == pytest.approx(10.0 * 0.01 ** 2, rel=1e-12)


def test_position_dependent_stiction_uses_kc_at_the_position():
    """At x = 0.1 the Fig. 8 level is 55.79 N: 55 N holds, 56 N breaks away."""
    x0 = 0.1
    level = 50 + 5 * math.sin(2 * math.pi * x0) + 2 * math.sin(4 * math.pi * x0) \
        + math.sin(6 * math.pi * x0)
    assert 55.0 < level < 56.0
    plant = _plant(friction_law='position_periodic', initial_position=[x0])
    for _ in range(100):
        plant.step([55.0], DT_NS)
    assert plant.x == [x0] and plant.v == [0.0]
    plant.step([-55.0], DT_NS)
    assert plant.x == [x0] and plant.v == [0.0]
    plant.step([56.0], DT_NS)
    assert plant.v[0] == pytest.approx((56.0 - level) * DT, rel=1e-3)


def test_time_varying_kc_after_a_crossing_inside_a_substep():
    """
    kc(t) = 50 + 25 sin(pi t), u = -80: stop inside a substep, then slide back.

    While v > 0:  v = v0 + (u - 50) t - (25 / pi) (1 - cos pi t), zero at t_c (bisection);
    after it:     v = (u + 50) (t - t_c) + (25 / pi) (cos pi t_c - cos pi t).
    The rest of the substep after the crossing takes kc at its own midpoint time.
    """
    u = -80.0
    v0 = -(u - 50.0) * 0.000537            # stops at about 0.537 ms (inside substep 6)
    plant = _plant(friction_law='time_periodic', kc_time_amplitudes=[25.0, 25.0],
                   initial_velocity=[v0])

    def v_forward(t):
        return v0 + (u - 50.0) * t - 25.0 / math.pi * (1.0 - math.cos(math.pi * t))
    lo, hi = 0.0, DT
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if v_forward(mid) > 0.0 else (lo, mid)
    t_c = lo
    assert 5.3e-4 < t_c < 5.4e-4
    plant.step([u], DT_NS)
    want = (u + 50.0) * (DT - t_c) + 25.0 / math.pi * (math.cos(math.pi * t_c)
                                                       - math.cos(math.pi * DT))
    assert plant.v[0] == pytest.approx(want, abs=1e-7)


@pytest.mark.parametrize('tau0', [600.0, 601.0])
def test_arm_breaks_away_only_the_joint_that_can_slide(tau0):
    """
    No gravity, th = 0: M = [[17, 3], [3, 1]]; kc = 500 / 100; tau = (tau0, 200).

    Joint 1 alone sliding needs 200 - 100 = 100 N m: a2 = 100, and joint 0 then holds
    tau0 - 3 a2 = 300 N m < 500 (consistent).  Both sliding gives a1 = (1 (tau0 - 500) -
    3 (200 - 100)) / 8 < 0 against its direction: impossible.  Joint 1 must move, not freeze.
    """
    plant = make_plant(validate_section('plant', {
        'joints': ['a', 'b'], 'model': 'two_link', 'kc': [500.0, 100.0], 'gravity': 0.0}))
    for _ in range(10):
        plant.step([tau0, 200.0], DT_NS)
    assert plant.x[0] == 0.0 and plant.v[0] == 0.0
    assert plant.v[1] == pytest.approx(100.0 * 0.01, rel=1e-12)
    assert plant.x[1] == pytest.approx(50.0 * 0.01 ** 2, rel=1e-12)


@pytest.mark.parametrize('path', sorted(PATHS))
def test_moving_with_the_effort_beyond_kc_or_equal_to_it(path):
    """Same direction as v: u = kc coasts (a = 0); u = 50.5 accelerates at 0.5, a < v."""
    coast = _moving(path, 1.0)
    for _ in range(100):
        coast.step([50.0], DT_NS)
    assert coast.v[0] == pytest.approx(1.0, rel=1e-12)
    assert coast.x[0] == pytest.approx(0.25 + 0.1, rel=1e-12)
    speed_up = _moving(path, 2.0)
    for _ in range(100):
        speed_up.step([50.5], DT_NS)
    assert speed_up.v[0] == pytest.approx(2.0 + 0.5 * 0.1, rel=1e-12)
    assert speed_up.x[0] == pytest.approx(0.25 + 0.2 + 0.25 * 0.1 ** 2, rel=1e-12)


def test_a_new_or_reset_plant_is_at_its_initial_state():
    plant = _plant(joints=['a', 'b'], kc=50.0, initial_position=[0.5, -0.25],
                   initial_velocity=[1.0, 0.0], effort_limit=[10.0])
    assert plant.x == [0.5, -0.25] and plant.v == [1.0, 0.0] and plant.t_ns == 0
    assert plant.u_applied == [0.0, 0.0] and plant.saturated is False
    plant.step([80.0, -80.0], DT_NS)
    assert plant.saturated is True and plant.u_applied == [10.0, -10.0]
    plant.reset()
    assert plant.x == [0.5, -0.25] and plant.v == [1.0, 0.0] and plant.t_ns == 0
    assert plant.u_applied == [0.0, 0.0] and plant.saturated is False


def test_plant_defaults_to_ten_substeps():
    plant = Plant(dynamics=MassDynamics(1.0, 1), friction=FrictionModel(kc=[50.0]),
                  effort_limit=[0.0], x0=[0.0], v0=[0.0])
    assert plant.substeps == 10


def test_true_kc_is_the_level_at_the_plants_position():
    x0 = 0.1
    plant = _plant(friction_law='position_periodic', initial_position=[x0])
    assert plant.true_kc() == [pytest.approx(
        50 + 5 * math.sin(2 * math.pi * x0) + 2 * math.sin(4 * math.pi * x0)
        + math.sin(6 * math.pi * x0), rel=1e-14)]


def test_a_breakaway_whose_midpoint_velocity_is_zero_still_advances_the_position():
    """
    One midpoint substep of h = 2^-9 s, kc = 50, u = 51, viscous b = 2 m / h = 1024.

    From rest: a0 = (u - kc) / m = 1, v(h/2) = h / 2, a(h/2) = (u - kc - b h / 2) / m = 0, so
    the midpoint rule gives v = 0 and x = h (h / 2) a0 = 2^-19 (all exact in binary).
    """
    plant = _plant(kc=50.0, viscous=[1024.0], substeps=1)
    plant.step([51.0], 1_953_125)               # 2^-9 s
    assert plant.v == [0.0]
    assert plant.x == [2.0 ** -19]


@pytest.mark.parametrize('tau, want', [
    # joint 1 slides back (a2 = -100 alone); holding joint 0 would take 300 + 3 * 100 = 600
    # > 500 N m: it is dragged forward, a = M^-1 (300 - 500, -200 + 100) = (12.5, -137.5)
    ((300.0, -200.0), (12.5, -137.5)),
    # joint 0 first (excess 1000), then joint 1: forward together gives a1 = (1000 - 3 700) / 8
    # < 0; held, joint 0 would take 1500 - 3 * 700 = -600: it slides backwards, a =
    # M^-1 (1500 + 500, 800 - 100) = ((2000 - 2100) / 8, (17 * 700 - 3 * 2000) / 8)
    ((1500.0, 800.0), (-12.5, 737.5)),
])
def test_arm_a_coupled_joint_is_dragged_by_the_other_joints_breakaway(tau, want):
    """No gravity, th = 0, M = [[17, 3], [3, 1]], kc = 500 / 100: both joints slide."""
    plant = make_plant(validate_section('plant', {
        'joints': ['a', 'b'], 'model': 'two_link', 'kc': [500.0, 100.0], 'gravity': 0.0}))
    modes = plant._modes([0.0, 0.0], [0.0, 0.0], list(tau), 0.0, [500.0, 100.0])
    assert modes == [math.copysign(1.0, want[0]), math.copysign(1.0, want[1])]
    assert plant._accelerations([0.0, 0.0], [0.0, 0.0], list(tau), modes,
                                [500.0, 100.0]) == [pytest.approx(a, rel=1e-12) for a in want]
    plant.step(list(tau), DT_NS)               # M and V change little over 1 ms
    assert plant.v == [pytest.approx(a * DT, rel=1e-5) for a in want]


def test_masses_held_within_kc_do_not_hold_up_a_sliding_one():
    """Masses with kc = 50: joint 0 slides (a = -50) while the others hold 10, -30, 45 N."""
    for n in (2, 3, 4):
        plant = _plant(joints=['abcd'[i] for i in range(n)], kc=50.0,
                       initial_velocity=[1.0] + [0.0] * (n - 1), **PATHS['substeps'])
        for _ in range(10):
            plant.step([0.0, 10.0, -30.0, 45.0][:n], DT_NS)
        assert plant.v[0] == pytest.approx(1.0 - 50.0 * 0.01, rel=1e-12), n
        assert plant.x[0] == pytest.approx(0.01 - 25.0 * 0.01 ** 2, rel=1e-12), n
        assert plant.x[1:] == [0.0] * (n - 1) and plant.v[1:] == [0.0] * (n - 1), n
