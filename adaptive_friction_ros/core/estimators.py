r"""
Friction estimators: the Lyapunov family, the periodic laws and the baselines.

Every estimator has the same digital interface, called once per plant state::

    khat = estimator.update(t=t_k, dt=t_k - t_{k-1}, x=x_k, v=v_k, u=u_{k-1}, ref=ref_k)

where ``u`` is the effort applied over the step that ended at ``t_k`` (``JointState.effort``)
and ``ref`` is the reference sample (positions, velocities, accelerations) at ``t_k``.
The estimate is kept in ``[0, khat_max]`` (projection).

Direction of friction ``s`` (EQUATIONS.md sections 1-2): ``sgn(v)`` while moving; at rest the
``intent`` mode uses the direction the applied effort pushes (``sgn`` of the friction-free
acceleration ``M^-1 (u - V - G)``; for a single mass ``sgn(u)``, which equals the controller's
intent sign ``sgn(u_fb)`` because ``u = khat s + u_fb`` with ``khat >= 0``); the ``velocity``
mode is the paper's literal ``sgn(0) = 0`` and holds the estimate while stuck.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.dynamics import make_dynamics, MassDynamics
from adaptive_friction_ros.core.shaping import make_shaping, Shaping
from adaptive_friction_ros.core.signs import sgn

__all__ = ['Estimator', 'LyapunovEstimator', 'PeriodicAdaptiveLaw', 'StatePeriodicLaw',
           'GradientLaw', 'FixedEstimate', 'make_estimator', 'sliding_error']

Ref = tuple[Sequence[float], Sequence[float], Sequence[float]]


def sliding_error(x: float, v: float, pos: float, vel: float, lam: float) -> float:
    """Return the sliding variable E = e_v + lambda e_x with e_x = x - xd, e_v = v - xd'."""
    return (v - vel) + lam * (x - pos)


class Estimator:
    """Base class: holds ``khat`` per joint with the projection to ``[0, khat_max]``."""

    needs_reference = False
    law = 'estimator'

    def __init__(self, params: Mapping[str, Any], *,
                 initial: Sequence[float] | None = None) -> None:
        self.n = len(params['joints'])
        source = initial if initial is not None else params['khat_initial']
        self._initial = [float(k) for k in source]
        self.retune(params)
        self.reset()

    def retune(self, params: Mapping[str, Any]) -> None:
        """Take new (validated) parameters; the current estimate is kept."""
        self.khat_max = [float(k) for k in params['khat_max']]
        self.sign_mode = params['sign_mode']
        self.lam = float(params['lambda'])

    def reset(self) -> None:
        """Return to the initial estimate and forget all memory."""
        self.khat = [min(max(k, 0.0), self.khat_max[i]) for i, k in enumerate(self._initial)]

    def update(self, *, t: float, dt: float, x: Sequence[float], v: Sequence[float],
               u: Sequence[float], ref: Ref | None) -> list[float]:
        """Process the state at step k and return the estimate khat_k (a new list)."""
        raise NotImplementedError

    def _project(self, i: int, value: float) -> float:
        hi = self.khat_max[i]
        return 0.0 if value < 0.0 else (hi if value > hi else value)

    def _direction(self, v: float, push: float) -> float:
        if v != 0.0:
            return sgn(v)
        return sgn(push) if self.sign_mode == 'intent' else 0.0

    @property
    def label(self) -> str:
        """Short human-readable description, for figure titles and logs."""
        return self.law


