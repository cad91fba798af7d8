r"""
The two-link arm's rigid-body terms over many runs (numpy arrays), eqs. 31-33.

The same products as :meth:`adaptive_friction_ros.core.dynamics.ArmDynamics.terms`, in the
same order, elementwise over runs: :func:`arm_constants` takes per-run masses (kg), lengths
(m) and gravity (m/s^2) and returns the seven constant factors; :func:`arm_terms` returns
``(M11, M12, M22, b1, b2)`` (kg m^2 and N m, each shaped like the angles) with b = V + G.
With numba installed (:mod:`~adaptive_friction_ros.core.compiled`) and every input a row
over runs, the terms are one compiled loop over the runs instead of 16 numpy calls, with
the same operations in the same order (:mod:`~adaptive_friction_ros.core.arm_terms_loop`).
"""

from __future__ import annotations

from adaptive_friction_ros.core import compiled
import numpy as np

__all__ = ['arm_constants', 'arm_terms', 'ArmConstants']

#: (k22, k12, k11, k11c, kh, kg2, kg1): l2^2 m2, l1 l2 m2, l1^2 (m1 + m2), 2 l1 l2 m2,
#: m2 l1 l2, m2 l2 g, (m1 + m2) l1 g, each an array over runs.
ArmConstants = tuple


def arm_constants(m1: np.ndarray, m2: np.ndarray, l1: np.ndarray, l2: np.ndarray,
                  g: np.ndarray) -> ArmConstants:
    """Return the constant factors of the arm's terms for per-run parameters."""
    return (l2 * l2 * m2, l1 * l2 * m2, l1 * l1 * (m1 + m2), 2.0 * l1 * l2 * m2,
            m2 * l1 * l2, m2 * l2 * g, (m1 + m2) * l1 * g)


def _rows_of_runs(k22: object, th0: object, th1: object, w0: object, w1: object) -> bool:
    """
    Return whether the inputs are rows of one length, as the compiled loop needs.

    The loop does not check its indices.  The other six constants are k22's kin (all
    from :func:`arm_constants` of the same rows).
    """
    return (type(w0) is np.ndarray and type(w1) is np.ndarray and type(k22) is np.ndarray
            and type(th0) is np.ndarray and type(th1) is np.ndarray and th0.ndim == 1
            and th0.shape == th1.shape == w0.shape == w1.shape == k22.shape)


def arm_terms(k: ArmConstants, th0: np.ndarray, th1: np.ndarray, w0: np.ndarray | float,
              w1: np.ndarray | float) -> tuple[np.ndarray, ...]:
    """Return (M11, M12, M22, b1, b2) at angles (th0, th1) and velocities (w0, w1)."""
    k22, k12, k11, k11c, kh, kg2, kg1 = k
    if compiled.AVAILABLE and _rows_of_runs(k22, th0, th1, w0, w1):
        from adaptive_friction_ros.core.arm_terms_loop import arm_rows

        m11, m12, b1, b2 = arm_rows(k22, k12, k11, k11c, kh, kg2, kg1, th0, th1, w0, w1)
        return m11, m12, k22, b1, b2
    c2 = np.cos(th1)
    m12 = k22 + k12 * c2
    m11 = k22 + k11c * c2 + k11
    h = kh * np.sin(th1)
    g2 = kg2 * np.cos(th0 + th1)
    hw0 = h * w0
    hw0w1 = hw0 * w1
    # b1 = -h w1 w1 - 2 h w0 w1 + g2 + kg1 cos th0, the same bits in two calls fewer:
    # negating and doubling commute with rounding
    b1 = g2 - (h * w1 * w1 + (hw0w1 + hw0w1)) + kg1 * np.cos(th0)
    b2 = hw0 * w0 + g2
    return m11, m12, k22, b1, b2
