"""
The plant's sensor model, on hand-worked samples (sim_plant/sensor.py's module docstring).

Expected values are worked out here from the definitions: counts of the resolution, the
finite difference of the counts, the first-order low-pass, the delay queue, and the noise
as numpy's PCG64 draws it for the seed.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.params import validate_section
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np
import pytest
from sim_plant.sensor import is_exact, make_sensor, Sensor

MS = 1_000_000


def test_positions_are_whole_counts():
    sensor = Sensor(n=3, resolution=[1e-3, 1e-3, 0.0])
    x, _, _ = sensor.measure(0, [0.0014, -0.0016, 0.123456789], [0.0] * 3, [0.0] * 3)
    assert x == pytest.approx([0.001, -0.002, 0.123456789], abs=1e-15)
    assert x[2] == 0.123456789                     # resolution 0: exact


def test_difference_velocity_is_the_change_of_counts_over_the_elapsed_time():
    sensor = Sensor(n=1, resolution=[1e-3], velocity='difference')
    seen = [sensor.measure(t, [x], [99.0], [0.0])[1][0]
            for t, x in ((0, 0.0), (1 * MS, 0.0034), (2 * MS, 0.0071), (4 * MS, 0.0071))]
    # counts 0, 3, 7, 7 (of 1 mm): 0 at the first sample, then 3 mm / 1 ms, 4 mm / 1 ms,
    # 0 over the 2 ms after; the true velocity (99) is never used
    assert seen == pytest.approx([0.0, 3.0, 4.0, 0.0], abs=1e-9)


def test_low_pass_is_the_exact_first_order_lag():
    fc = 50.0
    sensor = Sensor(n=1, resolution=[0.0], cutoff_hz=[fc])
    a = 1.0 - math.exp(-2.0 * math.pi * fc * 1e-3)
    seen = [sensor.measure(k * MS, [0.0], [v], [0.0])[1][0]
            for k, v in enumerate((0.0, 1.0, 1.0, 1.0))]
    assert seen == pytest.approx([0.0, a, a + a * (1 - a), 1.0 - (1 - a) ** 3], abs=1e-15)
    other = Sensor(n=1, resolution=[0.0], cutoff_hz=[fc])
    other.measure(0, [0.0], [0.0], [0.0])
    b = 1.0 - math.exp(-2.0 * math.pi * fc * 3e-3)     # the gain follows the elapsed time
    assert other.measure(3 * MS, [0.0], [1.0], [0.0])[1][0] == pytest.approx(b, abs=1e-15)


def test_delay_reports_the_sample_of_that_many_steps_ago():
    sensor = Sensor(n=1, resolution=[0.0], delay_steps=2)
    seen = [sensor.measure(k * MS, [float(k)], [10.0 * k], [100.0 * k]) for k in range(5)]
    assert [s[0][0] for s in seen] == [0.0, 0.0, 0.0, 1.0, 2.0]
    assert [s[1][0] for s in seen] == [0.0, 0.0, 0.0, 10.0, 20.0]
    assert [s[2][0] for s in seen] == [0.0, 0.0, 0.0, 100.0, 200.0]


def test_noise_is_seeded_pcg64_position_then_velocity_then_effort():
    sensor = Sensor(n=2, resolution=[0.0], position_noise=[0.1, 0.2], velocity_noise=[0.0],
                    effort_noise=[3.0], seed=7)
    rng = np.random.Generator(np.random.PCG64(7))
    for k in range(3):
        x, v, e = sensor.measure(k * MS, [1.0, 2.0], [0.5, -0.5], [10.0, 20.0])
        dx, de = rng.standard_normal(2), rng.standard_normal(2)   # no velocity draw
        assert x == pytest.approx([1.0 + 0.1 * dx[0], 2.0 + 0.2 * dx[1]], abs=1e-15)
        assert v == [0.5, -0.5]
        assert e == pytest.approx([10.0 + 3.0 * de[0], 20.0 + 3.0 * de[1]], abs=1e-13)
    sensor.reset()                                          # the seed again
    again = sensor.measure(0, [1.0, 2.0], [0.5, -0.5], [10.0, 20.0])[0]
    first = 1.0 + 0.1 * np.random.Generator(np.random.PCG64(7)).standard_normal(2)[0]
    assert again[0] == pytest.approx(first, abs=1e-15)


@pytest.mark.parametrize('kwargs, message', [
    ({'velocity': 'average'}, "sensor velocity must be exact or difference, got 'average'"),
    ({'delay_steps': -1}, 'sensor delay must be >= 0 steps, got -1'),
    ({'resolution': [1e-3, 1e-3, 1e-3]}, 'sensor resolution has 3 entries for 2 joints'),
    ({'position_noise': [-0.1]}, r'sensor position_noise must be finite and >= 0, got'),
    ({'effort_noise': [math.nan]}, r'sensor effort_noise must be finite and >= 0, got'),
])
def test_bad_sensor_settings_are_refused(kwargs, message):
    args = {'n': 2, 'resolution': [0.0], **kwargs}
    with pytest.raises(ValueError, match=message):
        Sensor(**args)


def test_the_exact_sensor_is_no_sensor():
    plant = validate_section('plant', {'joints': ['a']})
    assert is_exact(plant) and make_sensor(plant) is None
    for key, value in (('sensor_resolution', [1e-5]), ('sensor_velocity', 'difference'),
                       ('sensor_velocity_cutoff_hz', [100.0]), ('sensor_position_noise', [1e-3]),
                       ('sensor_velocity_noise', [0.02]), ('sensor_effort_noise', [1.0]),
                       ('sensor_delay_steps', 2)):
        values = validate_section('plant', {'joints': ['a'], key: value})
        assert not is_exact(values), key
        assert isinstance(make_sensor(values), Sensor), key


ENCODER = ['plant.sensor_resolution=[1e-5]', 'plant.sensor_velocity=difference']


def test_simulate_sees_the_plant_through_its_sensor():
    exact = simulate(load_scenario('fig3a', duration=0.5))
    coded = simulate(load_scenario('fig3a', ENCODER, duration=0.5))
    x = coded.x[:, 0]
    assert np.allclose(x / 1e-5, np.round(x / 1e-5), atol=1e-6)     # whole counts
    v = coded.v[:, 0]
    assert np.allclose(v[1:], np.diff(x) / 1e-3, atol=1e-9) and v[0] == 0.0
    # the same step response, reached through another estimate (khat learns from v_k)
    assert abs(coded.x[-1, 0] - exact.x[-1, 0]) < 2e-3
    assert np.max(np.abs(coded.khat - exact.khat)) > 0.1


def test_seeded_noisy_runs_are_reproducible_bit_for_bit():
    noisy = ['plant.sensor_velocity_noise=[0.02]', 'plant.sensor_seed=3']
    a = simulate(load_scenario('fig3e', noisy, duration=0.5))
    b = simulate(load_scenario('fig3e', noisy, duration=0.5))
    c = simulate(load_scenario('fig3e', noisy[:1] + ['plant.sensor_seed=4'], duration=0.5))
    assert np.array_equal(a.v, b.v) and np.array_equal(a.khat, b.khat)
    assert not np.array_equal(a.v, c.v)


def test_a_slow_cut_off_still_filters_and_a_repeated_stamp_reports_no_velocity():
    sensor = Sensor(n=1, resolution=[0.0], cutoff_hz=[0.5])
    a = 1.0 - math.exp(-2.0 * math.pi * 0.5 * 1e-3)
    sensor.measure(0, [0.0], [0.0], [0.0])
    assert sensor.measure(MS, [0.0], [1.0], [0.0])[1][0] == pytest.approx(a, abs=1e-15)
    diff = Sensor(n=1, resolution=[0.0], velocity='difference')
    diff.measure(MS, [0.0], [0.0], [0.0])
    assert diff.measure(MS, [0.5], [0.0], [0.0])[1] == [0.0]        # no time has passed
    assert diff.measure(2 * MS, [0.5], [0.0], [0.0])[1] == [0.0]    # from the last counts


def test_the_default_seed_is_zero():
    sensor = Sensor(n=1, resolution=[0.0], position_noise=[1.0])
    draw = np.random.Generator(np.random.PCG64(0)).standard_normal(1)[0]
    assert sensor.measure(0, [0.0], [0.0], [0.0])[0][0] == pytest.approx(draw, abs=1e-15)


@pytest.mark.parametrize('name', ['cutoff_hz', 'position_noise', 'velocity_noise',
                                  'effort_noise'])
def test_each_setting_is_named_in_its_error(name):
    with pytest.raises(ValueError, match=rf'^sensor {name} has 3 entries for 2 joints$'):
        Sensor(n=2, resolution=[0.0], **{name: [1.0, 1.0, 1.0]})


def test_make_sensor_passes_every_setting():
    values = validate_section('plant', {
        'joints': ['a', 'b'], 'sensor_resolution': [1e-5, 2e-5], 'sensor_velocity': 'difference',
        'sensor_velocity_cutoff_hz': [30.0, 40.0], 'sensor_position_noise': [1e-4, 2e-4],
        'sensor_velocity_noise': [0.01, 0.02], 'sensor_effort_noise': [0.5, 0.6],
        'sensor_seed': 9, 'sensor_delay_steps': 3})
    sensor = make_sensor(values)
    assert sensor.n == 2 and sensor.resolution == [1e-5, 2e-5] and sensor.difference
    assert sensor.cutoff_hz == [30.0, 40.0]
    assert sensor.noise == [[1e-4, 2e-4], [0.01, 0.02], [0.5, 0.6]]
    assert sensor.seed == 9 and sensor.delay_steps == 3