class FixedEstimate(Estimator):
    """A constant estimate (0 = no compensation, kc = oracle)."""

    law = 'fixed'

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        return 'fixed khat=' + ','.join(f'{k:g}' for k in self.khat)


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
    * a moving joint that reverses or comes to rest inside the step: the estimate is held.

    With ``stuck_learning = raise_only`` a stuck step may only raise the estimate: sticking
    proves kc >= |held effort| and nothing less, so a command that lags the state (realtime,
    hardware) cannot drag khat down while the mass waits for it.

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
        self._scalar = isinstance(self.dynamics, MassDynamics)

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._x: list[float] | None = None
        self._v: list[float] | None = None

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        x0, v0 = self._x, self._v
        self._x, self._v = list(x), list(v)
        if x0 is None or dt <= 0.0:
            return list(self.khat)
        if self._scalar:
            self._update_scalar(dt, v0, v, u)
        else:
            self._update_coupled(dt, x0, v0, v, u)
        return list(self.khat)

    def _step_terms(self, i: int, dt: float, w0: float, w1: float,
                    push: float, inertia: float) -> tuple[float, float]:
        """Return (s, sigma) of joint i for the step, s = 0 meaning hold."""
        if w0 != 0.0 and w1 != 0.0:
            if (w0 > 0.0) != (w1 > 0.0):
                return 0.0, 0.0
            s = 1.0 if w1 > 0.0 else -1.0
        elif w0 == 0.0 and w1 != 0.0:
            s = 1.0 if w1 > 0.0 else -1.0
        elif w0 == 0.0:
            s = self._direction(0.0, push)
            if s == 0.0:
                return 0.0, 0.0
        else:
            return 0.0, 0.0
        sigma = self.shapes[i].chord(abs(w0), abs(w1))
        cap = inertia / dt
        return s, (cap if not sigma <= cap else sigma)

    def _stuck_floor(self, k0: float, k1: float, w0: float, w1: float) -> float:
        """Return ``k1``, or ``k0`` when raise_only forbids a stuck step to lower khat."""
        if self.raise_only and k1 < k0 and w0 == 0.0 and w1 == 0.0:
            return k0
        return k1

    def _update_scalar(self, dt: float, v0: Sequence[float], v1: Sequence[float],
                       u: Sequence[float]) -> None:
        m = self.dynamics.mass
        for i in range(self.n):
            s, sigma = self._step_terms(i, dt, v0[i], v1[i], u[i], m)
            if s == 0.0:
                continue
            k0 = self.khat[i]
            k1 = k0 + sigma * ((s * u[i] - k0) * dt / m - (abs(v1[i]) - abs(v0[i])))
            self.khat[i] = self._project(i, self._stuck_floor(k0, k1, v0[i], v1[i]))

    def _update_coupled(self, dt: float, x0: Sequence[float], v0: Sequence[float],
                        v1: Sequence[float], u: Sequence[float]) -> None:
        n = self.n
        if self.coupled:
            minv = self.dynamics.inverse_inertia(x0)
        else:
            minv = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        bias = self.dynamics.bias(x0, v0)
        drive = [u[i] - bias[i] for i in range(n)]
        a0 = [sum(minv[i][j] * drive[j] for j in range(n)) for i in range(n)]
        terms = [self._step_terms(i, dt, v0[i], v1[i], a0[i], 1.0 / minv[i][i])
                 for i in range(n)]
        signs = [s if s else sgn(v1[i]) for i, (s, _) in enumerate(terms)]
        fhat = [signs[j] * self.khat[j] for j in range(n)]
        new = list(self.khat)
        for i, (s, sigma) in enumerate(terms):
            if s == 0.0:
                continue
            predicted = a0[i] - sum(minv[i][j] * fhat[j] for j in range(n))
            k1 = self.khat[i] + sigma * (s * predicted * dt - (abs(v1[i]) - abs(v0[i])))
            new[i] = self._project(i, self._stuck_floor(self.khat[i], k1, v0[i], v1[i]))
        self.khat = new

    @property
    def label(self) -> str:  # noqa: D102
        parts = [f'{g.name} k={g.k:g} mu={g.mu:g}' for g in self.shapes]
        form = '' if self._scalar else (' coupled' if self.coupled else ' per-joint')
        stuck = ', stuck: raise only' if self.raise_only else ''
        return 'lyapunov' + form + ' ' + '; '.join(parts) + stuck


class _SlidingLaw(Estimator):
    """Shared parts of the laws driven by the sliding variable E (they need /reference)."""

    needs_reference = True

    def _errors(self, x, v, ref: Ref) -> list[float]:
        pos, vel, _ = ref
        return [sliding_error(x[i], v[i], pos[i], vel[i], self.lam) for i in range(self.n)]


