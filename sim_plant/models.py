r"""
Plant models stepped with a zero-order hold and exact stiction.

:class:`Plant` integrates :math:`M(\theta)\ddot\theta = u - (V + G) - F` over one control
period with the command ``u`` held constant (zero-order hold), saturated to the effort limit.
Friction follows :class:`sim_plant.friction.FrictionModel`; the stick/slip logic is exact:

* a moving joint whose velocity would cross zero inside a step stops at the crossing
  (located inside the step), and the stick/slip test is applied there;
* a joint at rest stays at rest while the force needed to hold it is within its static
  level, and breaks away in the direction of that force otherwise.

For a single mass with constant Coulomb friction the step is computed in closed form
(piecewise-constant acceleration); every other case is integrated with ``substeps``
midpoint (RK2) substeps per step, each restarted at a located zero crossing.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.dynamics import ArmDynamics, make_dynamics, MassDynamics
from adaptive_friction_ros.core.signs import saturate, sgn
from adaptive_friction_ros.core.timebase import seconds
from sim_plant.friction import FrictionModel, make_friction

__all__ = ['Plant', 'make_plant']

_MAX_EVENTS = 8


class Plant:
    """
    A joint-space plant (single masses or the two-link arm) with friction.

    State: positions ``x`` (m or rad), velocities ``v``, the time ``t_ns`` (integer ns) and
    ``u_applied``, the effort applied over the last step after saturation.
    """

    def __init__(self, *, dynamics: MassDynamics | ArmDynamics, friction: FrictionModel,
                 effort_limit: Sequence[float], x0: Sequence[float], v0: Sequence[float],
                 substeps: int = 10) -> None:
        self.dynamics = dynamics
        self.friction = friction
        self.n = len(friction.kc)
        self.effort_limit = [float(e) for e in effort_limit]
        self.substeps = int(substeps)
        self._x0, self._v0 = [float(a) for a in x0], [float(b) for b in v0]
        self._closed_form = isinstance(dynamics, MassDynamics) and friction.is_plain_coulomb
        self._arm = ((dynamics.m1, dynamics.m2, dynamics.l1, dynamics.l2, dynamics.g)
                     if isinstance(dynamics, ArmDynamics) else None)
        self.reset()

    def reset(self) -> None:
        """Return to the initial state at t = 0."""
        self.x = list(self._x0)
        self.v = list(self._v0)
        self.t_ns = 0
        self.u_applied = [0.0] * self.n
        self.saturated = False

    def true_kc(self) -> list[float]:
        """Return the true Coulomb level of every joint at the current time and position."""
        return self.friction.true_kc(seconds(self.t_ns), self.x)

    def step(self, u: Sequence[float], dt_ns: int) -> None:
        """Advance one step of ``dt_ns`` nanoseconds with the command ``u`` held."""
        applied = [float(c) for c in u]
        self.saturated = saturate(applied, self.effort_limit)
        t0 = seconds(self.t_ns)
        dt = seconds(dt_ns)
        if self._closed_form:
            # new lists every step: callers may keep the previous state
            x, v = list(self.x), list(self.v)
            for i in range(self.n):
                x[i], v[i] = self._coulomb_step(i, x[i], v[i], applied[i], dt)
            self.x, self.v = x, v
        else:
            h = dt / self.substeps
            for j in range(self.substeps):
                self._substep(applied, t0 + j * h, h)
        self.t_ns += dt_ns
        self.u_applied = applied

    # -- closed form: single mass, constant Coulomb friction -------------------------------

    def _coulomb_step(self, i: int, x: float, v: float, u: float,
                      dt: float) -> tuple[float, float]:
        m = self.dynamics.mass
        kc = self.friction.kc[i]
        if v != 0.0:
            a = (u - (kc if v > 0.0 else -kc)) / m
            if a * v >= 0.0 or -v / a > dt:
                return x + v * dt + 0.5 * a * dt * dt, v + a * dt
            t_stop = -v / a
            x += 0.5 * v * t_stop
            dt -= t_stop
        # at rest (from the start or from the crossing): stick/slip test
        if abs(u) <= kc or dt <= 0.0:
            return x, 0.0
        a = (u - (kc if u > 0.0 else -kc)) / m
        return x + 0.5 * a * dt * dt, a * dt

    # -- general case: midpoint substeps with located zero crossings ----------------------

    def _accelerations(self, th: Sequence[float], w: Sequence[float], tau: Sequence[float],
                       modes: Sequence[float], levels: Sequence[float]) -> list[float]:
        """Accelerations with stuck joints (mode 0) held: M_mm a_m = (tau - b - F)_m."""
        fr = self.friction
        if self._arm is not None:
            return self._arm_accelerations(th, w, tau, modes, levels)
        bias = self.dynamics.bias(th, w)
        rhs = [tau[i] - bias[i] - (fr.kinetic(i, modes[i], w[i], levels[i]) if modes[i] else 0.0)
               for i in range(self.n)]
        if isinstance(self.dynamics, MassDynamics):
            m = self.dynamics.mass
            return [rhs[i] / m if modes[i] else 0.0 for i in range(self.n)]
        (m11, m12), (_, m22) = self.dynamics.inertia(th)
        if modes[0] and modes[1]:
            det = m11 * m22 - m12 * m12
            return [(m22 * rhs[0] - m12 * rhs[1]) / det, (m11 * rhs[1] - m12 * rhs[0]) / det]
        if modes[0]:
            return [rhs[0] / m11, 0.0]
        if modes[1]:
            return [0.0, rhs[1] / m22]
        return [0.0, 0.0]

    def _arm_accelerations(self, th: Sequence[float], w: Sequence[float],
                           tau: Sequence[float], modes: Sequence[float],
                           levels: Sequence[float]) -> list[float]:
        """Two-link :meth:`_accelerations` with M, V + G inlined (same arithmetic, ~2x faster)."""
        m1, m2, l1, l2, g = self._arm
        w0, w1 = w[0], w[1]
        mode0, mode1 = modes[0], modes[1]
        h = m2 * l1 * l2 * math.sin(th[1])
        g2 = m2 * l2 * g * math.cos(th[0] + th[1])
        b0 = -h * w1 * w1 - 2.0 * h * w0 * w1 + g2 + (m1 + m2) * l1 * g * math.cos(th[0])
        b1 = h * w0 * w0 + g2
        fr = self.friction
        r0 = tau[0] - b0 - (fr.kinetic(0, mode0, w0, levels[0]) if mode0 else 0.0)
        r1 = tau[1] - b1 - (fr.kinetic(1, mode1, w1, levels[1]) if mode1 else 0.0)
        c2 = math.cos(th[1])
        m22 = l2 * l2 * m2
        m12 = m22 + l1 * l2 * m2 * c2
        m11 = m22 + 2.0 * l1 * l2 * m2 * c2 + l1 * l1 * (m1 + m2)
        if mode0 and mode1:
            det = m11 * m22 - m12 * m12
            return [(m22 * r0 - m12 * r1) / det, (m11 * r1 - m12 * r0) / det]
        if mode0:
            return [r0 / m11, 0.0]
        if mode1:
            return [0.0, r1 / m22]
        return [0.0, 0.0]

    def _modes(self, th: Sequence[float], w: Sequence[float], tau: Sequence[float],
               t: float, levels: Sequence[float]) -> list[float]:
        """Stick/slip test: motion signs, 0 for joints that stay stuck."""
        modes = [sgn(wi) for wi in w]
        fr = self.friction
        while True:
            stuck = [i for i in range(self.n) if modes[i] == 0.0]
            if not stuck:
                return modes
            acc = self._accelerations(th, w, tau, modes, levels)
            bias = self.dynamics.bias(th, w)
            inertia = self.dynamics.inertia(th)
            worst, worst_excess, worst_force = -1, 0.0, 0.0
            for i in stuck:
                held = tau[i] - bias[i] - sum(inertia[i][j] * acc[j] for j in range(self.n))
                excess = abs(held) - fr.static_level(i, t, th[i])
                if excess > worst_excess:
                    worst, worst_excess, worst_force = i, excess, held
            if worst < 0:
                return modes
            modes[worst] = sgn(worst_force)

    def _substep(self, tau: Sequence[float], t: float, h: float) -> None:
        th, w = self.x, self.v
        remaining = h
        for _ in range(_MAX_EVENTS):
            tm = t + (h - remaining) + 0.5 * remaining
            levels = [self.friction.level(i, tm, th[i]) for i in range(self.n)]
            modes = self._modes(th, w, tau, tm, levels)
            th1, w1 = self._rk2(th, w, tau, modes, levels, remaining)
            # earliest reversal of a moving joint inside the substep
            frac, hit = 1.0, -1
            for i in range(self.n):
                if modes[i] and w1[i] * modes[i] < 0.0:
                    f = w[i] / (w[i] - w1[i]) if w[i] != w1[i] else 0.0
                    if f < frac:
                        frac, hit = f, i
            if hit < 0:
                th, w = th1, w1
                break
            dt_hit = frac * remaining
            if dt_hit > 0.0:
                th, w = self._rk2(th, w, tau, modes, levels, dt_hit)
            w = list(w)
            w[hit] = 0.0
            remaining -= dt_hit
            if remaining <= 0.0:
                break
        self.x, self.v = list(th), list(w)

    def _rk2(self, th: Sequence[float], w: Sequence[float], tau: Sequence[float],
             modes: Sequence[float], levels: Sequence[float],
             h: float) -> tuple[list[float], list[float]]:
        n = self.n
        a0 = self._accelerations(th, w, tau, modes, levels)
        wm = [w[i] + 0.5 * h * a0[i] for i in range(n)]
        thm = [th[i] + 0.5 * h * w[i] for i in range(n)]
        a1 = self._accelerations(thm, wm, tau, modes, levels)
        return ([th[i] + h * wm[i] for i in range(n)],
                [w[i] + h * a1[i] if modes[i] else 0.0 for i in range(n)])


def make_plant(params: Mapping[str, Any]) -> Plant:
    """Build a :class:`Plant` from a validated ``plant`` section."""
    n = len(params['joints'])
    return Plant(dynamics=make_dynamics(params, n), friction=make_friction(params),
                 effort_limit=params['effort_limit'], x0=params['initial_position'],
                 v0=params['initial_velocity'], substeps=params['substeps'])
