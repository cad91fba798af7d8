r"""
Two-joint forms of the coupled Lyapunov estimator and the computed-torque law, in floats.

For the two-link arm (:class:`~adaptive_friction_ros.core.dynamics.ArmDynamics`) the
general n-joint code builds nested lists for :math:`M`, :math:`M^{-1}` and sums over them;
these functions compute the same numbers from one ``ArmDynamics.terms`` call with the same
floating-point operations in the same order (``sum`` starts at 0, so ``0.0 + p + q``), so
the results are the core objects' to the bit:

* :func:`arm_estimator` -- ``LyapunovEstimator.update`` (coupled or per-joint, no dead zone,
  exact velocity): :math:`\hat k_{1,i} = \hat k_{0,i} + \sigma_i [s_i (a_0 -
  M^{-1} S \hat k)_i dt - s_i \Delta v_i]` with :math:`a_0 = M^{-1}(u - V - G)` at the
  previous state;
* :func:`arm_controller` -- ``ComputedTorque.compute`` with an exact sensor:
  :math:`\tau = M(\ddot\theta_d + K_v \dot E + K_p E) + V + G + \hat k \odot s`.

Each returns ``(call, store)`` with ``call`` taking the core method's keywords and
returning a new list, and ``store()`` writing the carried state back; None when the object
is not covered.
"""

from __future__ import annotations

from typing import Callable, Sequence

from adaptive_friction_ros.core.control import ComputedTorque, Controller
from adaptive_friction_ros.core.dynamics import ArmDynamics
from adaptive_friction_ros.core.estimator_base import Estimator
from adaptive_friction_ros.core.lyapunov import LyapunovEstimator
from adaptive_friction_ros.fastloop.scalar_laws import plain

__all__ = ['arm_estimator', 'arm_controller']


