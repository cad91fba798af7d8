r"""
The two-link arm's midpoint substep in plain floats, for both joints moving.

:func:`arm_substeps` returns ``substeps(tau, t0, h)`` for a two-link
:class:`~sim_plant.models.Plant`: while both joints move and neither reverses inside the
substep it takes the midpoint (RK2) step

.. math::

    a_0 = M(\theta)^{-1} (\tau - b(\theta, w) - F(w)), \quad
    w_m = w + \tfrac h2 a_0, \quad \theta_m = \theta + \tfrac h2 w, \\
    a_1 = M(\theta_m)^{-1} (\tau - b(\theta_m, w_m) - F(w_m)), \quad
    \theta_1 = \theta + h w_m, \quad w_1 = w + h a_1

with :math:`M`, :math:`b = V + G` of :meth:`~adaptive_friction_ros.core.dynamics.
ArmDynamics.terms` and friction F of :class:`~sim_plant.friction.FrictionModel`, written
out in floats with the same operations in the same order as the plant's general
``_substep``, so the result is the same to the bit.  Every other substep (a joint at rest,
a reversal, kc(x)) goes to the general event loop it is given.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

__all__ = ['arm_substeps']

Substep = Callable[[Sequence[float], float, float], None]


def arm_substeps(plant: Any, general: Substep) -> Substep | None:
    """
    Return ``substeps(tau, t0, h)`` of a two-link ``plant``: its ``substeps`` substeps.

    ``general(tau, t, h)`` is the plant's full event loop on ``plant.x``, ``plant.v``; None
    for a kc(x) (the general loop then runs every substep).
    """
    fr = plant.friction
    k22, k12, k11, k11c, kh, kg2, kg1 = plant.dynamics._k
    visc0, visc1 = fr.viscous
    exc0, exc1 = fr.excess
    vs = fr.vs
    level = fr.level
    constant = fr.law == 'constant'
    kc0, kc1 = fr.kc
    cos, sin, exp = math.cos, math.sin, math.exp
    if fr.depends_on_position:
        return None

    def substeps(tau: Sequence[float], t0: float, h: float) -> None:
        """Plant.step's ``substeps`` substeps of h from t0 (t = t0 + j h, as it takes them)."""
        tau0, tau1 = tau[0], tau[1]
        half = 0.5 * h
        th0, th1 = plant.x
        w0, w1 = plant.v
        for j in range(plant.substeps):
            t = t0 + j * h
            s0 = 1.0 if w0 > 0.0 else (-1.0 if w0 < 0.0 else 0.0)
            s1 = 1.0 if w1 > 0.0 else (-1.0 if w1 < 0.0 else 0.0)
            if constant:
                lev0, lev1 = kc0, kc1
            else:
                tm = t + (h - h) + 0.5 * h
                lev0, lev1 = level(0, tm, th0), level(1, tm, th1)
            # stage 1 at (th, w), then stage 2 at the midpoint (thm, wm): M a = tau - b - F
            # over the sliding joints; a stuck joint (s = 0) is held (a = 0)
            x0, x1, v0, v1 = th0, th1, w0, w1
            fallback = not (s0 or s1)
            for stage in (0, 1):
                if fallback:
                    break
                c2 = cos(x1)
                m12 = k22 + k12 * c2
                m11 = k22 + k11c * c2 + k11
                hh = kh * sin(x1)
                g2 = kg2 * cos(x0 + x1)
                b1 = -hh * v1 * v1 - 2.0 * hh * v0 * v1 + g2 + kg1 * cos(x0)
                b2 = hh * v0 * v0 + g2
                if s0:
                    f0 = s0 * lev0 + visc0 * v0
                    if exc0:
                        f0 += s0 * exc0 * exp(-(v0 / vs) ** 2)
                    r0 = tau0 - b1 - f0
                else:
                    r0 = tau0 - b1 - 0.0
                if s1:
                    f1 = s1 * lev1 + visc1 * v1
                    if exc1:
                        f1 += s1 * exc1 * exp(-(v1 / vs) ** 2)
                    r1 = tau1 - b2 - f1
                else:
                    r1 = tau1 - b2 - 0.0
                if s0 and s1:
                    det = m11 * k22 - m12 * m12
                    a0, a1 = (k22 * r0 - m12 * r1) / det, (m11 * r1 - m12 * r0) / det
                elif s0:
                    a0, a1 = r0 / m11, 0.0
                    # Plant._modes: joint 1 stays stuck while the force to hold it is within
                    # its static level (held = tau - b - sum_j M_1j a_j)
                    fallback = not stage and abs(tau1 - b2 - (m12 * a0 + k22 * 0.0)) - (
                        lev1 + exc1) > 0.0
                else:
                    a0, a1 = 0.0, r1 / k22
                    fallback = not stage and abs(tau0 - b1 - (0.0 + m12 * a1)) - (
                        lev0 + exc0) > 0.0
                if not stage:
                    x0, x1 = th0 + half * w0, th1 + half * w1
                    v0, v1 = w0 + half * a0, w1 + half * a1
            if not fallback:
                n0 = w0 + h * a0 if s0 else 0.0
                n1 = w1 + h * a1 if s1 else 0.0
                # a reversal inside is located by the general loop
                fallback = n0 * s0 < 0.0 or n1 * s1 < 0.0
            if fallback:          # a breakaway or a reversal: the full event loop
                plant.x, plant.v = [th0, th1], [w0, w1]
                general(tau, t, h)
                (th0, th1), (w0, w1) = plant.x, plant.v
                continue
            th0, th1, w0, w1 = th0 + h * v0, th1 + h * v1, n0, n1
        plant.x, plant.v = [th0, th1], [w0, w1]
    return substeps
