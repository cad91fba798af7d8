r"""
Friction models with exact stiction (EQUATIONS.md section 1).

While a joint moves the friction force opposes the velocity:

.. math:: F = k_c(t, x)\,\mathrm{sgn}(v) + b v + f_s e^{-(v/v_s)^2} \mathrm{sgn}(v)

with the Coulomb level :math:`k_c` (constant, time-periodic as in the paper's Fig. 6, or
position-periodic as in Fig. 8), an optional viscous term b and an optional Stribeck excess
:math:`f_s` (the static level is :math:`k_c + f_s`).  At rest the joint sticks while the
applied force is within the static level and breaks away otherwise; the plant models in
:mod:`sim_plant.models` apply that test exactly at every zero crossing.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

__all__ = ['FrictionModel', 'make_friction']


class FrictionModel:
    """Per-joint Coulomb, viscous and Stribeck friction; forces in N (N m)."""

    def __init__(self, *, kc: Sequence[float], law: str = 'constant',
                 viscous: Sequence[float] | None = None,
                 stribeck_excess: Sequence[float] | None = None,
                 stribeck_velocity: float = 0.01,
                 time_amplitudes: Sequence[float] = (5.0, 25.0), time_switch: float = 4.0,
                 time_omega: float = math.pi,
                 position_harmonics: Sequence[float] = (5.0, 2.0, 1.0),
                 position_period: float = 1.0) -> None:
        self.kc = [float(k) for k in kc]
        n = len(self.kc)
        self.law = law
        self.viscous = [float(b) for b in (viscous or [0.0] * n)]
        self.excess = [float(f) for f in (stribeck_excess or [0.0] * n)]
        self.vs = float(stribeck_velocity)
        self.time_amplitudes = (float(time_amplitudes[0]), float(time_amplitudes[1]))
        self.time_switch = float(time_switch)
        self.time_omega = float(time_omega)
        self.harmonics = [float(b) for b in position_harmonics]
        self.position_period = float(position_period)

    @property
    def constant(self) -> bool:
        """Return True when kc is the same at every time and position (law ``constant``)."""
        return self.law == 'constant'

    @property
    def is_plain_coulomb(self) -> bool:
        """Return True for constant kc with no viscous or Stribeck term (closed-form steps)."""
        return self.constant and not any(self.viscous) and not any(self.excess)

    @property
    def depends_on_position(self) -> bool:
        """Return True when kc varies with position (the plant re-evaluates it per stage)."""
        return self.law == 'position_periodic'

    def level(self, i: int, t: float, x: float) -> float:
        """Return the Coulomb level kc of joint ``i`` at time ``t`` (s) and position ``x``."""
        kc = self.kc[i]
        if self.law == 'time_periodic':
            a = self.time_amplitudes[0] if t <= self.time_switch else self.time_amplitudes[1]
            return kc + a * math.sin(self.time_omega * t)
        if self.law == 'position_periodic':
            w = 2.0 * math.pi * x / self.position_period
            for j, b in enumerate(self.harmonics):
                kc += b * math.sin((j + 1) * w)
            return kc
        return kc

    def static_level(self, i: int, t: float, x: float) -> float:
        """Return the largest force joint ``i`` holds at rest (kc + Stribeck excess)."""
        return self.level(i, t, x) + self.excess[i]

    def kinetic(self, i: int, sign: float, v: float, level: float) -> float:
        """Return the friction force of joint ``i`` moving with ``sign`` at velocity ``v``."""
        f = sign * level + self.viscous[i] * v
        if self.excess[i]:
            f += sign * self.excess[i] * math.exp(-(v / self.vs) ** 2)
        return f

    def true_kc(self, t: float, x: Sequence[float]) -> list[float]:
        """Return the true Coulomb level of every joint (for /plant/friction_truth)."""
        return [self.level(i, t, x[i]) for i in range(len(self.kc))]


def make_friction(params: Mapping[str, Any]) -> FrictionModel:
    """Build a :class:`FrictionModel` from a validated ``plant`` section."""
    return FrictionModel(
        kc=params['kc'], law=params['friction_law'], viscous=params['viscous'],
        stribeck_excess=params['stribeck_excess'],
        stribeck_velocity=params['stribeck_velocity'],
        time_amplitudes=params['kc_time_amplitudes'], time_switch=params['kc_time_switch'],
        time_omega=params['kc_time_omega'], position_harmonics=params['kc_position_harmonics'],
        position_period=params['kc_position_period'])
