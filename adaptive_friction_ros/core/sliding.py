r"""
The sliding-surface terms of the paper's section 4 (EQUATIONS.md section 4), one home each.

With the tracking errors :math:`e_x = x - x_d` (m) and :math:`e_v = v - \dot x_d` (m/s):

.. math::

    E = e_v + \lambda e_x, \qquad
    u_{push} = m(-\alpha E - \lambda e_v + \ddot x_d)

so that the sliding-surface law :math:`u = \hat k s + u_{push}` gives
:math:`m E' = -m \alpha E - (k_c - \hat k) s` while moving.  ``lambda`` and ``alpha`` are in
1/s, ``m`` in kg, the push in N.

:class:`~adaptive_friction_ros.core.control.SlidingSurfaceLaw` commands the push; the periodic,
state-periodic and gradient estimators take their intent sign at rest from the same function,
so that the estimator's ``s_k`` and the controller's ``s_k`` are the same number.
"""

from __future__ import annotations

__all__ = ['sliding_error', 'sliding_push']


def sliding_error(x: float, v: float, pos: float, vel: float, lam: float) -> float:
    """Return the sliding variable E = e_v + lambda e_x (m/s) with e_x = x - xd, e_v = v - xd'."""
    return (v - vel) + lam * (x - pos)


def sliding_push(x: float, v: float, pos: float, vel: float, acc: float, *, alpha: float,
                 lam: float, mass: float) -> float:
    """
    Return the friction-free sliding-surface command m(-alpha E - lambda e_v + xd'') in N.

    ``pos``, ``vel``, ``acc`` are the reference sample xd, xd', xd'' at the same time as the
    state (x, v).  This is the controller's feedback push and, at rest, the direction of the
    estimators' intent sign.
    """
    ev = v - vel
    return mass * (-alpha * sliding_error(x, v, pos, vel, lam) - lam * ev + acc)
