r"""
The one-joint single-mass plant step in plain floats: :class:`~sim_plant.models.Plant`'s.

:func:`scalar_mass_step` returns a function ``step(x, v, u, t_ns) -> (x, v, applied)``
that advances one control period of a one-joint :class:`~sim_plant.models.Plant` on
:class:`~adaptive_friction_ros.core.dynamics.MassDynamics` with the command ``u`` held
(N), from position ``x`` (m) and velocity ``v`` (m/s) at time ``t_ns`` (integer ns).  It
performs the same floating-point operations in the same order as ``Plant.step`` (the
closed-form Coulomb step, or ``substeps`` midpoint substeps with located zero crossings and
the exact stick/slip test :math:`|u| \le k_c + f_s` at rest), so its results are the
plant's to the bit; it only drops the lists, the per-joint loops and the method calls that
the general n-joint plant needs.  :func:`scalar_level` gives kc(t, x) the same way, and
:func:`scalar_kc_column` kc over a run's times where it does not depend on x.
"""

from __future__ import annotations

import math
from typing import Callable

from adaptive_friction_ros.core.dynamics import MassDynamics
import numpy as np
from sim_plant.friction import FrictionModel
from sim_plant.models import _MAX_EVENTS, Plant

__all__ = ['ScalarPlantError', 'scalar_kc_column', 'scalar_level', 'scalar_mass_step',
           'covers']

Step = Callable[[float, float, float, int], tuple[float, float, float]]


class ScalarPlantError(ValueError):
    """The plant is not a one-joint single mass (see :func:`covers`)."""


def covers(plant: object) -> bool:
    """Return True for a bare one-joint :class:`Plant` on :class:`MassDynamics`."""
    return (type(plant) is Plant and not any(m in vars(plant) for m in ('step', 'true_kc'))
            and plant.n == 1 and isinstance(plant.dynamics, MassDynamics)
            and type(plant.friction) is FrictionModel)


def scalar_level(plant: Plant) -> Callable[[float, float], float]:
    """Return ``level(t, x)``: kc of the plant's joint at t (s) and position x (N)."""
    fr = plant.friction
    kc = fr.kc[0]
    if fr.law == 'time_periodic':
        a_early, a_late = fr.time_amplitudes
        switch, omega, sin = fr.time_switch, fr.time_omega, math.sin

        def level(t: float, x: float) -> float:
            return kc + (a_early if t <= switch else a_late) * sin(omega * t)
        return level
    if fr.law == 'position_periodic':
        return lambda t, x: fr.level(0, t, x)
    return lambda t, x: kc


def scalar_kc_column(plant: Plant, *,
                     compiled: bool = False) -> Callable[[np.ndarray], np.ndarray] | None:
    """
    Return ``column(t)``: the joint's kc (N) at the times ``t`` (s, an array), in one call.

    None where kc is taken step by step (:func:`scalar_level`): kc(x), and kc(t) unless
    ``compiled`` (:func:`sim_plant.mass_kernel.compiled_time_levels`, the same bits).
    """
    fr = plant.friction
    kc = fr.kc[0]
    if fr.constant:
        return lambda t: np.full(t.shape, kc)
    if fr.law != 'time_periodic' or not compiled:
        return None
    from sim_plant.mass_kernel import compiled_time_levels

    levels = compiled_time_levels()
    law = (kc, *fr.time_amplitudes, fr.time_switch, fr.time_omega)

    def column(t: np.ndarray) -> np.ndarray:
        out = np.empty_like(t)
        levels(t, out, *law)
        return out
    return column


def scalar_mass_step(plant: Plant, dt_ns: int, *, compiled: bool = False) -> Step:
    """
    Return the plain-float step of ``plant`` for periods of ``dt_ns`` ns (see above).

    ``compiled``: kc(t)'s moving substeps compiled by numba
    (:func:`sim_plant.mass_kernel.compiled_moving_substeps`, the same bits; raises
    ``UnavailableError`` without numba); the other laws are not compiled.
    """
    if not covers(plant):
        raise ScalarPlantError('scalar_mass_step needs a one-joint single-mass Plant')
    m = plant.dynamics.mass
    lim = plant.effort_limit[0]
    dt = dt_ns / 1_000_000_000
    if plant._closed_form:
        return _closed_form(m, plant.friction.kc[0], lim, dt)
    return _substepped(plant, m, lim, dt, compiled)


def _closed_form(m: float, kc: float, lim: float, dt0: float) -> Step:
    """Plant._coulomb_step: piecewise-constant acceleration, stop located in the step."""
    def step(x: float, v: float, u: float, t_ns: int) -> tuple[float, float, float]:
        if lim > 0.0 and abs(u) > lim:
            u = lim if u > 0.0 else -lim
        dt = dt0
        if v != 0.0:
            a = (u - (kc if v > 0.0 else -kc)) / m
            if a / v >= 0.0 or -v / a > dt:
                return x + v * dt + 0.5 * a * dt * dt, v + a * dt, u
            t_stop = -v / a
            x += 0.5 * v * t_stop
            dt -= t_stop
        if abs(u) <= kc or dt <= 0.0:
            return x, 0.0, u
        a = (u - (kc if u > 0.0 else -kc)) / m
        return x + 0.5 * a * dt * dt, a * dt, u
    return step


