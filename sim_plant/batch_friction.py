r"""
The friction models of :class:`sim_plant.friction.FrictionModel` over runs (numpy arrays).

Per joint and run: the Coulomb level :math:`k_c(t, x)` (constant, time-periodic or
position-periodic; one law for all runs of a batch), the kinetic force while moving
:math:`s k_c + b v + f_s e^{-(v/v_s)^2} s` and the static level :math:`k_c + f_s`.  Arrays
are ``(joints, runs)`` (one contiguous row a joint: the substep plant's layout); every float
operation is the scalar model's, in its order.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ['BatchFriction', 'BatchFrictionError']


class BatchFrictionError(ValueError):
    """A friction law the batch model does not know."""


class BatchFriction:
    """
    Friction of ``runs`` runs (one law, per-run numbers).

    ``kc``, ``viscous``, ``excess`` are (n, runs); the law's
    parameters per run (``time_amplitudes`` (runs, 2), ``time_switch``, ``time_omega``
    (runs,), ``harmonics`` (runs, H), ``position_period`` (runs,)), ``vs`` (runs,).
    """

    def __init__(self, *, law: str, kc: np.ndarray, viscous: np.ndarray, excess: np.ndarray,
                 vs: np.ndarray, time_amplitudes: np.ndarray, time_switch: np.ndarray,
                 time_omega: np.ndarray, harmonics: np.ndarray,
                 position_period: np.ndarray) -> None:
        if law not in ('constant', 'time_periodic', 'position_periodic'):
            raise BatchFrictionError(f'unknown friction law {law!r}')
        self.law = law
        self.kc = np.asarray(kc, dtype=float)
        self.viscous = np.asarray(viscous, dtype=float)
        self.excess = np.asarray(excess, dtype=float)
        self._has_excess = bool(np.any(self.excess))
        self._has_viscous = bool(np.any(self.viscous))
        self.vs = np.asarray(vs, dtype=float)[None, :]
        amp = np.asarray(time_amplitudes, dtype=float)
        self.amp = (amp[:, 0][None, :], amp[:, 1][None, :])
        self.switch = np.asarray(time_switch, dtype=float)[None, :]
        self.omega = np.asarray(time_omega, dtype=float)[None, :]
        self.harmonics = [np.ascontiguousarray(h)[None, :]
                          for h in np.asarray(harmonics, dtype=float).T]
        self.period = np.asarray(position_period, dtype=float)[None, :]
        self.depends_on_position = law == 'position_periodic'
        self.constant = law == 'constant'
        #: kinetic friction is sgn(v) kc with a constant kc (no viscous, no Stribeck term):
        #: fixed while no joint changes sign
        self.sign_only = self.constant and not (self._has_viscous or self._has_excess)

    def level(self, t: np.ndarray | float, x: np.ndarray) -> np.ndarray:
        """Return kc (n, runs) at times ``t`` (s, scalar or (runs,)) and positions ``x``."""
        if self.law == 'constant':
            return self.kc
        if self.law == 'time_periodic':
            tt = np.asarray(t, dtype=float).reshape(1, -1)
            a = np.where(tt <= self.switch, self.amp[0], self.amp[1])
            return self.kc + a * np.sin(self.omega * tt)
        w = 2.0 * math.pi * x / self.period
        kc = self.kc
        for j, b in enumerate(self.harmonics):
            kc = kc + b * np.sin((j + 1) * w)
        return kc

    def static_level(self, t: np.ndarray | float, x: np.ndarray) -> np.ndarray:
        """Return the largest force a joint at rest holds (kc + Stribeck excess), N."""
        return self.level(t, x) + self.excess

    def kinetic(self, sign: np.ndarray, v: np.ndarray, level: np.ndarray) -> np.ndarray:
        """Return the friction force of joints moving with ``sign`` at velocity ``v``, N."""
        f = sign * level
        if self._has_viscous:
            f = f + self.viscous * v
        if self._has_excess:
            f = np.where(self.excess != 0.0,
                         f + sign * self.excess * np.exp(-(v / self.vs) ** 2), f)
        return f
