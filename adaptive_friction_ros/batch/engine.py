"""
The batch closed loop: N runs of one structure stepped at once, in the lockstep order.

One step, for every run at once (the order of :class:`adaptive_friction_ros.simulator.
ClosedLoop`)::

    ref k   = reference sample at t_k                (computed a block of steps at a time)
    khat k  = estimator.update(t_k, dt, x, v, u_applied, ref)
    u k     = controller.compute(x, v, ref, khat)
    plant.step(u_k, dt)

:func:`run_group` runs one group (one :func:`~adaptive_friction_ros.batch.groups.batch_key`)
and returns a :class:`BatchRun` (arrays ``(steps, runs, joints)``); ``BatchRun.trace(i)`` is
run i as a :class:`~adaptive_friction_ros.core.trace.Trace`, equal to ``simulate`` of the
same scenario to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

from adaptive_friction_ros.batch.groups import build_group
from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.trace import Trace
import numpy as np

__all__ = ['BatchRun', 'run_group', 'RECORDED']

Progress = Callable[[int, int], None]

#: The per-step arrays a batch run keeps (the reference and kc are kept per block / run).
RECORDED = ('x', 'v', 'khat', 'u')

#: Steps of reference computed at once.
_BLOCK = 500


@dataclass
class BatchRun:
    """The arrays of a group's runs: ``t`` (steps,), the rest (steps, runs, joints)."""

    scenarios: list[Scenario]
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    khat: np.ndarray
    u: np.ndarray
    xd: np.ndarray
    vd: np.ndarray
    ad: np.ndarray
    kc: np.ndarray          # (runs, joints) when constant, else (steps, runs, joints)

    def trace(self, i: int) -> Trace:
        """Return run ``i`` as a Trace (its labels those of the core objects)."""
        scn = self.scenarios[i]
        p = scn.params
        meta = {'estimator': make_estimator(p['estimator']).label,
                'controller': make_controller(p['controller']).label,
                'reference': p['reference'], 'source': 'offline', 'mode': 'offline',
                'engine': 'batch'}
        arrays = {name: np.ascontiguousarray(getattr(self, name)[:, i, :])
                  for name in ('x', 'v', 'xd', 'vd', 'ad', 'khat', 'u')}
        kc = (np.ascontiguousarray(self.kc[:, i, :]) if self.kc.ndim == 3 else
              np.broadcast_to(self.kc[i], arrays['x'].shape).copy())
        return Trace(scenario=scn.name, joints=scn.joints, dt=seconds(scn.dt_ns), t=self.t,
                     kc=kc, meta=meta, **arrays)


def run_group(scenarios: Sequence[Scenario], *, progress: Progress | None = None,
              compiled: bool | None = None) -> BatchRun:
    """
    Run scenarios of one batch key together; return their arrays.

    ``compiled`` picks the plant's step (:func:`~adaptive_friction_ros.batch.groups.
    build_group`): the compiled one when numba is installed (None), numpy (False).
    """
    scenarios = list(scenarios)
    objects = build_group(scenarios, compiled=compiled)
    plant, reference = objects['plant'], objects['reference']
    estimator, controller = objects['estimator'], objects['controller']
    first = scenarios[0]
    steps, dt_ns = first.steps, first.dt_ns
    runs, n = len(scenarios), len(first.joints)
    t_ns = np.arange(steps, dtype=np.int64) * dt_ns
    t_all = t_ns / 1e9
    out = {name: np.empty((steps, runs, n)) for name in RECORDED + ('xd', 'vd', 'ad')}
    rx, rv, rk, ru = (out[name] for name in RECORDED)
    varying = not getattr(getattr(plant, 'friction', None), 'constant', True)
    kc = np.empty((steps, runs, n)) if varying else None
    every = max(1, steps // 20)
    # seconds(k dt_ns) and the step seconds(k dt_ns - (k - 1) dt_ns), the same floats
    times, step_s = t_all.tolist(), seconds(dt_ns)
    update, compute, advance = estimator.update, controller.compute, plant.step
    with np.errstate(all='ignore'):
        for start in range(0, steps, _BLOCK):
            stop = min(steps, start + _BLOCK)
            pos, vel, acc = reference.block(t_all[start:stop])
            out['xd'][start:stop], out['vd'][start:stop], out['ad'][start:stop] = \
                pos, vel, acc
            for k in range(start, stop):
                x, v = plant.x, plant.v
                j = k - start
                ref = (pos[j], vel[j], acc[j])
                khat = update(times[k], step_s if k else 0.0, x, v, plant.u_applied, ref)
                u = compute(x, v, ref, khat)
                rx[k] = x
                rv[k] = v
                rk[k] = khat
                ru[k] = u
                if varying:
                    kc[k] = plant.true_kc()
                advance(u, dt_ns)
                if progress is not None and (k % every == 0 or k == steps - 1):
                    progress(k + 1, steps)
    return BatchRun(scenarios=scenarios, t=t_all,
                    kc=kc if varying else plant.true_kc().copy(), **out)
