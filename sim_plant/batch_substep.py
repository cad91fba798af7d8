r"""
The general plant step over many runs: midpoint substeps with located zero crossings.

:class:`BatchSubstepPlant` is :class:`sim_plant.models.Plant`'s general case (the two-link
arm, or single masses with kc(t), kc(x), viscous or Stribeck friction) over numpy arrays
``(runs, joints)``: ``substeps`` midpoint (RK2) substeps per step, each starting with the
stick/slip test (:func:`sim_plant.batch_modes.stick_slip`) and restarted at the earliest
velocity reversal inside it (at most 8 events a substep), with the midpoint stage taking kc
at the midpoint time and position.  Runs that have finished a substep wait (their state is
frozen) while the others locate their events.  Every float operation is the scalar
plant's, in its order, so each run equals ``Plant`` to rounding.
"""

from __future__ import annotations

from adaptive_friction_ros.core import compiled as compiled_code
from adaptive_friction_ros.core.batch_dynamics import arm_terms, ArmConstants
import numpy as np
from sim_plant.batch_arm_midpoint import ArmMidpoint
from sim_plant.batch_friction import BatchFriction
from sim_plant.batch_modes import stick_slip

__all__ = ['BatchSubstepPlant']

_MAX_EVENTS = 8


class BatchSubstepPlant:
    """
    The arm (``arm`` = its constants over runs) or single masses (``mass`` (runs,)).

    ``friction`` is a :class:`BatchFriction` (arrays (n, runs)); ``effort_limit``, ``x0``,
    ``v0`` are (runs, n), as the state ``x``, ``v`` and ``u_applied`` read (views of the
    plant's (n, runs) rows).  ``compiled``: the arm's compiled step (True: required, raises
    ``UnavailableError`` without numba; None: when numba is
    installed; False: never).
    """

    def __init__(self, *, friction: BatchFriction, effort_limit: np.ndarray, x0: np.ndarray,
                 v0: np.ndarray, substeps: int, mass: np.ndarray | None = None,
                 arm: ArmConstants | None = None, compiled: bool | None = None) -> None:
        self.friction = friction
        self.arm = arm
        self.mass = None if mass is None else np.asarray(mass, dtype=float).reshape(1, -1)
        self._x0 = np.ascontiguousarray(np.asarray(x0, dtype=float).T)
        self._v0 = np.ascontiguousarray(np.asarray(v0, dtype=float).T)
        n, runs = self._x0.shape
        self.shape = (runs, n)
        self.limit = np.ascontiguousarray(
            np.broadcast_to(np.asarray(effort_limit, dtype=float), self.shape).T)
        self._has_limit = self.limit > 0.0
        self._any_limit = bool(self._has_limit.any())
        self.substeps = int(substeps)
        # the arm's substeps without events in fewer numpy calls (kc(x) takes the general loop)
        self._midpoint = None if arm is None or friction.depends_on_position else \
            ArmMidpoint(arm, friction, runs)
        self._kernel = self._steps = None
        if compiled_code.wanted(compiled, 'the compiled arm step') and arm is not None:
            from sim_plant.arm_kernel import arm_steps, kernel_arguments    # imports numba

            self._steps = arm_steps
            self._kernel = kernel_arguments(
                law=friction.law, arm=arm, kc=friction.kc, viscous=friction.viscous,
                excess=friction.excess, vs=friction.vs[0], amp0=friction.amp[0][0],
                amp1=friction.amp[1][0], switch=friction.switch[0], omega=friction.omega[0],
                harmonics=[h[0] for h in friction.harmonics], period=friction.period[0],
                runs=runs)
        self.reset()

    @property
    def compiled(self) -> bool:
        """Return whether the steps are the compiled :func:`~sim_plant.arm_kernel.arm_steps`."""
        return self._steps is not None

    def reset(self) -> None:
        """Return every run to its initial state at t = 0."""
        self._th = self._x0.copy()
        self._w = self._v0.copy()
        self.t_ns = 0
        self._u = np.zeros_like(self._th)

    @property
    def x(self) -> np.ndarray:
        """Return the positions (runs, n), m or rad."""
        return self._th.T

    @property
    def v(self) -> np.ndarray:
        """Return the velocities (runs, n)."""
        return self._w.T

    @property
    def u_applied(self) -> np.ndarray:
        """Return the efforts applied over the last step, after saturation (runs, n)."""
        return self._u.T

    def true_kc(self) -> np.ndarray:
        """Return kc (runs, n) at the current time and positions, N."""
        return np.broadcast_to(self.friction.level(self.t_ns / 1e9, self._th),
                               self._th.shape).T

    def step(self, u: np.ndarray, dt_ns: int) -> None:
        """Advance every run one step of ``dt_ns`` ns with the command ``u`` (runs, n) held."""
        applied = np.array(np.asarray(u, dtype=float).T, order='C')
        if self._any_limit:
            over = self._has_limit & (np.abs(applied) > self.limit)
            if np.count_nonzero(over):
                applied[over] = np.copysign(self.limit[over], applied[over])
        t0 = self.t_ns / 1e9
        h = (dt_ns / 1e9) / self.substeps
        if self._steps is not None:
            # new arrays every step: callers may keep the previous state (x, v are views)
            self._th, self._w = self._th.copy(), self._w.copy()
            self._steps(self._th, self._w, applied, t0, h, self.substeps, self._kernel)
            self.t_ns += dt_ns
            self._u = applied
            return
        midpoint, modes = self._midpoint, None
        for j in range(self.substeps):
            t = t0 + j * h
            if midpoint is not None:
                tm = t + (h - h) + 0.5 * h                      # as _substep takes it
                if modes is None:
                    modes = midpoint.modes(self._w, tm)
                moved = midpoint.substep(self._th, self._w, modes, applied, tm, h)
                if moved is not None:
                    self._th, self._w = moved
                    continue
            self._substep(applied, t, h)
            modes = None
        self.t_ns += dt_ns
        self._u = applied

    # -- dynamics (arrays (n, runs)) --------------------------------------------------------

    def _acc(self, th: np.ndarray, w: np.ndarray, tau: np.ndarray, modes: np.ndarray,
             levels: np.ndarray, terms: tuple | None = None,
             all_moving: bool = False) -> np.ndarray:
        """Accelerations with stuck joints (mode 0) held."""
        kin = self.friction.kinetic(modes, w, levels)
        if self.arm is None:
            a = (tau - kin) / self.mass
            return a if all_moving else np.where(modes != 0.0, a, 0.0)
        m11, m12, m22, b1, b2 = arm_terms(self.arm, th[0], th[1], w[0], w[1]) \
            if terms is None else terms
        out = np.empty_like(th)
        if all_moving:
            r0 = tau[0] - b1 - kin[0]
            r1 = tau[1] - b2 - kin[1]
            det = m11 * m22 - m12 * m12
            out[0] = (m22 * r0 - m12 * r1) / det
            out[1] = (m11 * r1 - m12 * r0) / det
            return out
        m0, m1 = modes[0] != 0.0, modes[1] != 0.0
        r0 = tau[0] - b1 - np.where(m0, kin[0], 0.0)
        r1 = tau[1] - b2 - np.where(m1, kin[1], 0.0)
        det = m11 * m22 - m12 * m12
        both = m0 & m1
        out[0] = np.where(both, (m22 * r0 - m12 * r1) / det, np.where(m0, r0 / m11, 0.0))
        out[1] = np.where(both, (m11 * r1 - m12 * r0) / det, np.where(m1, r1 / m22, 0.0))
        return out

    def _modes(self, th: np.ndarray, w: np.ndarray, tau: np.ndarray, t: np.ndarray,
               levels: np.ndarray) -> tuple[np.ndarray, bool]:
        """Return (the modes after the stick/slip test, whether every joint moves)."""
        modes = np.sign(w)
        if not np.count_nonzero(modes == 0.0):
            return modes, True                   # every joint moves: nothing to test
        n, runs = th.shape
        if self.arm is None:
            zero = np.zeros(runs)
            m = self.mass[0]
            inertia = [[m if i == j else zero for j in range(n)] for i in range(n)]
            bias = [zero] * n
            terms = None
        else:
            terms = arm_terms(self.arm, th[0], th[1], w[0], w[1])
            m11, m12, m22, b1, b2 = terms
            inertia, bias = [[m11, m12], [m12, m22]], [b1, b2]
        static = np.broadcast_to(self.friction.static_level(t, th), th.shape)
        modes = stick_slip(modes, tau, inertia, bias, static,
                           lambda md: self._acc(th, w, tau, md, levels, terms))
        return modes, not np.count_nonzero(modes == 0.0)

    def _rk2(self, th: np.ndarray, w: np.ndarray, tau: np.ndarray, modes: np.ndarray,
             levels: np.ndarray, h: np.ndarray | float, t_mid: np.ndarray | float,
             all_moving: bool) -> tuple[np.ndarray, np.ndarray]:
        a0 = self._acc(th, w, tau, modes, levels, all_moving=all_moving)
        wm = w + 0.5 * h * a0
        thm = th + 0.5 * h * w
        if self.friction.depends_on_position:
            levels = self.friction.level(t_mid, thm)
        a1 = self._acc(thm, wm, tau, modes, levels, all_moving=all_moving)
        w1 = w + h * a1
        return th + h * wm, (w1 if all_moving else np.where(modes != 0.0, w1, 0.0))

    def _substep(self, tau: np.ndarray, t: float, h: float) -> None:
        th, w = self._th, self._w
        n, runs = th.shape
        remaining: np.ndarray | float = h
        active = np.ones(runs, dtype=bool)
        for _ in range(_MAX_EVENTS):
            tm = t + (h - remaining) + 0.5 * remaining
            levels = self.friction.level(tm, th)
            modes, all_moving = self._modes(th, w, tau, tm, levels)
            th1, w1 = self._rk2(th, w, tau, modes, levels, remaining, tm, all_moving)
            # earliest reversal of a moving joint inside the substep (the first joint on ties)
            rev = (modes != 0.0) & (w1 * modes < 0.0)
            if not np.count_nonzero(rev & active):
                if active.all():
                    th, w = th1, w1
                else:
                    th = np.where(active, th1, th)
                    w = np.where(active, w1, w)
                break
            frac = np.ones(runs)
            hit = np.full(runs, -1)
            for i in range(n):
                dw = w[i] - w1[i]
                f = np.where(dw != 0.0, w[i] / dw, 0.0)
                better = rev[i] & (f < frac)
                frac = np.where(better, f, frac)
                hit = np.where(better, i, hit)
            done = active & (hit < 0)
            th = np.where(done, th1, th)
            w = np.where(done, w1, w)
            active = active & ~done
            dt_hit = frac * remaining
            go = active & (dt_hit > 0.0)
            if go.any():
                th2, w2 = self._rk2(th, w, tau, modes, levels, dt_hit, tm, False)
                th = np.where(go, th2, th)
                w = np.where(go, w2, w)
            r = np.flatnonzero(active)
            w = w.copy()
            w[hit[r], r] = 0.0
            remaining = np.where(active, remaining - dt_hit, remaining)
            active &= remaining > 0.0
            if not active.any():
                break
        self._th, self._w = th, w
