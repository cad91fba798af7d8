"""
Reference trajectories per joint: square wave, sine and constant.

Each sample is (position, velocity, acceleration).  The square wave starts at +A for the
first half period and its derivatives are zero (the jumps are steps, as in the paper).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

__all__ = ['Reference', 'make_reference', 'sample_at', 'square_half_period']

Sample = tuple[list[float], list[float], list[float]]


class Reference:
    """A per-joint reference: ``shape[i]`` with ``amplitude``, ``period``, ``offset``."""

    def __init__(self, *, shape: Sequence[str], amplitude: Sequence[float],
                 period: Sequence[float], offset: Sequence[float]) -> None:
        self.shape = list(shape)
        self.amplitude = [float(a) for a in amplitude]
        self.period = [float(p) for p in period]
        self.offset = [float(o) for o in offset]
        self.n = len(self.shape)

    def sample(self, t: float) -> Sample:
        """Return (positions, velocities, accelerations) at time ``t`` in seconds."""
        pos, vel, acc = [0.0] * self.n, [0.0] * self.n, [0.0] * self.n
        for i in range(self.n):
            shape, a, p, c = self.shape[i], self.amplitude[i], self.period[i], self.offset[i]
            if shape == 'square':
                phase = (t / p) % 1.0
                pos[i] = c + (a if phase < 0.5 else -a)
            elif shape == 'sine':
                w = 2.0 * math.pi / p
                sw, cw = math.sin(w * t), math.cos(w * t)
                pos[i] = c + a * sw
                vel[i] = a * w * cw
                acc[i] = -a * w * w * sw
            else:
                pos[i] = c
        return pos, vel, acc


def sample_at(sample: Sample, dt: float) -> Sample:
    r"""
    Return a reference sample carried ``dt`` seconds along by its own derivatives.

    :math:`x_d(t + dt) \approx x_d + \dot x_d\,dt + \tfrac12 \ddot x_d\,dt^2`,
    :math:`\dot x_d + \ddot x_d\,dt`, :math:`\ddot x_d`.  A realtime node holds the newest
    reference sample, stamped a little before or after the state it controls; carried to the
    state's stamp, the reference and the state belong to the same time (for a sine and a
    1 ms offset this removes an error of vd dt ~ 3 mm).  ``dt = 0`` returns ``sample`` itself,
    so a lockstep run (equal stamps) is unchanged to the bit.
    """
    if dt == 0.0:
        return sample
    pos, vel, acc = sample
    half = 0.5 * dt * dt
    return ([p + v * dt + a * half for p, v, a in zip(pos, vel, acc)],
            [v + a * dt for v, a in zip(vel, acc)], list(acc))


def make_reference(params: Mapping[str, Any]) -> Reference:
    """Build a :class:`Reference` from a validated ``reference`` section."""
    return Reference(shape=params['shape'], amplitude=params['amplitude'],
                     period=params['period'], offset=params['offset'])


def square_half_period(params: Mapping[str, Any]) -> float | None:
    """Return the half period of a square-wave reference (all joints square), else None."""
    shapes = params.get('shape') if params else None
    if shapes and all(s == 'square' for s in shapes):
        return 0.5 * min(params['period'])
    return None
