"""
The Lyapunov estimator family in its exact digital form (EQUATIONS.md sections 2 and 3).

The direction ``s`` of a step is ``sgn(v)`` while moving and, for a joint stuck over the
whole step, the direction the applied effort pushed (``sgn`` of the friction-free
acceleration ``M^-1 (u - V - G)``; for a single mass ``sgn(u)``); the ``velocity`` sign mode
is the paper's literal ``sgn(0) = 0`` (hold while stuck).  The estimate is kept in
``[0, khat_max]`` (projection).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.control import compensation_sign
from adaptive_friction_ros.core.dynamics import make_dynamics, MassDynamics
from adaptive_friction_ros.core.estimator_base import Estimator
from adaptive_friction_ros.core.shaping import make_shaping, Shaping
from adaptive_friction_ros.core.signs import dead_zone, sgn

__all__ = ['LyapunovEstimator']


def _stops_or_reverses(w0: float, w1: float) -> bool:
    """Return True when a joint moving at ``w0`` reverses or comes to rest by ``w1``."""
    return w0 != 0.0 and (w1 == 0.0 or (w0 > 0.0) != (w1 > 0.0))


class LyapunovEstimator(Estimator):
    r"""
    The Lyapunov estimator :math:`\hat k = z - g(|v|)` in its exact digital form.

    Continuous form (single mass): :math:`z' = g'(|v|)(u - \hat k s) s / m`, so that
    :math:`e' = -g'(|v|) e / m`.  Coupled multi-joint form (two-link arm):
    :math:`z' = D S (a_0 - M^{-1} S \hat k)` with :math:`a_0 = M^{-1}(\tau - V - G)`,
    :math:`S = \mathrm{diag}(s)`, :math:`D = \mathrm{diag}(g_i')`.

    Digital update over a step from speed :math:`|v_0|` to :math:`|v_1|` (the estimate is
    carried instead of z, which is equivalent and better conditioned):

    * same sign, or a breakaway from rest: the chord slope
      :math:`\sigma = (g(|v_1|) - g(|v_0|)) / (|v_1| - |v_0|)` replaces g', and
      :math:`\hat k_1 = \hat k_0 + \sigma[(s a_0 - (M^{-1} S \hat k)_i s) dt - (|v_1| - |v_0|)]`,
      which makes :math:`e_1 = (1 - \sigma dt / m) e_0` exact for the single mass;
    * stuck (at rest at both ends): the intent sign and :math:`\sigma = g'(0)` (the learning
      that frees a stuck mass); the estimate is held when that sign is 0;
    * a moving joint j that reverses or comes to rest inside the step: its estimate is held,
      and in the coupled form so is that of every joint i with :math:`(M^{-1})_{ij} \ne 0`
      (EQUATIONS.md section 3): joint i's prediction needs joint j's friction direction valid
      over the whole step, which is what :math:`e' = -D S M^{-1} S e` assumes.  On the arm
      (full :math:`M^{-1}`) that holds every joint; for a diagonal M it is the scalar rule.

    With ``stuck_learning = raise_only`` (the default) a stuck step may only raise the
    estimate: sticking proves kc >= |held effort| and nothing less, so a command that lags the
    state (realtime, hardware) cannot drag khat down while the mass waits for it.  In lockstep
    on the single-mass scenarios it changes nothing (the intent push keeps |u| above khat);
    ``both`` is the update of EQUATIONS.md section 2 in both directions.

    ``sigma dt / m`` is capped at 1 (dead-beat), which only matters for g' unbounded at 0.
    """

    law = 'lyapunov'

    def retune(self, params: Mapping[str, Any]) -> None:  # noqa: D102
        super().retune(params)
        self.shapes: list[Shaping] = [make_shaping(params['shape'][i], params['k'][i],
                                                   params['mu'][i]) for i in range(self.n)]
        self.dynamics = make_dynamics(params, self.n)
        self.coupled = bool(params['coupled'])
        self.raise_only = params['stuck_learning'] == 'raise_only'
        self.hold_at_rest = params['stuck_learning'] == 'hold'
        self.v_eps = [float(e) for e in params['v_eps']]
        self._dead_zone = any(self.v_eps)
        self._mean_effort = params['velocity_estimate'] == 'difference'
        self._scalar = isinstance(self.dynamics, MassDynamics)
        self._intent = self.sign_mode == 'intent'

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._x: list[float] | None = None
        self._v: list[float] | None = None
        self._u: list[float] | None = None
        self._dt: float | None = None

    def restart(self) -> None:  # noqa: D102
        self._x = self._v = self._u = self._dt = None

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        x0, v0, u0, dt0 = self._x, self._v, self._u, self._dt
        self._x, self._v, self._u = list(x), list(v), list(u)
        if x0 is None or dt <= 0.0:
            return list(self.khat)
        self._dt = dt
        # w: the velocities the step is classified by (inside the dead zone: at rest)
        w0, w1 = (self._at_rest(v0), self._at_rest(v)) if self._dead_zone else (v0, v)
        dv = [b - a for a, b in zip(v0, v)]
        moving_u, spans = u, None
        if self._mean_effort and u0 is not None:
            moving_u, spans = self._difference_terms(w0, w1, u0, u, dt0 or dt, dt)
        if self._scalar:
            self._update_scalar(dt, w0, w1, dv, u, moving_u, spans)
        else:
            self._update_coupled(dt, x0, v0, w0, w1, dv, u, moving_u, spans)
        return list(self.khat)

    @staticmethod
    def _difference_terms(w0: Sequence[float], w1: Sequence[float], u0: Sequence[float],
                          u1: Sequence[float], dt0: float,
                          dt1: float) -> tuple[list[float], list[float]]:
        """
        Return the effort and the fraction of dt a difference velocity's change answers to.

        The reported v_k is the mean velocity over the step before t_k, so for efforts held
        over steps dt0 (u0) and dt1 (u1), v_k - v_{k-1} = (a0 dt0 + a1 dt1) / 2: the
        dt-weighted mean effort over (dt0 + dt1) / 2 (equal steps: the plain mean over one);
        after a step at rest (a0 = 0) only u1 over half of dt1.
        """
        efforts, spans = [], []
        for a, b, e0, e1 in zip(w0, w1, u0, u1):
            if a == 0.0 and b != 0.0:           # broke away from rest
                efforts.append(e1)
                spans.append(0.5)
            elif dt0 == dt1:
                efforts.append(0.5 * (e0 + e1))
                spans.append(1.0)
            else:                               # realtime: steps of unequal length
                efforts.append((e0 * dt0 + e1 * dt1) / (dt0 + dt1))
                spans.append(0.5 * (dt0 + dt1) / dt1)
        return efforts, spans

    def _at_rest(self, v: Sequence[float]) -> list[float]:
        """Return ``v`` with every joint inside its dead zone ``|v| < v_eps`` set to 0."""
        return dead_zone(v, self.v_eps)

    @staticmethod
    def _speed_change(s: float, w1: float, dv: float) -> float:
        """
        Return the change of speed along s over the step: s (v1 - v0) while moving at the end.

        That is |v1| - |v0| when both have sign s (bit for bit), and it stays right when v0
        was inside the dead zone with either sign; 0 at rest at both ends, where the
        reported change is only noise.
        """
        return s * dv if w1 != 0.0 else 0.0

    def _step_terms(self, i: int, dt: float, w0: float, w1: float,
                    push: float, inertia: float) -> tuple[float, float]:
        """Return (s, sigma) of joint i for the step, s = 0 meaning hold."""
        if _stops_or_reverses(w0, w1):
            return 0.0, 0.0
        if w1 != 0.0:            # moving on, or a breakaway from rest
            s = sgn(w1)
        else:                    # at rest at both ends: the intent sign of the applied push
            s = compensation_sign(0.0, push, self._intent)
            if s == 0.0 or self.hold_at_rest:
                return 0.0, 0.0
        sigma = self.shapes[i].chord(abs(w0), abs(w1))
        cap = inertia / dt
        return s, (cap if not sigma <= cap else sigma)

    def _stuck_floor(self, k0: float, k1: float, w0: float, w1: float) -> float:
        """Return ``k1``, or ``k0`` when raise_only forbids a stuck step to lower khat."""
        if self.raise_only and k1 < k0 and w0 == 0.0 and w1 == 0.0:
            return k0
        return k1

    def _update_scalar(self, dt: float, w0: Sequence[float], w1: Sequence[float],
                       dv: Sequence[float], u: Sequence[float], moving_u: Sequence[float],
                       spans: Sequence[float] | None) -> None:
        m = self.dynamics.mass
        for i in range(self.n):
            s, sigma = self._step_terms(i, dt, w0[i], w1[i], u[i], m)
            if s == 0.0:
                continue
            k0 = self.khat[i]
            ui, h = (moving_u[i], dt * spans[i]) if spans and w1[i] != 0.0 else (u[i], dt)
            k1 = k0 + sigma * ((s * ui - k0) * h / m - self._speed_change(s, w1[i], dv[i]))
            self.khat[i] = self._project(i, self._stuck_floor(k0, k1, w0[i], w1[i]))

    def _update_coupled(self, dt: float, x0: Sequence[float], v0: Sequence[float],
                        w0: Sequence[float], w1: Sequence[float], dv: Sequence[float],
                        u: Sequence[float], moving_u: Sequence[float],
                        spans: Sequence[float] | None) -> None:
        n = self.n
        if self.coupled:
            minv = self.dynamics.inverse_inertia(x0)
        else:
            minv = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        bias = self.dynamics.bias(x0, v0)
        drive = [u[i] - bias[i] for i in range(n)]
        a0 = [sum(minv[i][j] * drive[j] for j in range(n)) for i in range(n)]
        terms = [self._step_terms(i, dt, w0[i], w1[i], a0[i], 1.0 / minv[i][i])
                 for i in range(n)]
        h = [dt] * n
        if spans:   # what a backward-difference velocity's change answers to (see above)
            mdrive = [moving_u[i] - bias[i] for i in range(n)]
            moving_a0 = [sum(minv[i][j] * mdrive[j] for j in range(n)) for i in range(n)]
            a0 = [moving_a0[i] if w1[i] != 0.0 else a0[i] for i in range(n)]
            h = [dt * spans[i] if w1[i] != 0.0 else dt for i in range(n)]
        broken = [j for j in range(n) if _stops_or_reverses(w0[j], w1[j])]
        fhat = [terms[j][0] * self.khat[j] for j in range(n)]
        new = list(self.khat)
        for i, (s, sigma) in enumerate(terms):
            # hold joint i also when a joint it is coupled to stops or reverses in the step:
            # the prediction below would use that joint's direction where it is not valid
            if s == 0.0 or any(minv[i][j] != 0.0 for j in broken):
                continue
            predicted = a0[i] - sum(minv[i][j] * fhat[j] for j in range(n))
            k1 = self.khat[i] + sigma * (s * predicted * h[i]
                                         - self._speed_change(s, w1[i], dv[i]))
            new[i] = self._project(i, self._stuck_floor(self.khat[i], k1, w0[i], w1[i]))
        self.khat = new

    @property
    def label(self) -> str:  # noqa: D102
        parts = [f'{g.name} k={g.k:g} mu={g.mu:g}' for g in self.shapes]
        form = '' if self._scalar else (' coupled' if self.coupled else ' per-joint')
        stuck = (', stuck: raise only' if self.raise_only
                 else ', stuck: hold' if self.hold_at_rest else '')
        if self._dead_zone:
            stuck += ', v_eps ' + '/'.join(f'{e:g}' for e in self.v_eps)
        return 'lyapunov' + form + ' ' + '; '.join(parts) + stuck
