r"""
The moving substeps of one mass under kc(t) = kc + a sin(omega t), compiled when it can be.

:func:`moving_substeps` takes the substeps ``j, j + 1, ...`` of one control step of a
single mass with the time-periodic Coulomb law (no viscous or Stribeck term) while the mass
moves and does not reverse inside a substep: the midpoint (RK2) substep of
:meth:`sim_plant.models.Plant._substep` with kc taken at the midpoint time
:math:`t_m = t_0 + j h + h/2`,

.. math::

    a = (u - \mathrm{sgn}(w)\,(k_c + a_j \sin \omega t_m)) / m, \quad
    w_1 = w + h a, \quad \theta_1 = \theta + h (w + a h / 2),

with :math:`a_j` the early amplitude while :math:`t_m \le t_\mathrm{switch}`, the late one
after.  It stops at the first substep it cannot take (the mass at rest, or :math:`w_1` of
the other sign: the event loop of :func:`sim_plant.scalar_mass.scalar_mass_step` locates
the reversal and applies the stick/slip test) and returns its index, or ``substeps`` when
the step is done.  The float operations are the plant's, in its order, so the result is
the plant's to the bit, interpreted or compiled.

:func:`compiled_moving_substeps` returns it compiled by numba (no fast-math, see
:mod:`adaptive_friction_ros.core.compiled`): one call a control step instead of ten
interpreted substeps, about a fifth of fig6's offline time; :func:`compiled_time_levels`
fills the trace's kc column after the run, in one call.  Importing numba (0.3 s) and
loading the cached code happen on its first call, never on importing this module.
"""

from __future__ import annotations

import functools
import math
from typing import Callable

from adaptive_friction_ros.core import compiled
import numpy as np

__all__ = ['compiled_moving_substeps', 'compiled_time_levels', 'moving_substeps',
           'time_levels']


def moving_substeps(th: float, w: float, u: float, t0: float, j: int, h: float,
                    substeps: int, kc: float, amp_early: float, amp_late: float,
                    switch: float, omega: float, m: float) -> tuple[float, float, int]:
    """
    Take substeps ``j..`` of the step from ``t0`` (s); return ``(th, w, next)``.

    ``th`` (m), ``w`` (m/s): the state at substep ``j``; ``u``: the applied effort (N), held;
    ``h``: the substep (s).  ``next`` is the first substep not taken (``substeps``: none).
    """
    half_h = 0.5 * h
    for k in range(j, substeps):
        tm = t0 + k * h + half_h
        level = kc + (amp_early if tm <= switch else amp_late) * math.sin(omega * tm)
        if w > 0.0:
            a = (u - level) / m
            w1 = w + h * a
            if w1 < 0.0:
                return th, w, k
        elif w < 0.0:
            a = (u + level) / m
            w1 = w + h * a
            if w1 > 0.0:
                return th, w, k
        else:
            return th, w, k
        th, w = th + h * (w + half_h * a), w1
    return th, w, substeps


def time_levels(t: np.ndarray, out: np.ndarray, kc: float, amp_early: float,
                amp_late: float, switch: float, omega: float) -> None:
    """
    Write kc(t) = kc + a sin(omega t) (N) at each time of ``t`` (s) into ``out``.

    :meth:`sim_plant.friction.FrictionModel.level`'s operations (the trace's kc column).
    """
    for i in range(t.shape[0]):
        out[i] = kc + (amp_early if t[i] <= switch else amp_late) * math.sin(omega * t[i])


@functools.cache
def compiled_moving_substeps() -> Callable[..., tuple[float, float, int]]:
    """Return :func:`moving_substeps` compiled (raises ``UnavailableError`` without numba)."""
    if not compiled.AVAILABLE:
        raise compiled.UnavailableError('the compiled single-mass substeps')
    return compiled.jit(moving_substeps)


@functools.cache
def compiled_time_levels() -> Callable[..., None]:
    """Return :func:`time_levels` compiled (raises ``UnavailableError`` without numba)."""
    if not compiled.AVAILABLE:
        raise compiled.UnavailableError('the compiled kc(t) column')
    return compiled.jit(time_levels)
