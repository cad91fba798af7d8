r"""
The two-link arm's plant step for many runs, compiled with numba when it is installed.

:func:`arm_steps` is :class:`sim_plant.models.Plant`'s step for the arm (``substeps``
midpoint substeps, each restarted at the earliest located velocity reversal, the exact
stick/slip test at every start) written as scalar loops over the runs: the same float
operations in the same order as the scalar plant (``ArmDynamics.terms``,
``Plant._modes``, ``Plant._rk2``, ``FrictionModel.level`` / ``kinetic``), so each run is
the scalar plant's to the bit.  The numpy batch plant costs one interpreter call per array
operation (about 80 a substep at 100 runs); this is one call a control step.
:func:`sim_plant.arm_scalar_step.scalar_arm_step` runs it for one scalar Plant.

numba is optional (``pip install numba``, :mod:`adaptive_friction_ros.core.compiled`):
without it :class:`sim_plant.batch_substep.BatchSubstepPlant` keeps its numpy substeps.
That class imports this module when it steps an arm (so numba is imported then).  The
first call compiles (seconds; cached under ``__pycache__`` for the next process).

Friction laws by code (:data:`LAWS`): 0 constant, 1 time-periodic, 2 position-periodic.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core import compiled
from adaptive_friction_ros.core.compiled import jit, UnavailableError
import numpy as np

__all__ = ['arm_steps', 'kernel_arguments', 'LAWS']

#: friction law name -> the code :func:`arm_steps` takes
LAWS = {'constant': 0, 'time_periodic': 1, 'position_periodic': 2}

_MAX_EVENTS = 8

# The helpers take floats (and tuples of them), not arrays, and are not inlined, except
# the two that read the harmonics array (see core.compiled.jit).


@jit
def _sgn(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@jit(inline=True)
def _level(law, kc, t, x, fr, harmonics, r):
    """FrictionModel.level: kc (the joint's constant part) at time t (s) and position x."""
    if law == 1:
        a = fr[7] if t <= fr[9] else fr[8]
        return kc + a * math.sin(fr[10] * t)
    if law == 2:
        w = 2.0 * math.pi * x / fr[11]
        for j in range(harmonics.shape[0]):
            kc += harmonics[j, r] * math.sin((j + 1) * w)
    return kc


@jit
def _kinetic(sign, v, level, visc, excess, vs):
    """FrictionModel.kinetic: the force of a joint moving with ``sign`` at ``v``."""
    f = sign * level + visc * v
    if excess:
        f += sign * excess * math.exp(-(v / vs) ** 2)
    return f


@jit
def _terms(k, x0, x1, v0, v1):
    """ArmDynamics.terms: (M11, M12, M22, b1, b2) at (x, v); ``k`` the arm's constants."""
    k22, k12, k11, k11c, kh, kg2, kg1 = k
    c2 = math.cos(x1)
    m12 = k22 + k12 * c2
    m11 = k22 + k11c * c2 + k11
    h = kh * math.sin(x1)
    g2 = kg2 * math.cos(x0 + x1)
    b1 = -h * v1 * v1 - 2.0 * h * v0 * v1 + g2 + kg1 * math.cos(x0)
    b2 = h * v0 * v0 + g2
    return m11, m12, k22, b1, b2


@jit
def _accelerations(m11, m12, m22, b1, b2, tau0, tau1, mode0, mode1, f0, f1):
    """Plant._arm_accelerations: stuck joints (mode 0) held, f_i the kinetic forces."""
    r0 = tau0 - b1 - (f0 if mode0 else 0.0)
    r1 = tau1 - b2 - (f1 if mode1 else 0.0)
    if mode0 and mode1:
        det = m11 * m22 - m12 * m12
        return (m22 * r0 - m12 * r1) / det, (m11 * r1 - m12 * r0) / det
    if mode0:
        return r0 / m11, 0.0
    if mode1:
        return 0.0, r1 / m22
    return 0.0, 0.0


@jit
def _forces(mode0, mode1, w0, w1, lev0, lev1, fr):
    """Return the kinetic friction of the sliding joints (0 for a held one)."""
    f0 = _kinetic(mode0, w0, lev0, fr[2], fr[4], fr[6]) if mode0 else 0.0
    f1 = _kinetic(mode1, w1, lev1, fr[3], fr[5], fr[6]) if mode1 else 0.0
    return f0, f1


@jit
def _direction_bit(joint, direction):
    """Return the bit of (joint, sgn(direction)) in _modes' ``undone``: 2 joint + (d < 0)."""
    return 1 << (2 * joint + (1 if direction < 0.0 else 0))


@jit
def _worse(joint, held, static, undone, worst, worst_excess, worst_force):
    """
    Return (worst, excess, force) after a stuck joint holding ``held`` is compared.

    The joint is the new worst when its excess |held| - static is the largest so far
    (> 0) and it was not held again in held's direction (``undone``).
    """
    excess = abs(held) - static
    blocked = held != 0.0 and (undone & _direction_bit(joint, held)) != 0
    if excess > worst_excess and not blocked:
        return joint, excess, held
    return worst, worst_excess, worst_force


@jit
def _modes(k, th0, th1, w0, w1, tau0, tau1, lev0, lev1, fr):
    """
    Plant._modes for the arm: the motion signs (mode0, mode1), 0 for a joint left stuck.

    ``first``, ``second`` are the scalar test's list of joints set sliding, in order (-1:
    none); ``undone`` its (joint, direction) pairs held again, a bit each
    (:func:`_direction_bit`).  Scalars, not lists: nothing is allocated per call.
    """
    mode0, mode1 = _sgn(w0), _sgn(w1)
    if mode0 != 0.0 and mode1 != 0.0:             # both slide: nothing to test
        return mode0, mode1
    m11, m12, m22, b1, b2 = _terms(k, th0, th1, w0, w1)
    stat0, stat1 = lev0 + fr[4], lev1 + fr[5]     # the static levels kc + excess
    first, second = -1, -1
    undone = 0
    for _ in range(11):
        if mode0 != 0.0 and mode1 != 0.0 and first < 0:
            return mode0, mode1
        f0, f1 = _forces(mode0, mode1, w0, w1, lev0, lev1, fr)
        a0, a1 = _accelerations(m11, m12, m22, b1, b2, tau0, tau1, mode0, mode1, f0, f1)
        # a joint set sliding that accelerates against its direction: held again
        wrong = -1
        for j in (first, second):
            if j == 0 and a0 * mode0 < 0.0 or j == 1 and a1 * mode1 < 0.0:
                wrong = j
                break
        if wrong >= 0:
            if wrong == 0:
                undone |= _direction_bit(0, mode0)
                mode0 = 0.0
            else:
                undone |= _direction_bit(1, mode1)
                mode1 = 0.0
            if first == wrong:
                first, second = second, -1
            else:
                second = -1
            continue
        worst, worst_excess, worst_force = -1, 0.0, 0.0
        if mode0 == 0.0:
            held = tau0 - b1 - (0.0 + m11 * a0 + m12 * a1)
            worst, worst_excess, worst_force = _worse(0, held, stat0, undone, worst,
                                                      worst_excess, worst_force)
        if mode1 == 0.0:
            held = tau1 - b2 - (0.0 + m12 * a0 + m22 * a1)
            worst, worst_excess, worst_force = _worse(1, held, stat1, undone, worst,
                                                      worst_excess, worst_force)
        if worst < 0:
            return mode0, mode1
        if worst == 0:
            mode0 = _sgn(worst_force)
        else:
            mode1 = _sgn(worst_force)
        if first < 0:
            first = worst
        else:
            second = worst
    return mode0, mode1


@jit
def _stage(k, x0, x1, v0, v1, tau0, tau1, mode0, mode1, lev0, lev1, fr):
    """Return the accelerations at (x, v) with kc levels lev (Plant._accelerations)."""
    m11, m12, m22, b1, b2 = _terms(k, x0, x1, v0, v1)
    f0, f1 = _forces(mode0, mode1, v0, v1, lev0, lev1, fr)
    return _accelerations(m11, m12, m22, b1, b2, tau0, tau1, mode0, mode1, f0, f1)


@jit(inline=True)
def _midpoint(k, th0, th1, w0, w1, tau0, tau1, mode0, mode1, lev0, lev1, h, t_mid, law, fr,
              harmonics, r):
    """Plant._rk2: one midpoint step of h seconds, levels kc at (t_mid, th)."""
    a0, a1 = _stage(k, th0, th1, w0, w1, tau0, tau1, mode0, mode1, lev0, lev1, fr)
    wm0 = w0 + 0.5 * h * a0
    wm1 = w1 + 0.5 * h * a1
    thm0 = th0 + 0.5 * h * w0
    thm1 = th1 + 0.5 * h * w1
    if law == 2:                                   # kc(x) at the midpoint angles
        lev0 = _level(law, fr[0], t_mid, thm0, fr, harmonics, r)
        lev1 = _level(law, fr[1], t_mid, thm1, fr, harmonics, r)
    a0, a1 = _stage(k, thm0, thm1, wm0, wm1, tau0, tau1, mode0, mode1, lev0, lev1, fr)
    return (th0 + h * wm0, th1 + h * wm1, w0 + h * a0 if mode0 else 0.0,
            w1 + h * a1 if mode1 else 0.0)


@jit
def _arm_steps(th, w, tau, t0, h, substeps, law, arm, kc, visc, excess, vs, amp0, amp1,
               switch, omega, harmonics, period):
    for r in range(th.shape[1]):
        k = (arm[0, r], arm[1, r], arm[2, r], arm[3, r], arm[4, r], arm[5, r], arm[6, r])
        # kc0, kc1, viscous0, viscous1, excess0, excess1, vs, amp0, amp1, switch, omega,
        # period: the run's friction
        fr = (kc[0, r], kc[1, r], visc[0, r], visc[1, r], excess[0, r], excess[1, r], vs[r],
              amp0[r], amp1[r], switch[r], omega[r], period[r])
        th0, th1, w0, w1 = th[0, r], th[1, r], w[0, r], w[1, r]
        tau0, tau1 = tau[0, r], tau[1, r]
        for j in range(substeps):
            t = t0 + j * h
            remaining = h
            for _ in range(_MAX_EVENTS):                # Plant._substep
                tm = t + (h - remaining) + 0.5 * remaining
                lev0 = _level(law, fr[0], tm, th0, fr, harmonics, r)
                lev1 = _level(law, fr[1], tm, th1, fr, harmonics, r)
                mode0, mode1 = _modes(k, th0, th1, w0, w1, tau0, tau1, lev0, lev1, fr)
                n0, n1, m0, m1 = _midpoint(k, th0, th1, w0, w1, tau0, tau1, mode0, mode1,
                                           lev0, lev1, remaining, tm, law, fr, harmonics, r)
                # the earliest reversal of a moving joint inside (the first joint on ties)
                frac, hit = 1.0, -1
                if mode0 and m0 * mode0 < 0.0:
                    f = w0 / (w0 - m0) if w0 != m0 else 0.0
                    if f < frac:
                        frac, hit = f, 0
                if mode1 and m1 * mode1 < 0.0:
                    f = w1 / (w1 - m1) if w1 != m1 else 0.0
                    if f < frac:
                        frac, hit = f, 1
                if hit < 0:
                    th0, th1, w0, w1 = n0, n1, m0, m1
                    break
                dt_hit = frac * remaining
                if dt_hit > 0.0:
                    th0, th1, w0, w1 = _midpoint(k, th0, th1, w0, w1, tau0, tau1, mode0,
                                                 mode1, lev0, lev1, dt_hit, tm, law, fr,
                                                 harmonics, r)
                if hit == 0:
                    w0 = 0.0
                else:
                    w1 = 0.0
                remaining -= dt_hit
                if remaining <= 0.0:
                    break
        th[0, r], th[1, r], w[0, r], w[1, r] = th0, th1, w0, w1


def _rows(values, runs: int) -> np.ndarray:
    """Return ``values`` (one float or (runs,) row each) as a C-contiguous (len, runs) array."""
    out = np.empty((len(values), runs))
    for i, value in enumerate(values):
        out[i] = value
    return out


def kernel_arguments(*, law: str, arm, kc, viscous, excess, vs, amp0, amp1, switch, omega,
                     harmonics, period, runs: int) -> tuple:
    """
    Return the plant's constants as :func:`arm_steps` takes them, for ``runs`` runs.

    ``arm``: the seven constants of :func:`~adaptive_friction_ros.core.batch_dynamics.
    arm_constants`; ``kc``, ``viscous``, ``excess``: a value per joint; ``harmonics``: a
    value per harmonic; ``vs``, ``amp0``, ``amp1``, ``switch``, ``omega``, ``period``: one
    value.  Every value is a float (one plant) or a (runs,) row (the batch's runs).
    """
    one = [_rows([value], runs)[0] for value in (vs, amp0, amp1, switch, omega)]
    return (LAWS[law], _rows(arm, runs), _rows(kc, runs), _rows(viscous, runs),
            _rows(excess, runs), *one, _rows(harmonics, runs), _rows([period], runs)[0])


def arm_steps(th: np.ndarray, w: np.ndarray, tau: np.ndarray, t0: float, h: float,
              substeps: int, arguments: tuple) -> None:
    """
    Advance ``runs`` arms ``substeps`` substeps of ``h`` s from ``t0`` (s), in place.

    ``th``, ``w`` (2, runs) are the angles (rad) and velocities (rad/s), overwritten;
    ``tau`` (2, runs) the applied (saturated) torques (N m), held; all C-contiguous
    float64.  ``arguments``: the plant's constants, from :func:`kernel_arguments`.
    """
    if not compiled.AVAILABLE:
        raise UnavailableError('the compiled arm step')
    _arm_steps(th, w, tau, float(t0), float(h), int(substeps), *arguments)
