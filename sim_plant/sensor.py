"""
What the plant reports: encoder counts, a velocity estimate, noise and delay.

:class:`Sensor` turns the plant's true state into the sample a robot's drive would report,
per joint, in this order (parameters ``sensor_*`` of the plant section,
:mod:`adaptive_friction_ros.core.sensor_params`):

1. position quantised to counts of ``sensor_resolution``: q = r round(x / r) (r = 0: q = x);
2. velocity: the true v (``exact``), or (q_k - q_{k-1}) / (t_k - t_{k-1}) (``difference``,
   0 for the first sample); then, if ``sensor_velocity_cutoff_hz`` fc > 0, the first-order
   low-pass y_k = y_{k-1} + (1 - exp(-2 pi fc dt)) (v_k - y_{k-1}) (exact for a velocity
   held over the step; y starts at the first sample's velocity);
3. white noise of the given standard deviations added to q, v and the reported effort
   (numpy PCG64 seeded by ``sensor_seed``; standard normals drawn per sample, position
   first, then velocity, then effort, only for the kinds whose deviation is non-zero);
4. delay: the sample of ``sensor_delay_steps`` samples ago is reported (the first sample
   until one is that old).

The applied effort itself is never changed: only its report.  :func:`make_sensor` returns
None for the exact sensor, so the exact plant pays nothing.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ['Sample', 'Sensor', 'make_sensor', 'is_exact']

#: One report: positions, velocities, efforts (lists, one value per joint).
Sample = tuple[list[float], list[float], list[float]]


def is_exact(params: Mapping[str, Any]) -> bool:
    """Return whether a validated plant section's sensor reports the true state."""
    return (not any(params['sensor_resolution']) and params['sensor_velocity'] == 'exact'
            and not any(params['sensor_velocity_cutoff_hz'])
            and not any(params['sensor_position_noise'])
            and not any(params['sensor_velocity_noise'])
            and not any(params['sensor_effort_noise']) and params['sensor_delay_steps'] == 0)


class Sensor:
    """The sensor of ``n`` joints (see the module docstring); ``measure`` once per state."""

    def __init__(self, *, n: int, resolution: Sequence[float], velocity: str = 'exact',
                 cutoff_hz: Sequence[float] = (), position_noise: Sequence[float] = (),
                 velocity_noise: Sequence[float] = (), effort_noise: Sequence[float] = (),
                 seed: int = 0, delay_steps: int = 0) -> None:
        if velocity not in ('exact', 'difference'):
            raise ValueError(f'sensor velocity must be exact or difference, got {velocity!r}')
        if delay_steps < 0:
            raise ValueError(f'sensor delay must be >= 0 steps, got {delay_steps}')
        self.n = int(n)
        self.resolution = self._per_joint(resolution, 'resolution')
        self.difference = velocity == 'difference'
        self.cutoff_hz = self._per_joint(cutoff_hz, 'cutoff_hz')
        self.noise = [self._per_joint(sd, name) for sd, name in
                      ((position_noise, 'position_noise'), (velocity_noise, 'velocity_noise'),
                       (effort_noise, 'effort_noise'))]
        self.seed = int(seed)
        self.delay_steps = int(delay_steps)
        self.reset()

    def _per_joint(self, values: Sequence[float], name: str) -> list[float]:
        out = [float(v) for v in values] or [0.0]
        if len(out) == 1:
            out = out * self.n
        if len(out) != self.n:
            raise ValueError(f'sensor {name} has {len(out)} entries for {self.n} joints')
        if any(not (v >= 0.0 and math.isfinite(v)) for v in out):
            raise ValueError(f'sensor {name} must be finite and >= 0, got {out}')
        return out

    def reset(self) -> None:
        """Forget every sample and restart the noise from the seed."""
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        #: the last sample before noise: (counts q, time ns, velocity), None before the first
        self._last: tuple[list[float], int, list[float]] | None = None
        self._queue: deque[Sample] = deque(maxlen=self.delay_steps + 1)

    def quantise(self, x: Sequence[float]) -> list[float]:
        """Return the positions as whole counts of each joint's resolution."""
        return [r * round(xi / r) if r > 0.0 else float(xi)
                for xi, r in zip(x, self.resolution)]

    def measure(self, t_ns: int, x: Sequence[float], v: Sequence[float],
                effort: Sequence[float]) -> Sample:
        """Take the sample of the true state at ``t_ns`` (ns); return the one reported now."""
        q = self.quantise(x)
        last = self._last
        dt = 0.0 if last is None else (t_ns - last[1]) * 1e-9
        if not self.difference:
            vel = [float(vi) for vi in v]
        elif dt > 0.0:
            vel = [(a - b) / dt for a, b in zip(q, last[0])]
        else:                       # the first sample (or no time since the last)
            vel = [0.0] * self.n
        if dt > 0.0:                # the low-pass, from the last sample's output
            vel = [y + (1.0 - math.exp(-2.0 * math.pi * fc * dt)) * (vi - y) if fc > 0.0
                   else vi for vi, y, fc in zip(vel, last[2], self.cutoff_hz)]
        self._last = (q, t_ns, vel)
        sample = [list(q), list(vel), [float(e) for e in effort]]
        for values, sd in zip(sample, self.noise):
            if any(sd):
                draw = self._rng.standard_normal(self.n)
                for i in range(self.n):
                    values[i] += sd[i] * float(draw[i])
        self._queue.append((sample[0], sample[1], sample[2]))
        return self._queue[0]


def make_sensor(params: Mapping[str, Any]) -> Sensor | None:
    """Build the sensor of a validated plant section; None when it reports the true state."""
    if is_exact(params):
        return None
    return Sensor(n=len(params['joints']), resolution=params['sensor_resolution'],
                  velocity=params['sensor_velocity'],
                  cutoff_hz=params['sensor_velocity_cutoff_hz'],
                  position_noise=params['sensor_position_noise'],
                  velocity_noise=params['sensor_velocity_noise'],
                  effort_noise=params['sensor_effort_noise'], seed=params['sensor_seed'],
                  delay_steps=params['sensor_delay_steps'])
