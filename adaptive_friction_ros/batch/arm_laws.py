r"""
The two-link arm's laws over runs: the coupled Lyapunov estimator and computed torque.

* :class:`BatchCoupledLyapunov` is :class:`~adaptive_friction_ros.core.lyapunov.
  LyapunovEstimator`'s coupled form (``model: two_link``; exact velocity, no dead zone):
  :math:`\hat k_{1,i} = \hat k_{0,i} + \sigma_i[s_i(a_0 - M^{-1} S \hat k)_i\,dt - s_i(v_1 -
  v_0)_i]` with :math:`a_0 = M^{-1}(\tau - V - G)` at the step's start, held for a joint
  that stops or reverses and for every joint coupled to it through :math:`M^{-1}`
  (``coupled: false`` takes :math:`M^{-1} = I`); the chord :math:`\sigma_i` capped at
  :math:`1/((M^{-1})_{ii} dt)`.
* :class:`BatchComputedTorque` is eq. 36: :math:`\tau = M(\ddot\theta_d + K_v \dot E + K_p
  E) + V + G + \hat k \odot s`, :math:`E = \theta_d - \theta`, s from the push
  :math:`\ddot\theta_d + K_v \dot E + K_p E` at rest.

The 2x2 inverse of M is taken in closed form over runs.  Arrays (runs, 2); every float
operation is the scalar law's, in its order.
"""

from __future__ import annotations

from typing import Sequence

from adaptive_friction_ros.core.batch_dynamics import arm_terms, ArmConstants
from adaptive_friction_ros.core.shaping_batch import chord
import numpy as np

__all__ = ['BatchComputedTorque', 'BatchCoupledLyapunov']


class BatchCoupledLyapunov:
    """The coupled (or per-joint) Lyapunov estimator of the arm over runs."""

    def __init__(self, *, arm: ArmConstants, shapes: Sequence[str], k: np.ndarray,
                 mu: np.ndarray, khat_initial: np.ndarray, khat_max: np.ndarray,
                 coupled: bool = True, intent: bool = True,
                 stuck_learning: str = 'raise_only') -> None:
        self.arm = arm
        self.shapes = list(shapes)
        self.k, self.mu = np.asarray(k, dtype=float), np.asarray(mu, dtype=float)
        self.khat_max = np.asarray(khat_max, dtype=float)
        self._initial = np.asarray(khat_initial, dtype=float)
        self.coupled = bool(coupled)
        self.intent = bool(intent)
        self.raise_only = stuck_learning == 'raise_only'
        self.hold_at_rest = stuck_learning == 'hold'
        self.reset()

    def reset(self) -> None:
        """Return to the initial estimate and forget the previous sample."""
        self.khat = np.minimum(np.maximum(self._initial, 0.0), self.khat_max)
        self._x = self._v = None

    def restart(self) -> None:
        """Forget the previous sample (not the estimate)."""
        self._x = self._v = None

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref=None) -> np.ndarray:
        """Process the states at step k (runs, 2) and return khat_k (runs, 2), N."""
        x0, v0 = self._x, self._v
        self._x, self._v = np.array(x, dtype=float), np.array(v, dtype=float)
        if x0 is None or dt <= 0.0:
            return self.khat
        v1 = self._v
        a, b, d, b1, b2 = arm_terms(self.arm, x0[:, 0], x0[:, 1], v0[:, 0], v0[:, 1])
        if self.coupled:
            det = a * d - b * b
            minv = [[d / det, -b / det], [-b / det, a / det]]
        else:
            one, zero = np.ones_like(a), np.zeros_like(a)
            minv = [[one, zero], [zero, one]]
        drive = (u[:, 0] - b1, u[:, 1] - b2)
        a0 = [minv[i][0] * drive[0] + minv[i][1] * drive[1] for i in range(2)]
        s0, s1 = np.sign(v0), np.sign(v1)
        broken = (s0 != s1) & (s0 != 0.0)          # stops or reverses within the step
        moving = s1 != 0.0
        new = self.khat.copy()
        s_all, sigma_all, hold = [], [], []
        for i in range(2):
            push = np.sign(a0[i]) if self.intent else np.zeros_like(a0[i])
            s = np.where(moving[:, i], s1[:, i], push)
            held = broken[:, i] | (s == 0.0)
            if self.hold_at_rest:
                held |= ~moving[:, i]
            sigma = chord(self.shapes[i], self.k[:, i], self.mu[:, i], np.abs(v0[:, i]),
                          np.abs(v1[:, i]))
            sigma = np.fmin(sigma, (1.0 / minv[i][i]) / dt)
            s = np.where(held, 0.0, s)
            s_all.append(s)
            sigma_all.append(sigma)
            hold.append(held)
        fhat = [s_all[j] * self.khat[:, j] for j in range(2)]
        dv = v1 - v0
        for i in range(2):
            coupled_broken = np.zeros_like(hold[i])
            for j in range(2):
                coupled_broken |= broken[:, j] & (minv[i][j] != 0.0)
            s, k0 = s_all[i], self.khat[:, i]
            predicted = a0[i] - (minv[i][0] * fhat[0] + minv[i][1] * fhat[1])
            speed = np.where(moving[:, i], s * dv[:, i], 0.0)
            k1 = k0 + sigma_all[i] * (s * predicted * dt - speed)
            if self.raise_only:
                k1 = np.where((k1 < k0) & (s0[:, i] == 0.0) & ~moving[:, i], k0, k1)
            k1 = np.minimum(np.maximum(k1, 0.0), self.khat_max[:, i])
            new[:, i] = np.where(hold[i] | coupled_broken, k0, k1)
        self.khat = new
        return new


class BatchComputedTorque:
    """Computed torque (eq. 36) over runs: ``kp``, ``kv`` (runs, 2), ``effort_limit``."""

    def __init__(self, *, arm: ArmConstants, kp: np.ndarray, kv: np.ndarray,
                 effort_limit: np.ndarray, intent: bool = True,
                 compensate: bool = True) -> None:
        self.arm = arm
        self.kp, self.kv = np.asarray(kp, dtype=float), np.asarray(kv, dtype=float)
        self.limit = np.asarray(effort_limit, dtype=float)
        self._has_limit = self.limit > 0.0
        self.intent = bool(intent)
        self.compensate = bool(compensate)

    def compute(self, x: np.ndarray, v: np.ndarray,
                ref: tuple[np.ndarray, np.ndarray, np.ndarray],
                khat: np.ndarray) -> np.ndarray:
        """Return the torque command (runs, 2) for states, reference samples, estimates."""
        pos, vel, acc = ref
        tau1 = acc + self.kv * (vel - v) + self.kp * (pos - x)
        m11, m12, m22, b1, b2 = arm_terms(self.arm, x[:, 0], x[:, 1], v[:, 0], v[:, 1])
        u = np.stack((m11 * tau1[:, 0] + m12 * tau1[:, 1] + b1,
                      m12 * tau1[:, 0] + m22 * tau1[:, 1] + b2), axis=1)
        if self.compensate:
            push = np.sign(tau1) if self.intent else np.zeros_like(tau1)
            u = u + khat * np.where(v != 0.0, np.sign(v), push)
        over = self._has_limit & (np.abs(u) > self.limit)
        if np.count_nonzero(over):
            u[over] = np.copysign(self.limit[over], u[over])
        return u
