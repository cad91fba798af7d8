r"""
The single-mass Coulomb step for many runs, compiled with numba when it is installed.

:func:`coulomb_steps` is :meth:`sim_plant.models.Plant._coulomb_step` (the closed-form
zero-order-hold step with exact stiction, EQUATIONS.md section 1) written as a loop over
every run and joint, with the scalar step's float operations in its order, so each is the
scalar plant's to the bit:

* moving, and the velocity does not reach zero inside dt (same signs, or the stop
  :math:`t_s = -v/a` beyond dt): :math:`x + v\,dt + \tfrac12 a\,dt^2`, :math:`v + a\,dt`
  with :math:`m a = u - k_c\,\mathrm{sgn}(v)`;
* otherwise stopped at :math:`t_s` (from rest: :math:`t_s = 0`), then held while
  :math:`|u| \le k_c`, else sliding from rest with :math:`m a = u - k_c\,\mathrm{sgn}(u)`.

:class:`sim_plant.batch_plant.BatchCoulombPlant` imports this module when numba is
installed (:mod:`adaptive_friction_ros.core.compiled`) and keeps its numpy step otherwise.
"""

from __future__ import annotations

from adaptive_friction_ros.core.compiled import jit
import numpy as np

__all__ = ['coulomb_steps']


@jit
def _steps(x, v, u, kc, m, dt, x_out, v_out):
    for i in range(x.shape[0]):
        xi, vi, ui, k = x[i], v[i], u[i], kc[i]
        t = dt
        if vi != 0.0:
            a = (ui - (k if vi > 0.0 else -k)) / m[i]
            # same signs (no stop): a / v, since a * v underflows to 0 for a subnormal v
            if a / vi >= 0.0 or -vi / a > t:
                x_out[i] = xi + vi * t + 0.5 * a * t * t
                v_out[i] = vi + a * t
                continue
            t_stop = -vi / a
            xi += 0.5 * vi * t_stop
            t -= t_stop
        # at rest (from the start or from the crossing): the stick/slip test
        if abs(ui) <= k or t <= 0.0:
            x_out[i] = xi
            v_out[i] = 0.0
            continue
        a = (ui - (k if ui > 0.0 else -k)) / m[i]
        x_out[i] = xi + 0.5 * a * t * t
        v_out[i] = a * t


def coulomb_steps(x: np.ndarray, v: np.ndarray, u: np.ndarray, kc: np.ndarray,
                  mass: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the positions (m) and velocities (m/s) after ``dt`` s: new arrays, shaped as x.

    ``x``, ``v``, ``u`` (applied, saturated efforts, N), ``kc`` (N) and ``mass`` (kg) are
    arrays of one shape ((runs, joints) in the batch plant; copied when not C-ordered
    float64).
    """
    x_out, v_out = np.empty(x.shape), np.empty(x.shape)        # C order: ravel is a view
    rows = (np.ascontiguousarray(a, dtype=float).reshape(-1) for a in (x, v, u, kc, mass))
    _steps(*rows, float(dt), x_out.reshape(-1), v_out.reshape(-1))
    return x_out, v_out