def _sgn(x: float) -> float:
    """Return the sign of x (0 for 0 and NaN), as core.signs.sgn."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def arm_controller(ctrl: Controller) -> tuple[Callable[..., list[float]],
                                              Callable[[], None]] | None:
    """Return ``(compute, store)`` for a computed-torque law on the arm (exact sensor)."""
    if not plain(ctrl, (ComputedTorque,), 'compute', 'feedback') \
            or not isinstance(ctrl.dynamics, ArmDynamics) or not ctrl._exact_sensor:
        return None
    terms = ctrl.dynamics.terms
    kp0, kp1 = ctrl.kp
    kv0, kv1 = ctrl.kv
    lim0, lim1 = ctrl.effort_limit
    intent, compensate = ctrl.sign_mode == 'intent', ctrl.compensate
    last = [list(ctrl.direction), ctrl.saturated]

    def compute(*, x: Sequence[float], v: Sequence[float], ref: tuple,
                khat: Sequence[float]) -> list[float]:
        pos, vel, acc = ref
        x0, x1 = x[0], x[1]
        v0, v1 = v[0], v[1]
        t0 = acc[0] + kv0 * (vel[0] - v0) + kp0 * (pos[0] - x0)
        t1 = acc[1] + kv1 * (vel[1] - v1) + kp1 * (pos[1] - x1)
        m11, m12, m22, b1, b2 = terms(x, v)
        u0 = 0.0 + m11 * t0 + m12 * t1 + b1
        u1 = 0.0 + m12 * t0 + m22 * t1 + b2
        s0 = _sgn(v0) if v0 != 0.0 else (_sgn(t0) if intent else 0.0)
        s1 = _sgn(v1) if v1 != 0.0 else (_sgn(t1) if intent else 0.0)
        last[0] = [s0, s1]
        if compensate:
            u0 += khat[0] * s0
            u1 += khat[1] * s1
        clipped = False
        if lim0 > 0.0 and abs(u0) > lim0:
            u0, clipped = (lim0 if u0 > 0.0 else -lim0), True
        if lim1 > 0.0 and abs(u1) > lim1:
            u1, clipped = (lim1 if u1 > 0.0 else -lim1), True
        last[1] = clipped
        return [u0, u1]

    def store() -> None:
        ctrl.direction, ctrl.saturated = last[0], last[1]
    return compute, store


def arm_estimator(est: Estimator) -> tuple[Callable[..., list[float]],
                                           Callable[[], None]] | None:
    """Return ``(update, store)`` for a Lyapunov estimator on the arm (see above)."""
    if not plain(est, (LyapunovEstimator,), 'update') \
            or not isinstance(est.dynamics, ArmDynamics) or est._dead_zone or est._mean_effort:
        return None
    terms = est.dynamics.terms
    chord0, chord1 = est.shapes[0].chord_function(), est.shapes[1].chord_function()
    hi0, hi1 = est.khat_max
    coupled, intent, hold, raise_only = est.coupled, est._intent, est.hold_at_rest, \
        est.raise_only
    st = [list(est.khat), est._x, est._v, est._u, est._dt]

    def step_terms(dt: float, w0: float, w1: float, push: float, inertia: float,
                   chord: Callable[[float, float], float]) -> tuple[float, float, bool]:
        """LyapunovEstimator._step_terms: (s, sigma, stops or reverses)."""
        if w0 != 0.0 and (w1 == 0.0 or (w0 > 0.0) != (w1 > 0.0)):
            return 0.0, 0.0, True
        if w1 != 0.0:
            s = _sgn(w1)
        else:
            s = _sgn(push) if intent else 0.0
            if s == 0.0 or hold:
                return 0.0, 0.0, False
        sigma = chord(abs(w0), abs(w1))
        cap = inertia / dt
        return s, (cap if not sigma <= cap else sigma), False

    def new_value(k0: float, s: float, sigma: float, predicted: float, dt: float, w0: float,
                  w1: float, dv: float, hi: float) -> float:
        k1 = k0 + sigma * (s * predicted * dt - (s * dv if w1 != 0.0 else 0.0))
        if raise_only and k1 < k0 and w0 == 0.0 and w1 == 0.0:
            k1 = k0
        return 0.0 if k1 < 0.0 else (hi if k1 > hi else k1)

    def update(*, t: float, dt: float, x: Sequence[float], v: Sequence[float],
               u: Sequence[float], ref: tuple | None) -> list[float]:
        khat, x0, v0 = st[0], st[1], st[2]
        st[1], st[2], st[3] = list(x), list(v), list(u)
        if x0 is None or dt <= 0.0:
            return list(khat)
        st[4] = dt
        a, b, d, b1, b2 = terms(x0, v0)
        if coupled:
            det = a * d - b * b
            n00, n01, n11 = d / det, -b / det, a / det
        else:
            n00, n01, n11 = 1.0, 0.0, 1.0
        d0, d1 = u[0] - b1, u[1] - b2
        a00 = 0.0 + n00 * d0 + n01 * d1
        a01 = 0.0 + n01 * d0 + n11 * d1
        p0, q0 = v0[0], v[0]
        p1, q1 = v0[1], v[1]
        s0, sig0, br0 = step_terms(dt, p0, q0, a00, 1.0 / n00, chord0)
        s1, sig1, br1 = step_terms(dt, p1, q1, a01, 1.0 / n11, chord1)
        fh0, fh1 = s0 * khat[0], s1 * khat[1]
        k0, k1 = khat
        # hold a joint also when a joint it is coupled to stops or reverses in the step
        if s0 != 0.0 and not (br0 and n00 != 0.0 or br1 and n01 != 0.0):
            k0 = new_value(khat[0], s0, sig0, a00 - (0.0 + n00 * fh0 + n01 * fh1), dt, p0,
                           q0, q0 - p0, hi0)
        if s1 != 0.0 and not (br0 and n01 != 0.0 or br1 and n11 != 0.0):
            k1 = new_value(khat[1], s1, sig1, a01 - (0.0 + n01 * fh0 + n11 * fh1), dt, p1,
                           q1, q1 - p1, hi1)
        st[0] = [k0, k1]
        return [k0, k1]

    def store() -> None:
        est.khat, est._x, est._v, est._u, est._dt = st[0], st[1], st[2], st[3], st[4]
    return update, store
