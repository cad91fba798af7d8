"""
A two-link :class:`~sim_plant.models.Plant` stepped by the compiled arm kernel (numba).

:func:`scalar_arm_step` returns ``step(u, dt_ns)``, ``Plant.step`` with the substeps done
by one run of :func:`sim_plant.arm_kernel.arm_steps`: the same bits, about a tenth of the
time of the Python floats (``simulate``'s fast path for the arm; ``ClosedLoop.run(
compiled=False)`` keeps the floats).  Importing this module imports numba.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from adaptive_friction_ros.core import compiled
from adaptive_friction_ros.core.signs import saturate
from adaptive_friction_ros.core.timebase import seconds
import numpy as np
from sim_plant.arm_kernel import arm_steps, kernel_arguments

__all__ = ['scalar_arm_step']


def scalar_arm_step(plant: Any) -> Callable[[Sequence[float], int], None] | None:
    """
    Return ``step(u, dt_ns)``: ``plant.step`` of a two-link :class:`~sim_plant.models.Plant`.

    The same step (saturation, ``substeps`` substeps from ``seconds(t_ns)``, the state
    lists, ``t_ns``, ``u_applied``, ``saturated``) with the substeps compiled: one run of
    :func:`arm_steps`.  None when ``plant`` is not a bare two-link Plant or numba is not
    installed (the plant's own step serves then).
    """
    from sim_plant.models import Plant

    if not compiled.AVAILABLE or type(plant) is not Plant or not plant._arm \
            or 'step' in vars(plant):
        return None
    fr = plant.friction
    arguments = kernel_arguments(
        law=fr.law, arm=plant.dynamics._k, kc=fr.kc, viscous=fr.viscous, excess=fr.excess,
        vs=fr.vs, amp0=fr.time_amplitudes[0], amp1=fr.time_amplitudes[1],
        switch=fr.time_switch, omega=fr.time_omega, harmonics=fr.harmonics,
        period=fr.position_period, runs=1)
    th, w, tau = np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1))
    limits, substeps = plant.effort_limit, plant.substeps

    def step(u: Sequence[float], dt_ns: int) -> None:
        applied = [float(c) for c in u]
        plant.saturated = saturate(applied, limits)
        th[0, 0], th[1, 0] = plant.x
        w[0, 0], w[1, 0] = plant.v
        tau[0, 0], tau[1, 0] = applied
        arm_steps(th, w, tau, seconds(plant.t_ns), seconds(dt_ns) / substeps, substeps,
                  arguments)
        plant.x, plant.v = th[:, 0].tolist(), w[:, 0].tolist()
        plant.t_ns += dt_ns
        plant.u_applied = applied
    return step
