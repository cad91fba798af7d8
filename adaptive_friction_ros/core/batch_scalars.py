"""
Read-only 0-d float arrays for the constants of the batch engine's numpy expressions.

numpy converts a Python float operand on every call: at 100 runs ``a > 0.0`` takes about
three times as long as ``a > ZERO`` and ``a * 0.5`` half again as long as ``a * HALF``; the
values (float64) and so the results are the same.  :func:`scalar` makes one for a number
used at every step (dt, h).
"""

from __future__ import annotations

import numpy as np

__all__ = ['scalar', 'HALF', 'ONE', 'ZERO']


def scalar(value: float) -> np.ndarray:
    """Return ``value`` as a read-only 0-d float64 array."""
    out = np.array(float(value))
    out.flags.writeable = False
    return out


ZERO = scalar(0.0)
HALF = scalar(0.5)
ONE = scalar(1.0)
