"""
Reference trajectories over many runs, sampled for a block of steps at once.

The same per-joint shapes as :class:`adaptive_friction_ros.core.references.Reference`
(square wave starting at +A, sine, constant), with amplitude, period and offset arrays of
shape ``(runs, joints)``; the joint's shape is the same in every run of a batch.  A block of
K step times gives arrays ``(K, runs, joints)``, in the scalar sample's float order.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ['BatchReference', 'BatchReferenceError']


class BatchReferenceError(ValueError):
    """A reference shape the batch reference does not know."""


class BatchReference:
    """Per-joint ``shapes``; ``amplitude``, ``period`` (s), ``offset`` arrays (runs, n)."""

    def __init__(self, *, shapes: Sequence[str], amplitude: np.ndarray, period: np.ndarray,
                 offset: np.ndarray) -> None:
        self.shapes = list(shapes)
        for shape in self.shapes:
            if shape not in ('square', 'sine', 'constant'):
                raise BatchReferenceError(f'unknown reference shape {shape!r}')
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.period = np.asarray(period, dtype=float)
        self.offset = np.asarray(offset, dtype=float)

    def block(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (positions, velocities, accelerations), each (K, runs, n), at times ``t``."""
        runs, n = self.amplitude.shape
        tt = np.asarray(t, dtype=float)[:, None]
        # joint-major (each joint's (K, runs) contiguous): the layout of the plant's states
        pos = np.zeros((tt.shape[0], n, runs)).transpose(0, 2, 1)
        vel = np.zeros_like(pos)
        acc = np.zeros_like(pos)
        for j, shape in enumerate(self.shapes):
            a, p, c = self.amplitude[:, j], self.period[:, j], self.offset[:, j]
            if shape == 'square':
                # (t / p) % 1.0 of the scalar sample, exactly: t / p >= 0, whose fractional
                # part is a float; np.mod took most of the block's time
                cycles = tt / p
                phase = cycles - np.floor(cycles)
                pos[:, :, j] = c + np.where(phase < 0.5, a, -a)
            elif shape == 'sine':
                w = 2.0 * math.pi / p
                sw, cw = np.sin(w * tt), np.cos(w * tt)
                pos[:, :, j] = c + a * sw
                vel[:, :, j] = a * w * cw
                acc[:, :, j] = -a * w * w * sw
            else:
                pos[:, :, j] = c
        return pos, vel, acc
