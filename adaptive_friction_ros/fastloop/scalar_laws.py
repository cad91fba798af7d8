r"""
One-joint forms of the reference, the controllers and the simple estimators, in plain floats.

Each ``*_step`` factory takes a core object and returns a function of floats that performs
the same floating-point operations, in the same order, as the object's own method does for
a single joint, so the results are the object's to the bit:

* :func:`reference_step` -- ``Reference.sample``: ``ref(t) -> (xd, xd', xd'')``;
* :func:`controller_step` -- ``Controller.compute`` of the feedback-linearization law
  :math:`u = \hat k s - g_1 (x - x_d) - g_2 v` or the sliding-surface law
  :math:`u = \hat k s + m(-\alpha E - \lambda e_v + \ddot x_d)`, with an exact sensor;
* :func:`estimator_step` -- ``Estimator.update`` of the scalar Lyapunov estimator (chord
  update :math:`\hat k_1 = \hat k_0 + \sigma[(s u - \hat k_0) dt / m - s \Delta v]`),
  the fixed estimate and the gradient law :math:`\hat k' = -\gamma s E`; the periodic law
  is in :mod:`.scalar_periodic`.

Every factory returns ``(step, store)``: ``store()`` writes the state the step carried in
floats back into the core object, so the object continues where the fast loop stopped.
``None`` means the object is not covered (another law, n > 1, a real sensor's settings).
"""

from __future__ import annotations

import math
from typing import Callable

from adaptive_friction_ros.core.control import Controller, FeedbackLinearization, \
    SlidingSurfaceLaw
from adaptive_friction_ros.core.estimator_base import Estimator, FixedEstimate
from adaptive_friction_ros.core.lyapunov import LyapunovEstimator
from adaptive_friction_ros.core.references import Reference
from adaptive_friction_ros.core.sliding_laws import GradientLaw

__all__ = ['reference_step', 'controller_step', 'estimator_step', 'plain', 'section4_terms']

Store = Callable[[], None]


def _nothing() -> None:
    """Store nothing (a stateless step)."""


def plain(obj: object, kinds: tuple[type, ...], *methods: str) -> bool:
    """
    Return True when ``obj`` is exactly one of ``kinds`` with its class's ``methods``.

    A subclass, or an instance whose method was replaced (a spy in a test), is not covered:
    the fast forms replicate the core classes' own methods only.
    """
    return type(obj) in kinds and not any(m in vars(obj) for m in methods)


def reference_step(ref: Reference) -> Callable[[float], tuple[float, float, float]] | None:
    """Return the one-joint ``Reference.sample`` as ``ref(t) -> (xd, vd, ad)``."""
    if not plain(ref, (Reference,), 'sample') or ref.n != 1:
        return None
    shape, a, p, c = ref.shape[0], ref.amplitude[0], ref.period[0], ref.offset[0]
    if shape == 'square':
        return lambda t: (c + (a if (t / p) % 1.0 < 0.5 else -a), 0.0, 0.0)
    if shape == 'sine':
        w = 2.0 * math.pi / p
        aw, naww = a * w, -a * w * w     # the products' leading factors, left to right
        sin, cos = math.sin, math.cos

        def sample(t: float) -> tuple[float, float, float]:
            wt = w * t
            sw = sin(wt)
            return c + a * sw, aw * cos(wt), naww * sw
        return sample
    return lambda t: (c, 0.0, 0.0)


def controller_step(ctrl: Controller) -> tuple[Callable[..., float], Store] | None:
    """Return ``(u(x, v, xd, vd, ad, khat), store)`` for a one-joint FL or sliding law."""
    if not plain(ctrl, (FeedbackLinearization, SlidingSurfaceLaw), 'compute', 'feedback') \
            or ctrl.n != 1 or not ctrl._exact_sensor:
        return None
    intent = ctrl.sign_mode == 'intent'
    compensate = ctrl.compensate
    lim = ctrl.effort_limit[0]
    last = [ctrl.direction[0], ctrl.saturated]
    fl = type(ctrl) is FeedbackLinearization
    if fl:
        ng1, g2 = -ctrl.g1[0], ctrl.g2[0]
    else:
        nalpha, lam, mass = -ctrl.alpha, ctrl.lam, ctrl.mass

    def compute(x: float, v: float, xd: float, vd: float, ad: float, khat: float) -> float:
        if fl:       # the feedback push (the intent at rest)
            u = ng1 * (x - xd) - g2 * v
        else:
            ev = v - vd
            u = mass * (nalpha * (ev + lam * (x - xd)) - lam * ev + ad)
        if v != 0.0:
            s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        elif intent:
            s = 1.0 if u > 0.0 else (-1.0 if u < 0.0 else 0.0)
        else:
            s = 0.0
        last[0] = s
        if compensate:
            u += khat * s
        if lim > 0.0 and abs(u) > lim:
            u = lim if u > 0.0 else -lim
            last[1] = True
        else:
            last[1] = False
        return u

    def store() -> None:
        ctrl.direction = [last[0]]
        ctrl.saturated = last[1]
    return compute, store


