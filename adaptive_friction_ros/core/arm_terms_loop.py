"""
The arm's rigid-body terms as one compiled loop over runs (numba; see ``core.compiled``).

:func:`arm_rows` is :func:`~adaptive_friction_ros.core.batch_dynamics.arm_terms`'s numpy
expressions written a run at a time, with the same operations in the same order (so the
same bits), in one call instead of 16 numpy calls.  ``arm_terms`` imports this module on
its first call with numba installed: importing numba costs 0.3 s that the realtime nodes
and the single-mass batch never pay.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.compiled import jit
import numpy as np

__all__ = ['arm_rows']


@jit
def arm_rows(k22, k12, k11, k11c, kh, kg2, kg1, th0, th1, w0, w1):
    """
    Return (M11, M12, b1, b2) of :func:`~adaptive_friction_ros.core.batch_dynamics.arm_terms`.

    The same expressions, a run at a time; every argument a float64 row of one length.
    """
    n = th0.shape[0]
    m11, m12, b1, b2 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for r in range(n):
        c2 = math.cos(th1[r])
        m12[r] = k22[r] + k12[r] * c2
        m11[r] = k22[r] + k11c[r] * c2 + k11[r]
        h = kh[r] * math.sin(th1[r])
        g2 = kg2[r] * math.cos(th0[r] + th1[r])
        hw0 = h * w0[r]
        hw0w1 = hw0 * w1[r]
        b1[r] = g2 - (h * w1[r] * w1[r] + (hw0w1 + hw0w1)) + kg1[r] * math.cos(th0[r])
        b2[r] = hw0 * w0[r] + g2
    return m11, m12, b1, b2
