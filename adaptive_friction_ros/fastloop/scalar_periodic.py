r"""
The periodic adaptive law for one joint in plain floats (``PeriodicAdaptiveLaw.update``).

:math:`\hat k(t) = \hat k(t - T) - P s(t) E(t)` on the time grid :math:`t_n = n T / N`,
exactly as :class:`~adaptive_friction_ros.core.periodic_laws.PeriodicAdaptiveLaw` computes
it (same operations, same order, so the same bits): the memory lists of the law object are
updated in place, the scalar state (last grid index, previous sample, s E) is carried in
floats and written back by ``store()``.
"""

from __future__ import annotations

import math
from typing import Callable

from adaptive_friction_ros.core.periodic_laws import _ON_GRID, PeriodicAdaptiveLaw
from adaptive_friction_ros.fastloop.scalar_laws import plain, section4_terms

__all__ = ['periodic_step']


def periodic_step(est: PeriodicAdaptiveLaw) -> tuple[Callable[..., float],
                                                     Callable[[], None]] | None:
    """Return ``(khat(t, dt, x, v, u, xd, vd, ad), store)`` for a one-joint periodic law."""
    if not plain(est, (PeriodicAdaptiveLaw,), 'update') or est.n != 1 or est._restart:
        return None
    size, width = est._grid
    mem, prev = est._mem[0], est._prev[0]
    gain, lim, hi = est.gain, est.effort_limit[0], est.khat_max[0]
    terms = section4_terms(est)
    filtered = est.filtered and size > 2
    projected = est.projected
    floor = math.floor
    # state: last grid index written, previous sample time, its s E; s, held, push, khat
    st = [est._last, est._t_prev, est._se_prev[0], est.direction[0], est.held[0],
          getattr(est, '_push', [0.0])[0], est.khat[0]]

    def clip(value: float) -> float:
        if projected:
            return 0.0 if value < 0.0 else (hi if value > hi else value)
        return value

    def recall(n: int, last: int | None) -> float:
        c = n % size
        return prev[c] if last is not None and n <= last else mem[c]

    def recalled(n: int, last: int | None) -> float:
        if filtered:
            return (0.25 * recall(n - 1, last) + 0.5 * recall(n, last)
                    + 0.25 * recall(n + 1, last))
        return recall(n, last)

    def at(g: int, phi: float, last: int | None) -> float:
        r = recalled(g, last)
        if phi:
            r = (1.0 - phi) * r + phi * recalled(g + 1, last)
        return r

    def update(t: float, dt: float, x: float, v: float, u: float, xd: float, vd: float,
               ad: float) -> float:
        held, error, push, s = terms(x, v, u, xd, vd, ad)
        se = s * error
        q = t / width
        g = round(q)
        on_grid = abs(q - g) <= _ON_GRID
        last = st[0]
        if on_grid and last == g - 1 and not filtered and st[1] is not None:
            # the regular step: one new grid point g, on the sample, recalling mem[g mod N]
            c = g % size
            r = mem[c]
            if se and lim > 0.0 and abs((r - gain * se) * s + push) > lim:
                held = True
                se = 0.0
            value = clip(r - gain * se) if projected else r - gain * se
            prev[c] = r
            mem[c] = value
            st[0], st[1], st[2], st[3], st[4], st[5], st[6] = g, t, se, s, held, push, value
            return value
        if not on_grid:
            g = floor(q)
        t_prev, se_prev = st[1], st[2]
        first = g if last is None else max(last + 1, g - size + 1)
        phi = 0.0 if on_grid else q - g
        if se and lim > 0.0 and abs((at(g, phi, last) - gain * se) * s + push) > lim:
            held = True              # anti-windup: no update that saturates the command
            se = 0.0
        for n in range(first, g + 1):
            on_sample = n == g and on_grid or t_prev is None
            if on_sample:
                inc = se
            else:
                theta = min(max((n * width - t_prev) / (t - t_prev), 0.0), 1.0)
                inc = (1.0 - theta) * se_prev + theta * se
            c = n % size
            value = clip(recalled(n, last) - gain * inc)
            prev[c] = mem[c]
            mem[c] = value
            last = n
        if on_grid and first <= g:
            khat = mem[g % size]
        else:
            khat = clip(at(g, phi, last) - gain * se)
        st[0], st[1], st[2], st[3], st[4], st[5], st[6] = last, t, se, s, held, push, khat
        return khat

    def store() -> None:
        est._last, est._t_prev, est._se_prev = st[0], st[1], [st[2]]
        est.direction, est.held, est._push, est.khat = [st[3]], [st[4]], [st[5]], [st[6]]
    return update, store
