r"""
The two-link arm's midpoint substep over runs when no joint breaks away, stops or reverses.

:class:`ArmMidpoint` is the common case of
:class:`sim_plant.batch_substep.BatchSubstepPlant`'s substep for the arm (kc not a function
of position): every joint keeps its motion sign over the substep, a joint at rest staying
at rest (held, a = 0), and the midpoint (RK2) step is

.. math::

    a_0 = M(\theta)^{-1} (\tau - b(\theta, w) - F(w)), \quad
    w_m = w + \tfrac h2 a_0, \quad \theta_m = \theta + \tfrac h2 w, \\
    a_1 = M(\theta_m)^{-1} (\tau - b(\theta_m, w_m) - F(w_m)), \quad
    \theta_1 = \theta + h w_m, \quad w_1 = w + h a_1.

It does the float operations of the plant's accelerations and first stick/slip pass in
their order (M and b from :func:`~adaptive_friction_ros.core.batch_dynamics.arm_terms`),
so each run is the same to the bit, in fewer numpy calls: at 100 runs a call costs about
the same whatever it does, and one on two arrays of one shape and layout costs a third of
one that broadcasts a row or mixes layouts, so the joints are separate contiguous rows
(runs,), the constants rows of that shape, and kinetic friction, constant while the signs
are, is kept; the few runs with a joint at rest are patched by index.  Arrays are
(joints, runs).
"""

from __future__ import annotations

from adaptive_friction_ros.core.batch_dynamics import arm_terms, ArmConstants
from adaptive_friction_ros.core.batch_scalars import scalar
import numpy as np
from sim_plant.batch_friction import BatchFriction

__all__ = ['ArmMidpoint', 'Modes']

#: (sgn(w) (2, runs), the kinetic friction rows while the signs hold (None: they depend on
#: w or t), None when every joint slides, else: joint 0 at rest, joint 1 at rest (masks),
#: the runs where joint 0 is at rest, where it slides alone, the same for joint 1, the
#: static levels (None: they depend on t))
Modes = tuple


class ArmMidpoint:
    """The event-free midpoint substep of ``runs`` arms (constants ``arm``)."""

    def __init__(self, arm: ArmConstants, friction: BatchFriction, runs: int) -> None:
        self.arm = tuple(np.ascontiguousarray(np.broadcast_to(np.asarray(c, dtype=float),
                                                              (runs,))) for c in arm)
        self.friction = friction
        self._h = self._step = self._half = None      # h and h / 2 as 0-d arrays (cheaper)

    def modes(self, w: np.ndarray, t: float) -> Modes:
        """Return the :data:`Modes` of the velocities ``w`` (at rest: static levels at t)."""
        signs = np.sign(w)
        fr = self.friction
        # sgn(w) kc is the same while no joint changes sign: kept for the substeps
        kin = fr.kinetic(signs, w, fr.kc) if fr.sign_only else None
        kin = None if kin is None else (kin[0], kin[1])
        if np.count_nonzero(signs) == signs.size:
            return signs, kin, None
        rest = signs == 0.0
        # which runs to patch: a joint at rest (a = 0), a joint sliding alone (r / M_ii)
        alone = rest[::-1] & ~rest
        static = fr.static_level(t, None) if fr.constant else None
        return signs, kin, (rest[0], rest[1], np.flatnonzero(rest[0]), np.flatnonzero(alone[0]),
                            np.flatnonzero(rest[1]), np.flatnonzero(alone[1]), static)

    def _accelerations(self, x0: np.ndarray, x1: np.ndarray, v0: np.ndarray, v1: np.ndarray,
                       tau: np.ndarray, f0: np.ndarray, f1: np.ndarray, rest: tuple | None,
                       out: np.ndarray) -> tuple:
        """
        Write M^-1 (tau - b - F) into ``out`` (2, runs), joints at rest held (a = 0).

        Return (M12, tau0 - b1, tau1 - b2) for the stick/slip test.
        """
        m11, m12, k22, b1, b2 = arm_terms(self.arm, x0, x1, v0, v1)
        d0 = tau[0] - b1
        d1 = tau[1] - b2
        r0 = d0 - f0
        r1 = d1 - f1
        det = m11 * k22 - m12 * m12
        a0, a1 = out[0], out[1]
        np.divide(k22 * r0 - m12 * r1, det, a0)
        np.divide(m11 * r1 - m12 * r0, det, a1)
        if rest is not None:          # one joint sliding: r / its M_ii; at rest: 0
            rest0, alone0, rest1, alone1 = rest[2:6]
            if alone0.size:
                a0[alone0] = r0[alone0] / m11[alone0]
            if alone1.size:
                a1[alone1] = r1[alone1] / k22[alone1]
            a0[rest0] = 0.0
            a1[rest1] = 0.0
        return m12, d0, d1

    @staticmethod
    def _breaks_away(acc: np.ndarray, terms: tuple, static: np.ndarray, rest: tuple) -> bool:
        """Return whether a joint at rest breaks away (the stick/slip test's first pass)."""
        m12, d0, d1 = terms
        # the force that holds joint i at rest: tau_i - b_i - M_ij a_j (its own a_i = 0);
        # |held| > static is the test's excess |held| - static > 0
        if rest[2].size and np.count_nonzero(
                rest[0] & (np.abs(d0 - m12 * acc[1]) > static[0])):
            return True
        return bool(rest[4].size) and bool(
            np.count_nonzero(rest[1] & (np.abs(d1 - m12 * acc[0]) > static[1])))

    def substep(self, th: np.ndarray, w: np.ndarray, modes: Modes, tau: np.ndarray,
                t_mid: float, h: float) -> tuple[np.ndarray, np.ndarray] | None:
        """
        Return ``(th1, w1)`` after ``h`` seconds, or None on an event.

        ``modes`` = :meth:`modes` of ``w``.  The events (a breakaway, a joint that stops or
        reverses) return None: the caller takes the general substep from ``th``, ``w``,
        which locates them.  ``t_mid`` is the substep's midpoint time (kc(t) taken there).
        ``th1``, ``w1`` are the rows of one (4, runs) array, as ``th``, ``w`` may be.
        """
        signs, kin, rest = modes
        fr = self.friction
        if h != self._h:
            self._h, self._step, self._half = h, scalar(h), scalar(0.5 * h)
        state = th.base
        if state is None or state is not w.base or state.shape[0] != 4:
            state = np.concatenate((th, w))
        # the state (th, w) and its rates (w, a): both RK2 updates in one call each
        rates = np.empty_like(state)
        rates[:2] = w
        if kin is None:
            levels = fr.level(t_mid, th)
            f = fr.kinetic(signs, w, levels)
            f0, f1 = f[0], f[1]
        else:
            f0, f1 = kin
        terms = self._accelerations(th[0], th[1], w[0], w[1], tau, f0, f1, rest, rates[2:])
        if rest is not None and self._breaks_away(
                rates[2:], terms, fr.static_level(t_mid, th) if rest[6] is None else rest[6],
                rest):
            return None
        mid = state + self._half * rates                # (th + h/2 w, w + h/2 a0)
        rates = np.empty_like(state)
        rates[:2] = mid[2:]
        if kin is None:
            f = fr.kinetic(signs, mid[2:], levels)
            f0, f1 = f[0], f[1]
        self._accelerations(mid[0], mid[1], mid[2], mid[3], tau, f0, f1, rest, rates[2:])
        end = state + self._step * rates                # (th + h wm, w + h a1)
        if np.count_nonzero(np.sign(end[2:]) != signs):
            return None
        return end[:2], end[2:]
