r"""
Control laws with friction feed-forward (EQUATIONS.md sections 1, 3, 4).

* :class:`FeedbackLinearization` (eq. 5, signs corrected):
  :math:`u = \hat k s - g_1 (x - x_d) - g_2 v`.
* :class:`SlidingSurfaceLaw` (eq. 21): :math:`u = \hat k s + m(-\alpha E - \lambda e_v +
  \ddot x_d)` with :math:`E = e_v + \lambda e_x`, so :math:`E' = -\alpha E - (k_c - \hat k) s/m`.
* :class:`ComputedTorque` (eq. 36, two-link arm): :math:`\tau = M(\ddot\theta_d + K_v \dot E
  + K_p E) + V + G + \hat k \odot s` with :math:`E = \theta_d - \theta`.

``s`` is the compensation direction (:func:`compensation_sign`): ``sgn(v)`` while moving; at
rest the ``intent`` mode uses the sign of the feedback push (the friction-free part of the
command), the ``velocity`` mode the paper's literal ``sgn(0) = 0``.  For real sensors
(``direction``, ``v_eps``): ``measured`` counts |v| < v_eps as rest; ``reference`` takes
``sgn(xd')`` (the intent sign where xd' = 0); ``smooth`` takes ``tanh(v / v_eps)``, as
static compensators do (the intent sign at v = 0).  At rest the intent is the push of the
state with v = 0 (a noisy v would flip it), and with ``rest_push_min`` > 0 a push weaker
than that keeps the last direction (hysteresis: no hunting around a target).

The sliding-surface push is :func:`adaptive_friction_ros.core.sliding.sliding_push`, which
the section-4 estimators use for their own ``s``.  Efforts in N (N m); the command is
clipped to ``effort_limit`` when that is > 0.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.dynamics import make_dynamics
from adaptive_friction_ros.core.signs import dead_zone, saturate, sgn
from adaptive_friction_ros.core.sliding import sliding_push

__all__ = ['Controller', 'FeedbackLinearization', 'SlidingSurfaceLaw', 'ComputedTorque',
           'compensation_sign', 'make_controller']

Ref = tuple[Sequence[float], Sequence[float], Sequence[float]]


def compensation_sign(v: float, push: float, intent: bool) -> float:
    """
    Return the friction compensation direction s of one joint: 1.0, -1.0 or 0.0.

    ``sgn(v)`` while moving; at rest ``sgn(push)`` (the intent sign) when ``intent``, else 0
    (the paper's literal ``sgn(0) = 0``).  Estimators that must use the controller's ``s``
    call this with the same push.
    """
    if v != 0.0:
        return sgn(v)
    return sgn(push) if intent else 0.0


class Controller:
    """Base class: feedback push + ``khat s`` feed-forward, then the effort limit."""

    law = 'controller'

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.n = len(params['joints'])
        self.compensate = bool(params['compensate'])
        self.saturated = False
        #: the compensation direction s of every joint at the last ``compute``
        self.direction = [0.0] * self.n
        self.retune(params)

    def retune(self, params: Mapping[str, Any]) -> None:
        """Take new (validated) gains; takes effect on the next ``compute``."""
        self.sign_mode = params['sign_mode']
        self.v_eps = [float(e) for e in params['v_eps']]
        self.direction_source = params['direction']
        self.rest_push_min = float(params['rest_push_min'])
        self._exact_sensor = (self.direction_source == 'measured' and not any(self.v_eps)
                              and self.rest_push_min == 0.0)
        self.effort_limit = [float(e) for e in params['effort_limit']]
        self.dynamics = make_dynamics(params, self.n)

    def feedback(self, x: Sequence[float], v: Sequence[float],
                 ref: Ref) -> tuple[list[float], list[float]]:
        """Return (the command without friction feed-forward, the intent push per joint)."""
        raise NotImplementedError

    def compute(self, *, x: Sequence[float], v: Sequence[float], ref: Ref,
                khat: Sequence[float]) -> list[float]:
        """Return the effort command for state (x, v), reference sample and estimate."""
        u, push = self.feedback(x, v, ref)
        intent = self.sign_mode == 'intent'
        if self._exact_sensor:
            self.direction = [compensation_sign(v[i], push[i], intent) for i in range(self.n)]
        else:
            # at rest (inside the dead zone) the intent is the push of the state at rest:
            # the feedback of a noisy v would flip it with the noise
            w = dead_zone(v, self.v_eps)
            rest_push = self.feedback(x, w, ref)[1] if w != list(v) else push
            last = self.direction
            self.direction = [self._sensed_direction(v[i], w[i], rest_push[i], ref[1][i],
                                                     self.v_eps[i], intent, last[i])
                              for i in range(self.n)]
        if self.compensate:
            for i in range(self.n):
                u[i] += khat[i] * self.direction[i]
        self.saturated = saturate(u, self.effort_limit)
        return u

    def _sensed_direction(self, v: float, w: float, push: float, vd: float, eps: float,
                          intent: bool, last: float) -> float:
        """
        Return s of one joint from a real sensor (see the module docstring).

        ``w`` is v, or 0 inside the dead zone; ``push`` the rest push where w = 0; ``last``
        the joint's s at the previous compute.
        """
        source = self.direction_source
        if source == 'reference' and vd != 0.0:
            return sgn(vd)
        if source == 'smooth' and v != 0.0:
            return math.tanh(v / eps)
        if w != 0.0:
            return sgn(w)
        if abs(push) < self.rest_push_min and last != 0.0:
            return last       # hysteresis: too weak a push to mean a new direction
        return compensation_sign(0.0, push, intent)

    @property
    def label(self) -> str:
        """Short human-readable description, for figure titles and logs."""
        text = self.law + ('' if self.compensate else ' (no compensation)')
        if not self._exact_sensor:
            text += f' (s: {self.direction_source}, v_eps ' + '/'.join(
                f'{e:g}' for e in self.v_eps) + ')'
        return text


class FeedbackLinearization(Controller):
    """Eq. 5 with corrected signs: u = khat s - g1 (x - xd) - g2 v (g1 = 200, g2 = 20)."""

    law = 'feedback_linearization'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.g1 = [float(g) for g in params['g1']]
        self.g2 = [float(g) for g in params['g2']]

    def feedback(self, x, v, ref):  # noqa: D102
        pos = ref[0]
        u = [-self.g1[i] * (x[i] - pos[i]) - self.g2[i] * v[i] for i in range(self.n)]
        return u, list(u)


class SlidingSurfaceLaw(Controller):
    """Eq. 21: u = khat s + m (-alpha E - lambda e_v + xd'') (alpha = lambda = 10)."""

    law = 'sliding_surface'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.alpha = float(params['alpha'])
        self.lam = float(params['lambda'])
        self.mass = float(params['mass'])

    def feedback(self, x, v, ref):  # noqa: D102
        pos, vel, acc = ref
        u = [sliding_push(x[i], v[i], pos[i], vel[i], acc[i], alpha=self.alpha, lam=self.lam,
                          mass=self.mass) for i in range(self.n)]
        return u, list(u)


class ComputedTorque(Controller):
    """Eq. 36: tau = M (th_d'' + Kv E' + Kp E) + V + G + khat s, E = th_d - th."""

    law = 'computed_torque'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.kp = [float(g) for g in params['kp']]
        self.kv = [float(g) for g in params['kv']]

    def feedback(self, x, v, ref):  # noqa: D102
        pos, vel, acc = ref
        n = self.n
        tau1 = [acc[i] + self.kv[i] * (vel[i] - v[i]) + self.kp[i] * (pos[i] - x[i])
                for i in range(n)]
        inertia = self.dynamics.inertia(x)
        bias = self.dynamics.bias(x, v)
        u = [sum(inertia[i][j] * tau1[j] for j in range(n)) + bias[i] for i in range(n)]
        return u, tau1


LAWS: dict[str, type[Controller]] = {
    cls.law: cls for cls in (FeedbackLinearization, SlidingSurfaceLaw, ComputedTorque)
}


def make_controller(params: Mapping[str, Any]) -> Controller:
    """Build the control law named by ``params['law']`` from a validated section."""
    return LAWS[params['law']](params)
