r"""
The single-mass control laws over many runs (EQUATIONS.md sections 1 and 4), exact sensor.

* feedback linearisation (eq. 5): :math:`u = \hat k s - g_1 (x - x_d) - g_2 v`;
* sliding surface (eq. 21): :math:`u = \hat k s + m(-\alpha E - \lambda e_v + \ddot x_d)`,
  :math:`E = e_v + \lambda e_x`.

``s`` is :func:`~adaptive_friction_ros.core.control.compensation_sign` elementwise:
:math:`\mathrm{sgn}(v)` while moving, at rest the sign of the feedback push (``intent``) or 0.
The command is then clipped to ``effort_limit`` where that is > 0.  Arrays ``(runs, n)``;
every float operation is the scalar law's, in its order.
"""

from __future__ import annotations

from adaptive_friction_ros.core.batch_scalars import ZERO
import numpy as np

__all__ = ['BatchController', 'BatchControllerError']


class BatchControllerError(ValueError):
    """A control law the batch controller does not take."""


class BatchController:
    """
    One control law over runs (the same law, sign mode and compensation in every run).

    ``law`` feedback_linearization (``g1``, ``g2``) or sliding_surface (``alpha``, ``lam``
    in 1/s, ``mass`` in kg); ``effort_limit`` in N (0 = none); arrays (runs, n).
    """

    def __init__(self, *, law: str, effort_limit: np.ndarray, intent: bool = True,
                 compensate: bool = True, g1: np.ndarray | None = None,
                 g2: np.ndarray | None = None, alpha: np.ndarray | None = None,
                 lam: np.ndarray | None = None, mass: np.ndarray | None = None) -> None:
        if law not in ('feedback_linearization', 'sliding_surface'):
            raise BatchControllerError(f'control law {law!r} is not batched')
        self.law = law
        self.limit = np.asarray(effort_limit, dtype=float)
        self._has_limit = self.limit > 0.0
        self._any_limit = bool(self._has_limit.any())
        self.intent = bool(intent)
        self.compensate = bool(compensate)
        self.g1, self.g2 = g1, g2
        self.alpha, self.lam, self.mass = alpha, lam, mass
        # the laws' -g1 and -alpha, negated once (the same bits as negating at every step)
        self._neg_g1 = None if g1 is None else -np.asarray(g1, dtype=float)
        self._neg_alpha = None if alpha is None else -np.asarray(alpha, dtype=float)
        self.saturated = np.zeros(self.limit.shape, dtype=bool)

    def feedback(self, x: np.ndarray, v: np.ndarray,
                 ref: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
        """Return the command without the friction feed-forward (the intent push), N."""
        pos, vel, acc = ref
        if self.law == 'feedback_linearization':
            return self._neg_g1 * (x - pos) - self.g2 * v
        ev = v - vel
        e = ev + self.lam * (x - pos)
        return self.mass * (self._neg_alpha * e - self.lam * ev + acc)

    def compute(self, x: np.ndarray, v: np.ndarray,
                ref: tuple[np.ndarray, np.ndarray, np.ndarray],
                khat: np.ndarray) -> np.ndarray:
        """Return the effort command (runs, n) for the states, reference samples, estimates."""
        u = self.feedback(x, v, ref)
        if self.compensate:
            s = np.sign(v)
            if self.intent:                 # at rest: the push's sign
                np.copyto(s, np.sign(u), where=s == ZERO)
            u = u + khat * s
        if self._any_limit:
            over = self._has_limit & (np.abs(u) > self.limit)
            self.saturated = over
            if np.count_nonzero(over):
                u[over] = np.copysign(self.limit[over], u[over])
        return u
