r"""
Rigid-body terms of the plant models, shared by the plant and by model-based laws.

Two-link planar arm (paper eqs. 30-33), :math:`\tau = M(\theta)\ddot\theta + V + G + F`::

    M11 = l2^2 m2 + 2 l1 l2 m2 c2 + l1^2 (m1 + m2)      M12 = l2^2 m2 + l1 l2 m2 c2
    M22 = l2^2 m2
    V1 = -m2 l1 l2 s2 w2^2 - 2 m2 l1 l2 s2 w1 w2         V2 = m2 l1 l2 s2 w1^2
    G1 = m2 l2 g c12 + (m1 + m2) l1 g c1                 G2 = m2 l2 g c12

V already contains the joint velocities (it is the vector of Coriolis/centrifugal torques).
The single mass is the n-joint case with M = m I and V = G = 0.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

__all__ = ['ArmDynamics', 'MassDynamics', 'make_dynamics']


class MassDynamics:
    """Independent masses ``m`` per joint: M = m I, V = G = 0."""

    def __init__(self, mass: float, n: int) -> None:
        self.mass = float(mass)
        self.n = n

    def bias(self, th: Sequence[float], w: Sequence[float]) -> list[float]:
        """Return V + G (zero for free masses)."""
        return [0.0] * self.n

    def inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return M(theta) as nested lists."""
        return [[self.mass if i == j else 0.0 for j in range(self.n)] for i in range(self.n)]

    def inverse_inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return M(theta)^-1 as nested lists."""
        inv = 1.0 / self.mass
        return [[inv if i == j else 0.0 for j in range(self.n)] for i in range(self.n)]


class ArmDynamics:
    """Two-link planar arm: masses m1, m2 (kg), lengths l1, l2 (m), gravity g (m/s^2)."""

    n = 2

    def __init__(self, *, masses: Sequence[float], lengths: Sequence[float],
                 gravity: float) -> None:
        self.m1, self.m2 = float(masses[0]), float(masses[1])
        self.l1, self.l2 = float(lengths[0]), float(lengths[1])
        self.g = float(gravity)

    def inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return the mass matrix M(theta) (kg m^2)."""
        m2, l1, l2 = self.m2, self.l1, self.l2
        c2 = math.cos(th[1])
        m22 = l2 * l2 * m2
        m12 = m22 + l1 * l2 * m2 * c2
        m11 = m22 + 2.0 * l1 * l2 * m2 * c2 + l1 * l1 * (self.m1 + m2)
        return [[m11, m12], [m12, m22]]

    def inverse_inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return M(theta)^-1 (closed-form 2x2 inverse)."""
        (a, b), (_, d) = self.inertia(th)
        det = a * d - b * b
        return [[d / det, -b / det], [-b / det, a / det]]

    def bias(self, th: Sequence[float], w: Sequence[float]) -> list[float]:
        """Return V(theta, w) + G(theta) (N m)."""
        m1, m2, l1, l2, g = self.m1, self.m2, self.l1, self.l2, self.g
        h = m2 * l1 * l2 * math.sin(th[1])
        c12 = math.cos(th[0] + th[1])
        g2 = m2 * l2 * g * c12
        v1 = -h * w[1] * w[1] - 2.0 * h * w[0] * w[1]
        v2 = h * w[0] * w[0]
        return [v1 + g2 + (m1 + m2) * l1 * g * math.cos(th[0]), v2 + g2]


def make_dynamics(params: Mapping[str, Any], n: int) -> MassDynamics | ArmDynamics:
    """Build the rigid-body model named by ``params['model']`` for ``n`` joints."""
    if params['model'] == 'two_link':
        if n != 2:
            raise ValueError(f'model two_link needs exactly 2 joints, got {n}')
        return ArmDynamics(masses=params['link_masses'], lengths=params['link_lengths'],
                           gravity=params['gravity'])
    return MassDynamics(params['mass'], n)