def _substepped(plant: Plant, m: float, lim: float, dt: float, compiled: bool) -> Step:
    """Plant._substep for n = 1: midpoint substeps restarted at a located reversal."""
    fr = plant.friction
    level = scalar_level(plant)
    kc_of_x = fr.depends_on_position
    b, exc, vs = fr.viscous[0], fr.excess[0], fr.vs
    substeps = plant.substeps
    h = dt / substeps
    exp = math.exp

    def kinetic(mode: float, w: float, lev: float) -> float:
        f = mode * lev + b * w
        if exc:
            f += mode * exc * exp(-(w / vs) ** 2)
        return f

    def rk2(th: float, w: float, tau: float, mode: float, lev: float, hh: float,
            tm: float) -> tuple[float, float]:
        if not mode:
            return th + hh * (w + 0.5 * hh * 0.0), 0.0
        a0 = (tau - kinetic(mode, w, lev)) / m
        wm = w + 0.5 * hh * a0
        thm = th + 0.5 * hh * w
        if kc_of_x:
            lev = level(tm, thm)
        a1 = (tau - kinetic(mode, wm, lev)) / m
        return th + hh * wm, w + hh * a1

    def mode_of(w: float, tau: float, lev: float) -> float:
        """Plant._modes for one joint: sgn(w), or the stick/slip test at rest."""
        if w > 0.0:
            return 1.0
        if w < 0.0:
            return -1.0
        if tau == 0.0 or not abs(tau) - (lev + exc) > 0.0:
            return 0.0          # no force breaks away nowhere (sgn 0: a negative kc(t))
        mode = 1.0 if tau > 0.0 else -1.0
        # a breakaway that would accelerate against its direction is held by static friction
        return 0.0 if (tau - kinetic(mode, w, lev)) / m * mode < 0.0 else mode

    def substep(th: float, w: float, u: float, t: float) -> tuple[float, float]:
        """One substep from t: Plant._substep's event loop for one joint."""
        remaining = h
        for _ in range(_MAX_EVENTS):
            tm = t + (h - remaining) + 0.5 * remaining
            lev = level(tm, th)
            mode = mode_of(w, u, lev)
            th1, w1 = rk2(th, w, u, mode, lev, remaining, tm)
            if not (mode and w1 * mode < 0.0):
                return th1, w1
            frac = w / (w - w1) if w != w1 else 0.0
            if not frac < 1.0:
                return th1, w1
            dt_hit = frac * remaining
            if dt_hit > 0.0:
                th, w = rk2(th, w, u, mode, lev, dt_hit, tm)
            w = 0.0
            remaining -= dt_hit
            if remaining <= 0.0:
                break
        return th, w

    # the moving substep inline (no stop, no reversal): kc constant or kc(t), no Stribeck
    # term; Plant._substep's first pass with remaining = h has tm = t + 0.0 + h / 2
    if kc_of_x or exc or fr.law not in ('constant', 'time_periodic'):
        inline = None
    elif fr.law == 'time_periodic' and not b:
        return _time_periodic(fr, m, lim, h, substeps, substep, compiled)
    else:
        inline = level
    half_h = 0.5 * h
    offsets = [j * h for j in range(substeps)]    # t = t0 + j h, as Plant.step takes it

    def step(x: float, v: float, u: float, t_ns: int) -> tuple[float, float, float]:
        if lim > 0.0 and abs(u) > lim:
            u = lim if u > 0.0 else -lim
        t0 = t_ns / 1_000_000_000
        th, w = x, v
        for jh in offsets:
            t = t0 + jh
            if inline and w != 0.0:
                f = inline(t + half_h, th)
                if w < 0.0:
                    f = -f
                wm = w + half_h * ((u - (f + b * w)) / m)
                w1 = w + h * ((u - (f + b * wm)) / m)
                if not (w1 < 0.0 if w > 0.0 else w1 > 0.0):     # no reversal
                    th, w = th + h * wm, w1
                    continue
            th, w = substep(th, w, u, t)
        return th, w, u
    return step


def _time_periodic(fr: object, m: float, lim: float, h: float, substeps: int,
                   substep: Callable[[float, float, float, float], tuple[float, float]],
                   compiled: bool) -> Step:
    r"""
    Return the step for kc(t) = kc + a sin(omega t) without a viscous term.

    The moving substeps are :func:`sim_plant.mass_kernel.moving_substeps` (compiled with
    ``compiled``): :math:`a = (u - k_c(t_m) s) / m` at the midpoint time :math:`t_m`,
    :math:`w_1 = w + h a`, :math:`\theta_1 = \theta + h (w + a h / 2)` (b w = +-0 changes no
    bit of a moving joint's result); a reversal or a joint at rest goes through the full
    event loop ``substep``, and the moving substeps resume after it.
    """
    from sim_plant import mass_kernel

    moving = mass_kernel.compiled_moving_substeps() if compiled else \
        mass_kernel.moving_substeps
    law = (fr.kc[0], *fr.time_amplitudes, fr.time_switch, fr.time_omega, m)
    offsets = [j * h for j in range(substeps)]

    def step(x: float, v: float, u: float, t_ns: int) -> tuple[float, float, float]:
        if lim > 0.0 and abs(u) > lim:
            u = lim if u > 0.0 else -lim
        t0 = t_ns / 1_000_000_000
        th, w, j = moving(x, v, u, t0, 0, h, substeps, *law)
        while j < substeps:
            th, w = substep(th, w, u, t0 + offsets[j])
            th, w, j = moving(th, w, u, t0, j + 1, h, substeps, *law)
        return th, w, u
    return step
