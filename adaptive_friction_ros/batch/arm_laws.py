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
from adaptive_friction_ros.core.batch_scalars import ONE, scalar, ZERO
from adaptive_friction_ros.core.shaping_batch import Chords
import numpy as np

__all__ = ['BatchComputedTorque', 'BatchCoupledLyapunov', 'joint_major']


def joint_major(a: np.ndarray) -> np.ndarray:
    """Return ``a`` (runs, n) with each joint's column contiguous: the plant's layout."""
    return np.asfortranarray(np.asarray(a, dtype=float))


class BatchCoupledLyapunov:
    """
    The coupled (or per-joint) Lyapunov estimator of the arm over runs.

    Every (runs, 2) array is joint-major (:func:`joint_major`), as the plant's states are:
    numpy takes two arrays of one layout in a third of the time of mixed layouts.
    """

    def __init__(self, *, arm: ArmConstants, shapes: Sequence[str], k: np.ndarray,
                 mu: np.ndarray, khat_initial: np.ndarray, khat_max: np.ndarray,
                 coupled: bool = True, intent: bool = True,
                 stuck_learning: str = 'raise_only') -> None:
        self.arm = arm
        self.shapes = list(shapes)
        self.k, self.mu = joint_major(k), joint_major(mu)
        self._chords = Chords(self.shapes, self.k, self.mu)
        self.khat_max = joint_major(khat_max)
        self._initial = joint_major(khat_initial)
        self.coupled = bool(coupled)
        self.intent = bool(intent)
        self.raise_only = stuck_learning == 'raise_only'
        self.hold_at_rest = stuck_learning == 'hold'
        self.reset()

    def reset(self) -> None:
        """Return to the initial estimate and forget the previous sample."""
        self.khat = np.minimum(np.maximum(self._initial, 0.0), self.khat_max)
        self.restart()

    def restart(self) -> None:
        """Forget the previous sample (not the estimate)."""
        self._x = self._v = None
        self._s = self._speed = self._rest = None      # its signs, speeds, joints at rest

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref=None) -> np.ndarray:
        """Process the states at step k (runs, 2) and return khat_k (runs, 2), N."""
        x0, v0 = self._x, self._v
        x1, v1 = np.array(x, order='F'), np.array(v, order='F')
        self._x, self._v = x1, v1
        s1, speed1 = np.sign(v1), np.abs(v1)
        moving = s1 != ZERO
        rest = ~moving
        s0, speed0, rest0 = self._s, self._speed, self._rest
        self._s, self._speed, self._rest = s1, speed1, rest
        if x0 is None or dt <= 0.0:
            return self.khat
        step = scalar(dt)
        m11, m12, m22, b1, b2 = arm_terms(self.arm, x0[:, 0], x0[:, 1], v0[:, 0], v0[:, 1])
        if self.coupled:
            det = m11 * m22 - m12 * m12
            i00, i01, i11 = m22 / det, -m12 / det, m11 / det        # M^-1
        else:
            i00 = i11 = np.ones_like(m11)
            i01 = np.zeros_like(m11)
        drive0, drive1 = u[:, 0] - b1, u[:, 1] - b2
        a0 = np.empty_like(v1)                      # M^-1 (tau - V - G) at the step's start
        np.add(i00 * drive0, i01 * drive1, a0[:, 0])
        np.add(i01 * drive0, i11 * drive1, a0[:, 1])
        inverse_diag = np.empty_like(v1)
        inverse_diag[:, 0], inverse_diag[:, 1] = i00, i11
        broken = (s0 != s1) & ~rest0               # stops or reverses within the step
        if self.intent:               # at rest: the sign of a0
            s = np.sign(a0)
            np.copyto(s, s1, where=moving)
        else:
            s = s1.copy()
        held = broken | (s == ZERO)
        if self.hold_at_rest:
            held |= rest
        sigma = np.fmin(self._chords(speed0, speed1), (ONE / inverse_diag) / step)
        np.copyto(s, ZERO, where=held)
        k0 = self.khat
        fhat = s * k0
        predicted = np.empty_like(v1)               # a0 - M^-1 S khat
        np.subtract(a0[:, 0], i00 * fhat[:, 0] + i01 * fhat[:, 1], predicted[:, 0])
        np.subtract(a0[:, 1], i01 * fhat[:, 0] + i11 * fhat[:, 1], predicted[:, 1])
        speed = s * (v1 - v0)
        np.copyto(speed, ZERO, where=rest)
        k1 = k0 + sigma * (s * predicted * step - speed)
        if self.raise_only:         # a step stuck from end to end may not lower khat
            np.copyto(k1, k0, where=(k1 < k0) & rest0 & rest)
        k1 = np.minimum(np.maximum(k1, ZERO), self.khat_max)
        if np.count_nonzero(broken):   # held too: coupled through M^-1 to such a joint
            held |= broken & (inverse_diag != 0.0)
            held |= broken[:, ::-1] & (i01 != 0.0)[:, None]
        np.copyto(k1, k0, where=held)
        self.khat = k1
        return k1


class BatchComputedTorque:
    """Computed torque (eq. 36) over runs: ``kp``, ``kv`` (runs, 2), ``effort_limit``."""

    def __init__(self, *, arm: ArmConstants, kp: np.ndarray, kv: np.ndarray,
                 effort_limit: np.ndarray, intent: bool = True,
                 compensate: bool = True) -> None:
        self.arm = arm
        self.kp, self.kv = joint_major(kp), joint_major(kv)
        self.limit = joint_major(effort_limit)
        self._has_limit = self.limit > 0.0
        self._any_limit = bool(self._has_limit.any())
        self.intent = bool(intent)
        self.compensate = bool(compensate)

    def compute(self, x: np.ndarray, v: np.ndarray,
                ref: tuple[np.ndarray, np.ndarray, np.ndarray],
                khat: np.ndarray) -> np.ndarray:
        """Return the torque command (runs, 2) for states, reference samples, estimates."""
        pos, vel, acc = ref
        tau1 = acc + self.kv * (vel - v) + self.kp * (pos - x)
        m11, m12, m22, b1, b2 = arm_terms(self.arm, x[:, 0], x[:, 1], v[:, 0], v[:, 1])
        t0, t1 = tau1[:, 0], tau1[:, 1]
        u = np.empty_like(tau1)
        np.add(m11 * t0 + m12 * t1, b1, u[:, 0])
        np.add(m12 * t0 + m22 * t1, b2, u[:, 1])
        if self.compensate:
            push = np.sign(tau1) if self.intent else 0.0
            s = np.sign(v)
            np.copyto(s, push, where=s == ZERO)
            u = u + khat * s
        if self._any_limit:
            over = self._has_limit & (np.abs(u) > self.limit)
            if np.count_nonzero(over):
                u[over] = np.copysign(self.limit[over], u[over])
        return u
