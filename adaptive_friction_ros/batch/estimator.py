r"""
The estimators over many runs: the scalar Lyapunov law and the fixed estimate.

Interface (what a replay of recorded data can call as well)::

    khat = estimator.update(t, dt, x, v, u, ref)     # arrays (runs, joints) -> (runs, joints)

with ``u`` the effort applied over the step that ended at ``t`` and ``ref`` the reference
sample (unused by these laws).  :class:`BatchLyapunov` is
:class:`adaptive_friction_ros.core.lyapunov.LyapunovEstimator` in its single-mass form
(``model: single_mass``, exact velocity, no dead zone), elementwise: over a step from
:math:`v_0` to :math:`v_1`,

.. math:: \hat k_1 = \hat k_0 + \sigma\left[(s u - \hat k_0)\,dt/m - s(v_1 - v_0)\right]

with the chord slope :math:`\sigma` of the joint's shape (capped at :math:`m/dt`),
:math:`s = \mathrm{sgn}(v_1)` while moving, the intent sign :math:`\mathrm{sgn}(u)` when
stuck over the whole step (no speed term), held when the joint stops or reverses; then
``raise_only`` (a stuck step may not lower khat) and the projection on
:math:`[0, \hat k_{max}]`.
"""

from __future__ import annotations

from typing import Sequence

from adaptive_friction_ros.core.batch_scalars import scalar, ZERO
from adaptive_friction_ros.core.shaping_batch import Chords
import numpy as np

__all__ = ['BatchEstimatorError', 'BatchFixed', 'BatchLyapunov']


class BatchEstimatorError(ValueError):
    """Estimator settings the batch law does not take."""


def _project(value: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Return ``value`` on ``[0, hi]`` (the scalar rule: 0 below 0, hi above hi)."""
    return np.minimum(np.maximum(value, 0.0), hi)


class BatchFixed:
    """A constant estimate: ``khat_initial`` projected on ``[0, khat_max]`` (runs, n)."""

    def __init__(self, *, khat_initial: np.ndarray, khat_max: np.ndarray) -> None:
        self.khat = _project(np.asarray(khat_initial, dtype=float),
                             np.asarray(khat_max, dtype=float))

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref=None) -> np.ndarray:
        """Return the fixed estimate (runs, n), N."""
        return self.khat

    def restart(self) -> None:
        """Nothing to forget."""


class BatchLyapunov:
    """
    The single-mass Lyapunov estimator over runs; arrays ``(runs, n)`` of gains.

    ``shapes`` are per joint (the same in every run); ``k``, ``mu``, ``mass`` (kg),
    ``khat_initial``, ``khat_max`` (N) arrays; ``intent`` the sign mode (False: the
    paper's literal sgn(0) = 0); ``stuck_learning`` one of both, raise_only, hold.
    """

    def __init__(self, *, shapes: Sequence[str], k: np.ndarray, mu: np.ndarray,
                 mass: np.ndarray, khat_initial: np.ndarray, khat_max: np.ndarray,
                 intent: bool = True, stuck_learning: str = 'raise_only') -> None:
        if stuck_learning not in ('both', 'raise_only', 'hold'):
            raise BatchEstimatorError(f'unknown stuck_learning {stuck_learning!r}')
        self.k = np.asarray(k, dtype=float)
        shape = self.k.shape
        self.shapes = list(shapes)
        if len(self.shapes) != shape[1]:
            raise BatchEstimatorError(f'{len(self.shapes)} shapes for {shape[1]} joints')
        self.mu = np.broadcast_to(np.asarray(mu, dtype=float), shape)
        self.mass = np.broadcast_to(np.asarray(mass, dtype=float), shape)
        self.khat_max = np.broadcast_to(np.asarray(khat_max, dtype=float), shape)
        self._initial = np.broadcast_to(np.asarray(khat_initial, dtype=float), shape)
        self.intent = bool(intent)
        self.raise_only = stuck_learning == 'raise_only'
        self.hold_at_rest = stuck_learning == 'hold'
        self._chords = Chords(self.shapes, self.k, self.mu)
        self._dt = None
        self.reset()

    def reset(self) -> None:
        """Return to the initial estimate and forget the previous sample."""
        self.khat = _project(self._initial, self.khat_max)
        self.restart()

    def restart(self) -> None:
        """Forget the previous sample (not the estimate): no step from it."""
        # the sample's velocity and what the next step takes of it: sign, speed, masks
        self._v = self._s = self._speed = self._moving = self._rest = None

    def _step_constants(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Return dt as a 0-d array and the chord's cap mass / dt (kept while dt is)."""
        if dt != self._dt:
            self._dt, self._constants = dt, (scalar(dt), self.mass / dt)
        return self._constants

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref=None) -> np.ndarray:
        """
        Process the states at step k (arrays (runs, n)) and return khat_k (runs, n), N.

        Call it under ``np.errstate(all='ignore')``: the branches not taken divide by zero.
        """
        v0, s0, speed0, moving0, rest0 = self._v, self._s, self._speed, self._moving, self._rest
        v1 = np.array(v, dtype=float)
        s1 = np.sign(v1)
        speed1 = np.abs(v1)
        moving = s1 != ZERO
        rest = ~moving
        self._v, self._s, self._speed, self._moving, self._rest = v1, s1, speed1, moving, rest
        if v0 is None or dt <= 0.0:
            return self.khat
        dt_array, cap = self._step_constants(dt)
        # a joint moving at v0 that stops or reverses by v1: held (s0 != 0 and s0 != s1)
        hold = (s0 != s1) & moving0
        if self.intent:
            s = np.sign(u)
            np.copyto(s, s1, where=moving)
            hold |= s == ZERO
        else:
            s = s1
            hold |= rest
        if self.hold_at_rest:
            hold |= rest
        sigma = np.fmin(self._chords(speed0, speed1), cap)
        k0 = self.khat
        # at rest at both ends v1 - v0 = 0: no speed term, as in the scalar law
        k1 = k0 + sigma * ((s * u - k0) * dt_array / self.mass - s * (v1 - v0))
        if self.raise_only:         # a step stuck from end to end may not lower khat
            np.copyto(k1, k0, where=(k1 < k0) & rest & rest0)
        k1 = np.minimum(np.maximum(k1, ZERO), self.khat_max)
        np.copyto(k1, k0, where=hold)
        self.khat = k1
        return k1
