r"""
The section-4 laws' shared parts over runs, and the gradient baseline (EQUATIONS.md 4).

:class:`BatchSlidingLaw` computes, as the sliding-surface controller does at the same step,
the direction :math:`s_k` (``sgn(v)``, at rest the sign of the push
:math:`m(-\alpha E - \lambda e_v + \ddot x_d)` or 0) and
:math:`E_k = e_v + \lambda e_x` (0 while the applied effort was at ``effort_limit``:
anti-windup), and the check that an update would drive the command past the limit.
:class:`BatchGradient` is :math:`\hat k \leftarrow \Pi(\hat k - \gamma s E\,dt)` on
:math:`[0, \hat k_{max}]`.  Arrays (runs, n); the scalar laws'
(:mod:`adaptive_friction_ros.core.sliding_laws`) float operations, in their order.
"""

from __future__ import annotations

import numpy as np

__all__ = ['BatchGradient', 'BatchSlidingLaw']


class BatchSlidingLaw:
    """Shared parts: ``alpha``, ``lam`` (1/s), ``mass`` (kg), ``effort_limit`` (N) (runs, n)."""

    def __init__(self, *, alpha: np.ndarray, lam: np.ndarray, mass: np.ndarray,
                 effort_limit: np.ndarray, khat_initial: np.ndarray, khat_max: np.ndarray,
                 intent: bool = True) -> None:
        self.alpha, self.lam, self.mass = alpha, lam, mass
        self.limit = np.asarray(effort_limit, dtype=float)
        self._has_limit = self.limit > 0.0
        self.khat_max = np.asarray(khat_max, dtype=float)
        self._initial = np.minimum(np.maximum(np.asarray(khat_initial, dtype=float), 0.0),
                                   self.khat_max)
        self.intent = bool(intent)
        self.reset()

    def reset(self) -> None:
        """Return to the initial estimate."""
        self.khat = self._initial.copy()

    def restart(self) -> None:
        """Forget the previous sample (nothing for the gradient law)."""

    def _project(self, value: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(value, 0.0), self.khat_max)

    def signed_errors(self, x: np.ndarray, v: np.ndarray, ref: tuple,
                      u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (s_k, E_k) (runs, n); keep the push for :meth:`saturates`."""
        pos, vel, acc = ref
        ev = v - vel
        e = ev + self.lam * (x - pos)
        held = self._has_limit & (np.abs(u) >= self.limit)
        errors = np.where(held, 0.0, e)
        push = self.mass * (-self.alpha * e - self.lam * ev + acc)
        self._push = np.where((v == 0.0) | self._has_limit, push, 0.0)
        rest = np.sign(self._push) if self.intent else 0.0
        return np.where(v != 0.0, np.sign(v), rest), errors

    def saturates(self, khat: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Return where the command ``khat s + push`` would exceed ``effort_limit``."""
        return self._has_limit & (np.abs(khat * s + self._push) > self.limit)


class BatchGradient(BatchSlidingLaw):
    """The constant-parameter gradient law; ``gamma`` (N/m) (runs, n)."""

    def __init__(self, *, gamma: np.ndarray, **kwargs) -> None:
        self.gamma = np.asarray(gamma, dtype=float)
        super().__init__(**kwargs)

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref: tuple) -> np.ndarray:
        """Return khat_k (runs, n), N."""
        s, e = self.signed_errors(x, v, ref, u)
        if dt > 0.0:
            k = self._project(self.khat - self.gamma * s * e * dt)
            self.khat = np.where(self.saturates(k, s), self.khat, k)
        return self.khat