def estimator_step(est: Estimator) -> tuple[Callable[..., float], Store] | None:
    """Return ``(khat(t, dt, x, v, u, xd, vd, ad), store)`` for a covered one-joint law."""
    if not plain(est, (FixedEstimate, LyapunovEstimator, GradientLaw), 'update') \
            or est.n != 1:
        return None
    kind = type(est)
    if kind is FixedEstimate:
        khat = est.khat[0]
        return (lambda t, dt, x, v, u, xd, vd, ad: khat), _nothing
    if kind is LyapunovEstimator and est._scalar and not est._dead_zone \
            and not est._mean_effort:
        return _lyapunov(est)
    if kind is GradientLaw:
        return _gradient(est)
    return None


def _lyapunov(est: LyapunovEstimator) -> tuple[Callable[..., float], Store]:
    """LyapunovEstimator._update_scalar for one joint (no dead zone, exact velocity)."""
    m = est.dynamics.mass
    chord = est.shapes[0].chord_function()
    hi = est.khat_max[0]
    intent, hold, raise_only = est._intent, est.hold_at_rest, est.raise_only
    # the state in closure cells (no per-step tuple): khat, whether a previous sample
    # (px, pv, pu) is held, the last dt > 0
    khat = est.khat[0]
    have = est._x is not None
    px, pv, pu = (est._x[0], est._v[0], est._u[0]) if have else (0.0, 0.0, 0.0)
    last_dt = est._dt

    def update(t: float, dt: float, x: float, v: float, u: float, xd: float, vd: float,
               ad: float) -> float:
        nonlocal khat, have, px, pv, pu, last_dt
        first, w0 = not have, pv
        have, px, pv, pu = True, x, v, u
        if first or dt <= 0.0:
            return khat
        last_dt = dt
        if w0 != 0.0 and (v == 0.0 or (w0 > 0.0) != (v > 0.0)):
            return khat                      # stops or reverses inside the step: hold
        if v != 0.0:
            s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        else:
            s = (1.0 if u > 0.0 else (-1.0 if u < 0.0 else 0.0)) if intent else 0.0
            if s == 0.0 or hold:
                return khat
        if s == 0.0:
            return khat
        sigma = chord(abs(w0), abs(v))
        cap = m / dt
        if not sigma <= cap:
            sigma = cap
        k1 = khat + sigma * ((s * u - khat) * dt / m - (s * (v - w0) if v != 0.0 else 0.0))
        if raise_only and k1 < khat and w0 == 0.0 and v == 0.0:
            k1 = khat
        khat = 0.0 if k1 < 0.0 else (hi if k1 > hi else k1)
        return khat

    def store() -> None:
        est.khat = [khat]
        if have:
            est._x, est._v, est._u = [px], [pv], [pu]
        est._dt = last_dt
    return update, store


def section4_terms(est: Estimator) -> Callable[..., tuple[bool, float, float, float]]:
    """
    Return ``terms(x, v, u, xd, vd, ad) -> (held, E, push, s)`` of a section-4 law, one joint.

    The sliding surface E = e' + lambda e (0 while the actuator saturates: anti-windup),
    the controller's push m (-alpha E - lambda e' + xd'') and the direction s (sgn v; at
    rest the intent sign of the push), in the core laws' operations and order.
    """
    lim, lam, nalpha = est.effort_limit[0], est.lam, -est.alpha
    mass, intent = est.mass, est._intent

    def terms(x: float, v: float, u: float, xd: float, vd: float,
              ad: float) -> tuple[bool, float, float, float]:
        held = lim > 0.0 and abs(u) >= lim
        ev = v - vd
        error = 0.0 if held else ev + lam * (x - xd)
        push = mass * (nalpha * (ev + lam * (x - xd)) - lam * ev + ad) \
            if v == 0.0 or lim > 0.0 else 0.0
        if v != 0.0:
            s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        elif intent:
            s = 1.0 if push > 0.0 else (-1.0 if push < 0.0 else 0.0)
        else:
            s = 0.0
        return held, error, push, s
    return terms


def _gradient(est: GradientLaw) -> tuple[Callable[..., float], Store]:
    """GradientLaw.update for one joint: s and E as the controller's, anti-windup."""
    hi, gamma, lim = est.khat_max[0], est.gamma, est.effort_limit[0]
    terms = section4_terms(est)
    # state: khat, s, held, push of the last update
    st = [est.khat[0], est.direction[0], est.held[0], getattr(est, '_push', [0.0])[0]]

    def update(t: float, dt: float, x: float, v: float, u: float, xd: float, vd: float,
               ad: float) -> float:
        held, error, push, s = terms(x, v, u, xd, vd, ad)
        khat = st[0]
        if dt > 0.0:
            k = khat - gamma * s * error * dt
            k = 0.0 if k < 0.0 else (hi if k > hi else k)
            if lim > 0.0 and abs(k * s + push) > lim:
                held = True
            else:
                khat = k
        st[0], st[1], st[2], st[3] = khat, s, held, push
        return khat

    def store() -> None:
        est.khat, est.direction, est.held, est._push = [st[0]], [st[1]], [st[2]], [st[3]]
    return update, store
