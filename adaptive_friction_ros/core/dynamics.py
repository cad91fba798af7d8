r"""
Rigid-body terms of the plant models, shared by the plant and by model-based laws.

Two-link planar arm (paper eqs. 30-33), :math:`\tau = M(\theta)\ddot\theta + V + G + F`::

    M11 = l2^2 m2 + 2 l1 l2 m2 c2 + l1^2 (m1 + m2)      M12 = l2^2 m2 + l1 l2 m2 c2
    M22 = l2^2 m2
    V1 = -m2 l1 l2 s2 w2^2 - 2 m2 l1 l2 s2 w1 w2         V2 = m2 l1 l2 s2 w1^2
    G1 = m2 l2 g c12 + (m1 + m2) l1 g c1                 G2 = m2 l2 g c12

V already contains the joint velocities (it is the vector of Coriolis/centrifugal torques).
The single mass is the n-joint case with M = m I and V = G = 0.  Any other serial robot:
``model_source: mujoco`` (:mod:`adaptive_friction_ros.core.mujoco_dynamics`).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

__all__ = ['ArmDynamics', 'MassDynamics', 'make_dynamics']

_AT_REST = (0.0, 0.0)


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
        m1, m2, l1, l2, g = self.m1, self.m2, self.l1, self.l2, self.g
        # constant factors of M11 = l2^2 m2 + 2 l1 l2 m2 c2 + l1^2 (m1 + m2), M12, M22, V, G
        self._k = (l2 * l2 * m2, l1 * l2 * m2, l1 * l1 * (m1 + m2), 2.0 * l1 * l2 * m2,
                   m2 * l1 * l2, m2 * l2 * g, (m1 + m2) * l1 * g)

    def terms(self, th: Sequence[float],
              w: Sequence[float]) -> tuple[float, float, float, float, float]:
        """
        Return ``(M11, M12, M22, b1, b2)``: the mass matrix entries (kg m^2) and b = V + G (N m).

        The one place the arm's equations (31)-(33) are written; :meth:`inertia`, :meth:`bias`
        and the plant's accelerations all come from here (flat floats: the plant calls this
        twice per substep).  The products of constants are taken once in ``__init__`` in the
        order of the left-to-right products above, so the values are bit-identical to them.
        """
        k22, k12, k11, k11c, kh, kg2, kg1 = self._k
        w1, w2 = w[0], w[1]
        c2 = math.cos(th[1])
        m12 = k22 + k12 * c2
        m11 = k22 + k11c * c2 + k11
        h = kh * math.sin(th[1])
        g2 = kg2 * math.cos(th[0] + th[1])
        b1 = -h * w2 * w2 - 2.0 * h * w1 * w2 + g2 + kg1 * math.cos(th[0])
        b2 = h * w1 * w1 + g2
        return m11, m12, k22, b1, b2

    def inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return the mass matrix M(theta) (kg m^2)."""
        m11, m12, m22, _, _ = self.terms(th, _AT_REST)
        return [[m11, m12], [m12, m22]]

    def inverse_inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return M(theta)^-1 (closed-form 2x2 inverse)."""
        a, b, d, _, _ = self.terms(th, _AT_REST)
        det = a * d - b * b
        return [[d / det, -b / det], [-b / det, a / det]]

    def bias(self, th: Sequence[float], w: Sequence[float]) -> list[float]:
        """Return V(theta, w) + G(theta) (N m)."""
        _, _, _, b1, b2 = self.terms(th, w)
        return [b1, b2]


def make_dynamics(params: Mapping[str, Any], n: int) -> Any:
    """
    Build the rigid-body model named by ``params['model']`` for ``n`` joints.

    With ``model_source: mujoco`` (estimator, controller) the terms come from the MJCF
    ``model_file`` instead (:class:`~adaptive_friction_ros.core.mujoco_dynamics.
    MujocoDynamics`, MuJoCo imported only then).
    """
    if params.get('model_source') == 'mujoco':
        from adaptive_friction_ros.core.mujoco_dynamics import MujocoDynamics

        return MujocoDynamics(model_file=params['model_file'], joints=params['joints'])
    if params['model'] == 'two_link':
        if n != 2:
            raise ValueError(f'model two_link needs exactly 2 joints, got {n}')
        return ArmDynamics(masses=params['link_masses'], lengths=params['link_lengths'],
                           gravity=params['gravity'])
    return MassDynamics(params['mass'], n)
