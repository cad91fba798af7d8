r"""
The single-mass plant with constant Coulomb friction, stepped over many runs at once.

The same closed-form zero-order-hold step as :meth:`sim_plant.models.Plant._coulomb_step`
(exact stiction), written over numpy arrays of shape ``(runs, joints)``: with the command
``u`` held over ``dt`` and :math:`m a = u - k_c\,\mathrm{sgn}(v)`,

* a moving joint whose velocity does not reach zero inside the step moves with constant
  acceleration: :math:`x + v\,dt + a\,dt^2/2`, :math:`v + a\,dt`;
* one that does stops at :math:`t_s = -v/a` (at :math:`x + v t_s / 2`), and the stick/slip
  test is applied there over the rest of the step;
* a joint at rest stays at rest while :math:`|u| \le k_c` and otherwise slides from rest
  with :math:`m a = u - k_c\,\mathrm{sgn}(u)`.

Every float operation is the scalar step's, in its order, so each run equals ``Plant`` to
rounding.  The common case (moving on) is computed for all runs; the rarer stops and
stuck joints are computed on their index subset only.  With numba installed the step is
:func:`sim_plant.coulomb_kernel.coulomb_steps` instead (the scalar step compiled, as one
loop; ``compiled=False`` keeps the numpy step).
"""

from __future__ import annotations

from adaptive_friction_ros.core import compiled as compiled_code
from adaptive_friction_ros.core.batch_scalars import HALF, scalar, ZERO
import numpy as np

__all__ = ['BatchCoulombPlant', 'BatchPlantError']


class BatchPlantError(ValueError):
    """The arrays given to the batch plant do not fit one another."""


class BatchCoulombPlant:
    """
    Single masses with constant Coulomb friction over ``runs`` runs (arrays ``(runs, n)``).

    ``mass`` (kg), ``kc`` (N), ``effort_limit`` (N, 0 = none), ``x0`` (m), ``v0`` (m/s) are
    broadcast to ``(runs, n)``.  State: ``x``, ``v``, ``u_applied`` (after saturation).
    ``compiled``: the compiled step (None: when numba is installed; True: required, raises
    ``UnavailableError`` without it; False: the numpy step).
    """

    def __init__(self, *, mass: np.ndarray, kc: np.ndarray, effort_limit: np.ndarray,
                 x0: np.ndarray, v0: np.ndarray, compiled: bool | None = None) -> None:
        x0 = np.asarray(x0, dtype=float)
        if x0.ndim != 2:
            raise BatchPlantError(f'x0 must be (runs, joints), got shape {x0.shape}')
        shape = x0.shape
        try:
            self.mass = np.broadcast_to(np.asarray(mass, dtype=float), shape).copy()
            self.kc = np.broadcast_to(np.asarray(kc, dtype=float), shape).copy()
            self.limit = np.broadcast_to(np.asarray(effort_limit, dtype=float), shape).copy()
            self._v0 = np.broadcast_to(np.asarray(v0, dtype=float), shape).copy()
        except ValueError as exc:
            raise BatchPlantError(f'parameters do not broadcast to {shape}: {exc}') from None
        self._x0 = x0.copy()
        self._has_limit = self.limit > 0.0
        self._any_limit = bool(self._has_limit.any())
        self.shape = shape
        self._dt_ns, self._dt = None, None          # the step and dt as a 0-d array
        self._steps = None
        if compiled_code.wanted(compiled, 'the compiled Coulomb step'):
            from sim_plant.coulomb_kernel import coulomb_steps     # imports numba: only now

            self._steps = coulomb_steps
        self.reset()

    @property
    def compiled(self) -> bool:
        """Return whether the steps are :func:`~sim_plant.coulomb_kernel.coulomb_steps`."""
        return self._steps is not None

    def reset(self) -> None:
        """Return every run to its initial state."""
        self.x = self._x0.copy()
        self.v = self._v0.copy()
        self.u_applied = np.zeros(self.shape)
        self.saturated = np.zeros(self.shape, dtype=bool)

    def true_kc(self) -> np.ndarray:
        """Return the true Coulomb level of every run and joint, N."""
        return self.kc

    def step(self, u: np.ndarray, dt_ns: int) -> None:
        """Advance every run by ``dt_ns`` nanoseconds with the command ``u`` (runs, n) held."""
        if dt_ns != self._dt_ns:
            self._dt_ns, self._dt = dt_ns, scalar(dt_ns / 1e9)
        dt = self._dt
        applied = np.asarray(u, dtype=float)
        if self._any_limit:
            applied = applied.copy()
            over = self._has_limit & (np.abs(applied) > self.limit)
            self.saturated = over
            if np.count_nonzero(over):
                applied[over] = np.copysign(self.limit[over], applied[over])
        if self._steps is not None:
            self.x, self.v = self._steps(self.x, self.v, applied, self.kc, self.mass,
                                         float(dt))
            self.u_applied = applied
            return
        x, v, m = self.x, self.v, self.mass
        # the branches not taken divide by zero: call under np.errstate(all='ignore')
        a = (applied - np.sign(v) * self.kc) / m
        # moving on: same signs (a / v >= 0) or the stop lies beyond the step
        on = (a / v >= ZERO) | (-v / a > dt)
        on &= v != ZERO
        a_dt = a * dt
        # x + v dt + a dt dt / 2, the same bits: halving commutes with rounding
        x1 = x + v * dt + a_dt * HALF * dt
        v1 = v + a_dt
        if np.count_nonzero(on) != on.size:
            idx = np.flatnonzero(~on)
            xr, vr = self._from_rest(idx, x.ravel()[idx], v.ravel()[idx], a.ravel()[idx],
                                     applied.ravel()[idx], float(dt))
            x1.ravel()[idx] = xr
            v1.ravel()[idx] = vr
        self.x, self.v = x1, v1
        self.u_applied = applied

    def _from_rest(self, idx: np.ndarray, x: np.ndarray, v: np.ndarray, a: np.ndarray,
                   u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Step the joints that stop inside the step or start it at rest (stick/slip test)."""
        m = self.mass.ravel()[idx]
        kc = self.kc.ravel()[idx]
        moving = v != 0.0
        t_stop = np.where(moving, -v / a, 0.0)
        x = np.where(moving, x + 0.5 * v * t_stop, x)
        rest = np.where(moving, dt - t_stop, dt)
        free = ~((np.abs(u) <= kc) | (rest <= 0.0))
        a2 = (u - np.where(u > 0.0, kc, -kc)) / m
        x_out = np.where(free, x + 0.5 * a2 * rest * rest, x)
        v_out = np.where(free, a2 * rest, 0.0)
        return x_out, v_out
