"""
The plant's sensor parameters (``sensor_*``): encoder counts, velocity, noise and delay.

Every default is the exact sensor (what the simulated plant reported before there was a
sensor model): resolution 0, exact velocity, no filter, no noise, no delay.  The model
itself is :class:`sim_plant.sensor.Sensor`; this table is here, in the core, because the
plant section of :mod:`adaptive_friction_ros.core.params` (scenarios, ``simulate --set``,
the plant node's ROS parameters) lists it.
"""

from __future__ import annotations

from adaptive_friction_ros.core.paramspec import ParamSpec

__all__ = ['SENSOR', 'VELOCITY_SOURCES']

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
