r"""
The Lyapunov estimator over many settings at once, on recorded states (numpy over settings).

:class:`LyapunovBatch` runs :class:`~adaptive_friction_ros.core.lyapunov.LyapunovEstimator`'s
digital update (EQUATIONS.md sections 2 and 3) for S settings that differ only in
:data:`PER_SETTING` (the shapes, gains k and mu, the initial estimate and the projection
bound) over the same sequence of states.  Every branch of the update (moving, breakaway,
stuck with the intent sign, a joint that stops or reverses, the coupled hold, raise-only,
the dead zone ``v_eps``) depends only on the states and on the parameters the settings
share, so it is decided once per step; only the chord slope
:math:`\sigma = (g(|v_1|) - g(|v_0|)) / (|v_1| - |v_0|)` (capped at inertia / dt) and the
estimate are arrays over settings:

* single mass: :math:`\hat k_1 = \hat k_0 + \sigma((s u - \hat k_0) dt / m - s\,\Delta v)`;
* coupled (arm): :math:`\hat k_{1,i} = \hat k_{0,i} + \sigma(s_i (a_{0,i} - \sum_j
  (M^{-1})_{ij} s_j \hat k_{0,j}) dt - s_i \Delta v_i)`, :math:`a_0 = M^{-1}(\tau - V - G)`
  at the step's first state;

then the raise-only floor on stuck steps and the projection on [0, khat_max], in the scalar
law's order of operations (the result equals the scalar estimator's to rounding).  The
``difference`` velocity estimate is not batched (:func:`batch_key` returns None).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.dynamics import make_dynamics, MassDynamics
from adaptive_friction_ros.core.shaping_batch import chord
import numpy as np

__all__ = ['LyapunovBatch', 'batch_key', 'PER_SETTING', 'BatchError']

#: What the settings of one batch may differ in; every other law parameter is shared.
PER_SETTING = ('shape', 'k', 'mu', 'khat_initial', 'khat_max')
#: The law's shared parameters (the rest of the section does not change the update).
SHARED = ('joints', 'model', 'mass', 'link_masses', 'link_lengths', 'gravity', 'coupled',
          'sign_mode', 'stuck_learning', 'v_eps')


class BatchError(ValueError):
    """Settings that cannot run as one batch; the message is one line."""


def _frozen(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def batch_key(params: Mapping[str, Any]) -> tuple | None:
    """Return what a setting must share with the others of its batch, or None (no batch)."""
    if params['law'] != 'lyapunov' or params['velocity_estimate'] == 'difference':
        return None
    return tuple((name, _frozen(params[name])) for name in SHARED)


class LyapunovBatch:
    """S settings of the Lyapunov law (validated estimator sections) sharing :data:`SHARED`."""

    def __init__(self, sections: Sequence[Mapping[str, Any]]) -> None:
        if not sections:
            raise BatchError('no settings to run')
        keys = {batch_key(p) for p in sections}
        if None in keys or len(keys) != 1:
            raise BatchError('settings differ in more than ' + ', '.join(PER_SETTING)
                             + ' (or use a law that is not batched)')
        first = sections[0]
        self.n = len(first['joints'])
        self.sections = list(sections)
        self.dynamics = make_dynamics(first, self.n)
        self.scalar = isinstance(self.dynamics, MassDynamics)
        self.coupled = bool(first['coupled'])
        self.intent = first['sign_mode'] == 'intent'
        self.raise_only = first['stuck_learning'] == 'raise_only'
        self.hold_at_rest = first['stuck_learning'] == 'hold'
        self.v_eps = np.asarray(first['v_eps'], dtype=float)
        self.khat_max = np.array([[float(k) for k in p['khat_max']] for p in sections])
        initial = np.array([[float(k) for k in p['khat_initial']] for p in sections])
        self.initial = np.minimum(np.maximum(initial, 0.0), self.khat_max)

    def _coupling(self, x0: np.ndarray, v0: np.ndarray,
                  u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return M^-1 (steps, n, n) and a0 = M^-1 (u - V - G) (steps, n) at each step's start."""
        steps, n = u.shape
        minv = np.zeros((steps, n, n))
        a0 = np.zeros((steps, n))
        eye = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        for r in range(steps):
            m = self.dynamics.inverse_inertia(x0[r]) if self.coupled else eye
            bias = self.dynamics.bias(x0[r], v0[r])
            drive = [u[r, i] - bias[i] for i in range(n)]
            minv[r] = m
            a0[r] = [sum(m[i][j] * drive[j] for j in range(n)) for i in range(n)]
        return minv, a0

    def run(self, dt: np.ndarray, x: np.ndarray, v: np.ndarray, u: np.ndarray,
            restart: np.ndarray | None = None) -> np.ndarray:
        """
        Return khat (settings, states, joints) over recorded states.

        ``dt`` (states,) is the time from the previous state (s), ``x``, ``v``, ``u``
        (states, joints) the positions, velocities and applied efforts; row k updates from
        row k - 1 unless ``dt[k] <= 0`` or ``restart[k]`` (as the estimator's update after
        ``restart()``); row 0 is the initial estimate.
        """
        dt = np.asarray(dt, dtype=float)
        x, v, u = (np.asarray(a, dtype=float) for a in (x, v, u))
        rows = dt.shape[0]
        out = np.empty((len(self.sections), rows, self.n))
        khat = self.initial.copy()
        out[:, 0] = khat
        if rows < 2:
            return out
        # signs.dead_zone over the states at once (|v_i| < v_eps_i is rest)
        w = np.where(np.abs(v) < self.v_eps, 0.0, v) if self.v_eps.any() else v
        w0, w1, h = w[:-1], w[1:], dt[1:, None]
        dv = v[1:] - v[:-1]
        uu = u[1:]
        if self.scalar:
            push, inertia = uu, np.full_like(uu, self.dynamics.mass)
            minv = a0 = None
        else:
            minv, a0 = self._coupling(x[:-1], v[:-1], uu)
            push, inertia = a0, 1.0 / np.diagonal(minv, axis1=1, axis2=2)
        stops = (w0 != 0.0) & ((w1 == 0.0) | ((w0 > 0.0) != (w1 > 0.0)))
        moving = w1 != 0.0
        rest_sign = np.sign(push) if self.intent else np.zeros_like(push)
        s = np.where(moving, np.sign(w1), rest_sign)
        own_hold = stops | (s == 0.0) | (~moving & self.hold_at_rest)
        s = np.where(own_hold, 0.0, s)
        hold = own_hold
        if minv is not None:      # coupled to a joint that stops or reverses: hold too
            hold = own_hold | np.einsum('rij,rj->ri', (minv != 0.0).astype(float),
                                        stops.astype(float)).astype(bool)
        stuck = (w0 == 0.0) & (w1 == 0.0)
        change = np.where(moving, s * dv, 0.0)
        with np.errstate(all='ignore'):
            cap = inertia / h
        with np.errstate(all='ignore'):     # the chords' branches not taken
            sigma = self._sigma(np.abs(w0), np.abs(w1), cap)
        active = (dt[1:] > 0.0) & ~hold.all(axis=1)
        if restart is not None:
            active &= ~np.asarray(restart, dtype=bool)[1:]
        m = self.dynamics.mass if self.scalar else None
        for r in range(rows - 1):
            if active[r]:
                k0 = khat
                if m is not None:
                    k1 = k0 + sigma[:, r] * ((s[r] * uu[r] - k0) * h[r] / m - change[r])
                else:
                    fhat = s[r] * k0
                    acc = minv[r, :, 0] * fhat[:, :1]
                    for j in range(1, self.n):
                        acc = acc + minv[r, :, j] * fhat[:, j:j + 1]
                    k1 = k0 + sigma[:, r] * (s[r] * (a0[r] - acc) * h[r] - change[r])
                if self.raise_only:
                    k1 = np.where(stuck[r] & (k1 < k0), k0, k1)
                k1 = np.where(k1 < 0.0, 0.0, np.where(k1 > self.khat_max, self.khat_max, k1))
                khat = np.where(hold[r], k0, k1)
            out[:, r + 1] = khat
        return out

    def _sigma(self, s0: np.ndarray, s1: np.ndarray, cap: np.ndarray) -> np.ndarray:
        """Return the capped chord slope per setting, step and joint."""
        sigma = np.empty((len(self.sections),) + s0.shape)
        for i, p in enumerate(self.sections):
            for j in range(self.n):
                sigma[i, :, j] = chord(p['shape'][j], p['k'][j], p['mu'][j], s0[:, j], s1[:, j])
        return np.where(sigma <= cap, sigma, cap)
