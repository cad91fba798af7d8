"""
The fused one-joint closed loop: plant, reference, estimator and controller in plain floats.

:func:`scalar_loop` returns a :class:`ScalarLoop` for a
:class:`~adaptive_friction_ros.simulator.ClosedLoop` whose four objects it covers, else
None (the caller then runs the general n-joint loop).  Covered: a bare one-joint single mass
(:func:`sim_plant.scalar_mass.covers`: no sensor model, no reordering; any friction law),
a one-joint reference, the feedback-linearization or sliding-surface controller with an
exact sensor, and the scalar Lyapunov estimator (no dead zone, exact velocity), the fixed
estimate, the gradient law or the periodic law.  One step is the lockstep step of
``ClosedLoop.run``::

    ref k = ref(t_k);  khat k = est(t_k, dt_k, x_k, v_k, u_applied, ref k)
    u k = ctrl(x_k, v_k, ref k, khat k);  (x, v, u_applied) = plant(x_k, v_k, u_k, t_k)

with every factor computed as the objects compute it, so the trace is the general loop's to
the bit; the rows go into ``array('d')`` columns (one float append per field, no per-step
lists or tuples).  At the end the state is
written back into the objects, which continue from it.
"""

from __future__ import annotations

from array import array
from typing import Any, Callable

from adaptive_friction_ros.fastloop.scalar_laws import controller_step, estimator_step, \
    reference_step
from adaptive_friction_ros.fastloop.scalar_periodic import periodic_step
import numpy as np
from sim_plant import scalar_mass

__all__ = ['ScalarLoop', 'scalar_loop']

Progress = Callable[[int, int], None]
#: the Trace fields, in the order the loop unpacks their appends (t is computed after)
_COLUMNS = ('x', 'v', 'xd', 'vd', 'ad', 'khat', 'kc', 'u')


class ScalarLoop:
    """The fused loop of one covered ClosedLoop (build it with :func:`scalar_loop`)."""

    def __init__(self, loop: Any, parts: tuple) -> None:
        self.loop = loop
        self.parts = parts

    def run(self, steps: int, *, progress: Progress | None = None) -> dict[str, np.ndarray]:
        """Run ``steps`` steps; return the columns (``t`` and the Trace FIELDS), 1-D arrays."""
        loop = self.loop
        plant = loop.plant
        ref, (est, est_store), (ctrl, ctrl_store), step, level, kc_column = self.parts
        dt_ns, last_ns, t_ns = loop.dt_ns, loop._last_ns, plant.t_ns
        x, v, ua = plant.x[0], plant.v[0], plant.u_applied[0]
        t_first = t_ns
        cols = {name: array('d') for name in _COLUMNS}
        ax, av, axd, avd, aad, akh, akc, au = (cols[n].append for n in _COLUMNS)
        every = max(1, steps // 20)
        report = progress is not None
        varying = kc_column is None       # else the kc column is filled once, at the end
        # dt = seconds(t_k - t_{k-1}): as ClosedLoop.run takes it at the first step, then
        # seconds(dt_ns) (integer ns: every later difference is dt_ns exactly)
        dt = 0.0 if last_ns is None else (t_ns - last_ns) / 1_000_000_000
        dt_s = dt_ns / 1_000_000_000
        for k in range(steps):
            t = t_ns / 1_000_000_000
            last_ns = t_ns
            xd, vd, ad = ref(t)
            khat = est(t, dt, x, v, ua, xd, vd, ad)
            dt = dt_s
            u = ctrl(x, v, xd, vd, ad, khat)
            ax(x)
            av(v)
            axd(xd)
            avd(vd)
            aad(ad)
            akh(khat)
            if varying:
                akc(level(t, x))
            au(u)
            x, v, ua = step(x, v, u, t_ns)
            t_ns += dt_ns
            if report and (k % every == 0 or k == steps - 1):
                progress(k + 1, steps)
        loop._last_ns = last_ns
        plant.x, plant.v, plant.t_ns, plant.u_applied = [x], [v], t_ns, [ua]
        if steps:
            lim, u_last = plant.effort_limit[0], cols['u'][-1]
            plant.saturated = lim > 0.0 and abs(u_last) > lim
        est_store()
        ctrl_store()
        out = {name: np.frombuffer(col, dtype=float) for name, col in cols.items()}
        # t_k = seconds(t_0 + k dt_ns): integer ns below 2**53 divide to the same double
        out['t'] = (t_first + np.arange(steps, dtype=np.int64) * dt_ns) / 1_000_000_000
        if not varying:
            out['kc'] = kc_column(out['t'])
        return out


def scalar_loop(loop: Any, *, compiled: bool = False) -> ScalarLoop | None:
    """
    Return the fused loop of ``loop`` (a ClosedLoop) when it covers its objects, else None.

    ``compiled``: the plant's kc(t) substeps and kc column compiled (``scalar_mass_step``'s
    and ``scalar_kc_column``'s option).
    """
    if not scalar_mass.covers(loop.plant):
        return None
    ref = reference_step(loop.reference)
    est = estimator_step(loop.estimator) or periodic_step(loop.estimator)
    ctrl = controller_step(loop.controller)
    if ref is None or est is None or ctrl is None:
        return None
    step = scalar_mass.scalar_mass_step(loop.plant, loop.dt_ns, compiled=compiled)
    return ScalarLoop(loop, (ref, est, ctrl, step, scalar_mass.scalar_level(loop.plant),
                             scalar_mass.scalar_kc_column(loop.plant, compiled=compiled)))
