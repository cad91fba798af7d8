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
midpoint (RK2) substeps per step, each restarted at a located zero crossing.  The midpoint
stage takes kc at the midpoint time and position, so kc(t) and kc(x) are both integrated to
second order.  The arm's M, V and G come from
:meth:`adaptive_friction_ros.core.dynamics.ArmDynamics.terms` (their one home).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.dynamics import ArmDynamics, make_dynamics, MassDynamics
from adaptive_friction_ros.core.signs import saturate, sgn
from adaptive_friction_ros.core.timebase import seconds
from sim_plant.arm_substep import arm_substeps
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
        self._arm = isinstance(dynamics, ArmDynamics)
        self._kc_of_x = friction.depends_on_position
        if self._arm:   # one call less per evaluation: the arm's accelerations directly
            self._accelerations = self._arm_accelerations
            # both joints moving: the substeps in plain floats (the same bits), else _substep
            self._substeps = arm_substeps(self, self._substep) or self._substeps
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
            self._substeps(applied, t0, dt / self.substeps)
        self.t_ns += dt_ns
        self.u_applied = applied

    # -- closed form: single mass, constant Coulomb friction -------------------------------

    def _coulomb_step(self, i: int, x: float, v: float, u: float,
                      dt: float) -> tuple[float, float]:
        m = self.dynamics.mass
        kc = self.friction.kc[i]
        if v != 0.0:
            a = (u - (kc if v > 0.0 else -kc)) / m
            # same signs (no stop): a / v, since a * v underflows to 0 for a subnormal v
            if a / v >= 0.0 or -v / a > dt:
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

    def _substeps(self, tau: Sequence[float], t0: float, h: float) -> None:
        """Take the step's ``substeps`` substeps of ``h`` seconds from ``t0``."""
        for j in range(self.substeps):
            self._substep(tau, t0 + j * h, h)

    def _accelerations(self, th: Sequence[float], w: Sequence[float], tau: Sequence[float],
                       modes: Sequence[float], levels: Sequence[float]) -> list[float]:
        """Accelerations with stuck joints (mode 0) held: M_mm a_m = (tau - b - F)_m."""
        fr = self.friction
        m = self.dynamics.mass
        return [(tau[i] - fr.kinetic(i, modes[i], w[i], levels[i])) / m if modes[i] else 0.0
                for i in range(self.n)]

    def _arm_accelerations(self, th: Sequence[float], w: Sequence[float],
                           tau: Sequence[float], modes: Sequence[float],
                           levels: Sequence[float],
                           terms: Sequence[float] | None = None) -> list[float]:
        """Two-link :meth:`_accelerations` from ``ArmDynamics.terms`` (M entries, V + G)."""
        m11, m12, m22, b1, b2 = self.dynamics.terms(th, w) if terms is None else terms
        mode0, mode1 = modes[0], modes[1]
        fr = self.friction
        r0 = tau[0] - b1 - (fr.kinetic(0, mode0, w[0], levels[0]) if mode0 else 0.0)
        r1 = tau[1] - b2 - (fr.kinetic(1, mode1, w[1], levels[1]) if mode1 else 0.0)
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
        if self._arm:
            terms = self.dynamics.terms(th, w)
            m11, m12, m22, b1, b2 = terms
            inertia = ((m11, m12), (m12, m22))
            bias: Sequence[float] = (b1, b2)
        else:
            inertia = self.dynamics.inertia(th)
            bias = self.dynamics.bias(th, w)
        broke: list[int] = []     # joints this test set sliding from rest
        undone: list[tuple[int, float]] = []    # (joint, direction) set sliding, then held
        # each pass breaks a joint away, holds one again or returns: at most 2 n holds (one
        # per joint and direction) and n + 2 n breakaways, so the loop never runs out
        for _ in range(5 * self.n + 1):
            stuck = [i for i in range(self.n) if modes[i] == 0.0]
            if not stuck and not broke:
                return modes
            if self._arm:
                acc = self._arm_accelerations(th, w, tau, modes, levels, terms)
            else:
                acc = self._accelerations(th, w, tau, modes, levels)
            # a joint broken away that would accelerate against its direction cannot slide so
            # (a coupled joint's breakaway took its load): static friction holds it again, and
            # it is not broken away in that direction again (so the test ends)
            wrong = [i for i in broke if acc[i] * modes[i] < 0.0]
            if wrong:
                undone.append((wrong[0], modes[wrong[0]]))
                modes[wrong[0]] = 0.0
                broke.remove(wrong[0])
                continue
            worst, worst_excess, worst_force = -1, 0.0, 0.0
            for i in stuck:
                held = tau[i] - bias[i] - sum(inertia[i][j] * acc[j] for j in range(self.n))
                excess = abs(held) - fr.static_level(i, t, th[i])
                if excess > worst_excess and (i, sgn(held)) not in undone:
                    worst, worst_excess, worst_force = i, excess, held
            if worst < 0:
                return modes
            modes[worst] = sgn(worst_force)
            broke.append(worst)
        return modes

    def _substep(self, tau: Sequence[float], t: float, h: float) -> None:
        th, w = self.x, self.v
        remaining = h
        for _ in range(_MAX_EVENTS):
            tm = t + (h - remaining) + 0.5 * remaining
            levels = [self.friction.level(i, tm, th[i]) for i in range(self.n)]
            modes = self._modes(th, w, tau, tm, levels)
            th1, w1 = self._rk2(th, w, tau, modes, levels, remaining, tm)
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
                th, w = self._rk2(th, w, tau, modes, levels, dt_hit, tm)
            w = list(w)
            w[hit] = 0.0
            remaining -= dt_hit
            if remaining <= 0.0:
                break
        self.x, self.v = list(th), list(w)

    def _rk2(self, th: Sequence[float], w: Sequence[float], tau: Sequence[float],
             modes: Sequence[float], levels: Sequence[float], h: float,
             t_mid: float) -> tuple[list[float], list[float]]:
        """
        One midpoint (RK2) step of ``h`` seconds; ``levels`` are kc at (t_mid, th).

        The midpoint stage, which alone sets the result, takes kc at the midpoint time
        ``t_mid`` and, for a position-dependent kc(x), at the midpoint position: kc taken at
        the start position would make the step first order in kc(x).
        """
        n = self.n
        a0 = self._accelerations(th, w, tau, modes, levels)
        wm = [w[i] + 0.5 * h * a0[i] for i in range(n)]
        thm = [th[i] + 0.5 * h * w[i] for i in range(n)]
        if self._kc_of_x:
            fr = self.friction
            levels = [fr.level(i, t_mid, thm[i]) for i in range(n)]
        a1 = self._accelerations(thm, wm, tau, modes, levels)
        return ([th[i] + h * wm[i] for i in range(n)],
                [w[i] + h * a1[i] if modes[i] else 0.0 for i in range(n)])


def make_plant(params: Mapping[str, Any]) -> Any:
    """
    Build the plant of a validated ``plant`` section: a :class:`Plant` (backend native).

    With ``backend: mujoco``, a :class:`sim_plant.mujoco_plant.MujocoPlant` (same interface;
    MuJoCo is imported only then).
    """
    if params.get('backend') == 'mujoco':
        from sim_plant.mujoco_plant import make_mujoco_plant

        return make_mujoco_plant(params)
    n = len(params['joints'])
    return Plant(dynamics=make_dynamics(params, n), friction=make_friction(params),
                 effort_limit=params['effort_limit'], x0=params['initial_position'],
                 v0=params['initial_velocity'], substeps=params['substeps'])
