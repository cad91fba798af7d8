"""
Real sensors: the plant's sensor model and the estimator's and controller's answers to it.

:data:`SENSOR` (plant, ``sensor_*``): encoder counts, velocity, noise and delay; every
default is the exact sensor (resolution 0, exact velocity, no filter, no noise, no delay).
The model itself is :class:`sim_plant.sensor.Sensor`.  :data:`ESTIMATOR_SENSOR` and
:data:`CONTROLLER_SENSOR`: the velocity dead zone ``v_eps`` and the controller's source of
the compensation direction; their defaults are the paper's exact-sensor rules.  The
tables of :mod:`adaptive_friction_ros.core.params` end with these.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Mapping

from adaptive_friction_ros.core.paramspec import ParameterError, ParamSpec

__all__ = ['CONTROLLER_DIRECTION_LAWS', 'CONTROLLER_SENSOR', 'DIRECTIONS', 'ESTIMATOR_SENSOR',
           'SENSOR', 'VELOCITY_SOURCES', 'check_sensor_consistency', 'check_sensor_rules']

#: How the reported velocity is obtained.
VELOCITY_SOURCES = ('exact', 'difference')

SENSOR: tuple[ParamSpec, ...] = (
    ParamSpec('sensor_resolution', 'float[]', [0.0],
              'Encoder resolution per joint: the reported position is a whole number of '
              'counts of this size (m or rad, rounded to the nearest count); 0 = exact.',
              0.0, 1e3, per_joint=True, read_only=True),
    ParamSpec('sensor_velocity', 'str', VELOCITY_SOURCES[0],
              'Reported velocity: exact, or difference = (q_k - q_{k-1}) / (t_k - t_{k-1}) '
              'of the reported positions q before noise (as a drive computes it from '
              'encoder counts; the first sample reports 0).',
              choices=VELOCITY_SOURCES, read_only=True),
    ParamSpec('sensor_velocity_cutoff_hz', 'float[]', [0.0],
              'First-order low-pass on the reported velocity per joint, cut-off in Hz '
              '(y += (1 - exp(-2 pi fc dt)) (v - y)); 0 = none.', 0.0, 1e6, per_joint=True,
              read_only=True),
    ParamSpec('sensor_position_noise', 'float[]', [0.0],
              'Standard deviation of white noise added to the reported position per joint '
              '(m or rad); 0 = none.', 0.0, 1e3, per_joint=True, read_only=True),
    ParamSpec('sensor_velocity_noise', 'float[]', [0.0],
              'Standard deviation of white noise added to the reported velocity per joint '
              '(m/s or rad/s); 0 = none.', 0.0, 1e3, per_joint=True, read_only=True),
    ParamSpec('sensor_effort_noise', 'float[]', [0.0],
              'Standard deviation of white noise added to the reported effort per joint (N '
              'or N m; the applied effort is not affected); 0 = none.', 0.0, 1e6,
              per_joint=True, read_only=True),
    ParamSpec('sensor_seed', 'int', 0,
              'Seed of the sensor noise (numpy PCG64): the same seed gives the same run, '
              'bit for bit.', 0, 2**63 - 1, read_only=True),
    ParamSpec('sensor_delay_steps', 'int', 0,
              'Measurement delay in steps: each state reports the sample taken this many '
              'steps earlier (the first sample until there is one that old).', 0, 100000,
              read_only=True),
)

#: Where the controller takes the compensation direction s from.
DIRECTIONS = ('measured', 'reference', 'smooth')

_V_EPS = ParamSpec('v_eps', 'float[]', [0.0],
                   'Velocity dead zone per joint, m/s (rad/s): a reported |v| below it counts '
                   'as at rest; 0 = exact sensor (the paper: at rest means v = 0).', 0.0, 1e3,
                   per_joint=True)

ESTIMATOR_SENSOR: tuple[ParamSpec, ...] = (
    replace(_V_EPS, description='lyapunov: velocity dead zone per joint, m/s (rad/s): a '
            'reported |v| below it counts as at rest (a step inside it is a stuck step: it '
            'learns per stuck_learning with the intent sign, or holds; the change of a noisy '
            'v is never integrated); 0 = exact sensor (the paper: at rest means v = 0).'),
    ParamSpec('velocity_estimate', 'str', VELOCITY_SOURCES[0],
              'lyapunov: what the reported velocity is: exact (the instantaneous v, the '
              'paper), or difference (a backward difference of positions over the last step, '
              'i.e. the mean velocity of that step): its change over a step then matches the '
              'mean of the last two efforts, which the update uses, so that the recursion of '
              'EQUATIONS.md section 2 stays exact.', choices=VELOCITY_SOURCES),
)

CONTROLLER_SENSOR: tuple[ParamSpec, ...] = (
    _V_EPS,
    ParamSpec('direction', 'str', DIRECTIONS[0],
              'Source of the compensation direction s: measured = sgn(v) while |v| >= v_eps, '
              "else the intent sign (EQUATIONS.md section 1); reference = sgn(xd') of the "
              'reference velocity, the intent sign where it is 0; smooth = tanh(v / v_eps) '
              '(needs v_eps > 0), the intent sign at v = 0.', choices=DIRECTIONS),
    ParamSpec('rest_push_min', 'float', 0.0,
              'Hysteresis at rest, N (N m): while a joint is at rest (v = 0, or inside '
              'v_eps) and its feedback push is weaker than this, s keeps its last value '
              'instead of following the push: no hunting around a target; 0 = none.', 0.0,
              1e6),
)


def check_sensor_rules(section: str, values: Mapping[str, Any]) -> None:
    """Refuse what these parameters cannot do together (raise :class:`ParameterError`)."""
    if values.get('direction') == 'smooth' and not all(e > 0.0 for e in values['v_eps']):
        raise ParameterError(f'{section}.v_eps', f'{values["v_eps"]}: direction smooth '
                             '(tanh(v / v_eps)) needs v_eps > 0 for every joint')


#: The estimator laws that take the controller's own direction s (EQUATIONS.md section 4).
CONTROLLER_DIRECTION_LAWS = ('periodic', 'state_periodic', 'gradient')


def check_sensor_consistency(estimator: Mapping[str, Any], controller: Mapping[str, Any]) -> None:
    """Refuse a section-4 estimator beside a controller whose s it cannot reproduce."""
    if estimator['law'] in CONTROLLER_DIRECTION_LAWS and (
            controller['direction'] != 'measured' or any(controller['v_eps'])
            or controller['rest_push_min'] != 0.0):
        raise ParameterError('controller.direction',
                             f'estimator law {estimator["law"]} learns in the direction of the '
                             "controller's exact-sensor rule: it needs direction measured, "
                             'v_eps 0 and rest_push_min 0')