class PeriodicAdaptiveLaw(_SlidingLaw):
    r"""
    Periodic adaptive law :math:`\hat k(t) = \hat k(t - T) - P s E(t)`, khat = 0 on [-T, 0).

    The memory holds one period ``T`` (s) of estimates at the step rate ``rate_hz``,
    indexed by the step time.  With ``memory_filter`` the value read from the previous
    period is smoothed with [1/4 1/2 1/4] over neighbouring samples, which keeps large
    ``P dt`` stable.
    """

    law = 'periodic'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.period = float(params['period_T'])
        self.gain = float(params['gain_P'])
        self.filtered = bool(params['memory_filter'])
        self.rate_hz = float(params['rate_hz'])
        size = max(1, int(round(self.period * self.rate_hz)))
        if len(getattr(self, '_memory', [[]])[0]) != size:
            self._memory = [[0.0] * size for _ in range(self.n)]

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._memory = [[0.0] * len(self._memory[0]) for _ in range(self.n)]
        self._previous_old = [0.0] * self.n
        self._old = [0.0] * self.n
        self._step: int | None = None

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        err = self._errors(x, v, ref)
        size = len(self._memory[0])
        step = int(round(t * self.rate_hz))
        idx = step % size
        last, self._step = self._step, step
        # Irregular sample times (realtime) can map two states to one slot or skip one.  The
        # value recalled is always the one stored a period ago (snapshotted when the slot is
        # entered): re-reading a slot written a sample ago adds P s E twice and diverges.
        skipped = 0 if last is None else step - last - 1
        for i in range(self.n):
            row = self._memory[i]
            if step != last:
                self._previous_old[i] = self._old[i]
                self._old[i] = row[idx]
            old = self._old[i]
            if self.filtered and size > 2:
                recalled = 0.25 * self._previous_old[i] + 0.5 * old + 0.25 * row[(idx + 1) % size]
            else:
                recalled = old
            s = self._direction(v[i], u[i])
            k = self._project(i, recalled - self.gain * s * err[i])
            row[idx] = k
            if 0 < skipped < size // 2:  # slots a late state jumped: the newest estimate
                for j in range(1, skipped + 1):
                    row[(idx - j) % size] = k
            self.khat[i] = k
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        suffix = ' filtered' if self.filtered else ''
        return f'periodic T={self.period:g} P={self.gain:g}' + suffix


class StatePeriodicLaw(_SlidingLaw):
    r"""
    State-periodic law: :math:`\hat k(x) = \hat k_{prev}(x) - P s E`.

    The memory is a table over position cells of width ``cell_size`` (indexed by
    ``x mod position_period`` when that is > 0, else over [position_min, position_max]).
    The value used at a cell is the one stored there when the cell was last visited
    (snapshotted on entry), never the value written a sample ago: re-reading the cell
    being overwritten every sample diverges.
    """

    law = 'state_periodic'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.gain = float(params['gain_P'])
        self.cell = float(params['cell_size'])
        self.spatial_period = float(params['position_period'])
        self.x_min = float(params['position_min'])
        self.x_max = float(params['position_max'])
        span = self.spatial_period if self.spatial_period > 0.0 else self.x_max - self.x_min
        if span <= 0.0:
            raise ValueError('estimator.position_max must be above position_min')
        size = max(1, int(math.ceil(span / self.cell)))
        if len(getattr(self, '_table', [[]])[0]) != size:
            self._allocate(size)

    def _allocate(self, size: int) -> None:
        self._table = [[0.0] * size for _ in range(self.n)]
        self._recalled = [[0.0] * size for _ in range(self.n)]
        self._cell = [-1] * self.n

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._allocate(len(self._table[0]))

    def _index(self, x: float) -> int:
        size = len(self._table[0])
        if self.spatial_period > 0.0:
            return int((x % self.spatial_period) / self.cell) % size
        return min(max(int((x - self.x_min) / self.cell), 0), size - 1)

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        err = self._errors(x, v, ref)
        for i in range(self.n):
            c = self._index(x[i])
            if c != self._cell[i]:
                self._recalled[i][c] = self._table[i][c]
                self._cell[i] = c
            s = self._direction(v[i], u[i])
            k = self._project(i, self._recalled[i][c] - self.gain * s * err[i])
            self._table[i][c] = k
            self.khat[i] = k
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        mod = f' x mod {self.spatial_period:g}' if self.spatial_period > 0.0 else ''
        return f'state table P={self.gain:g} cell={self.cell:g}{mod}'


class GradientLaw(_SlidingLaw):
    r"""Constant-parameter gradient law :math:`\hat k' = -\gamma s E` (baseline)."""

    law = 'gradient'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.gamma = float(params['gradient_gain'])

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        if dt > 0.0:
            err = self._errors(x, v, ref)
            for i in range(self.n):
                s = self._direction(v[i], u[i])
                self.khat[i] = self._project(i, self.khat[i] - self.gamma * s * err[i] * dt)
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        return f'gradient gamma={self.gamma:g}'


LAWS: dict[str, type[Estimator]] = {
    cls.law: cls for cls in (LyapunovEstimator, PeriodicAdaptiveLaw, StatePeriodicLaw,
                             GradientLaw, FixedEstimate)
}


def make_estimator(params: Mapping[str, Any], *,
                   initial: Sequence[float] | None = None) -> Estimator:
    """
    Build the estimator named by ``params['law']`` from a validated section.

    ``initial`` overrides ``khat_initial`` (used when the law changes at run time, so the
    new law starts from the current estimate).
    """
    return LAWS[params['law']](params, initial=initial)
