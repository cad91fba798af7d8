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
command), the ``velocity`` mode the paper's literal ``sgn(0) = 0``.  The sliding-surface push
is :func:`adaptive_friction_ros.core.sliding.sliding_push`, which the section-4 estimators use
for their own ``s``.  Efforts in N (N m); the command is clipped to ``effort_limit`` when that
is > 0.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.dynamics import make_dynamics
from adaptive_friction_ros.core.signs import saturate, sgn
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
        self.direction = [compensation_sign(v[i], push[i], intent) for i in range(self.n)]
        if self.compensate:
            for i in range(self.n):
                u[i] += khat[i] * self.direction[i]
        self.saturated = saturate(u, self.effort_limit)
        return u

    @property
    def label(self) -> str:
        """Short human-readable description, for figure titles and logs."""
        return self.law + ('' if self.compensate else ' (no compensation)')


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
