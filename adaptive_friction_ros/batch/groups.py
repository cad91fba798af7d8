"""
Which runs can be stepped together, and the batch objects of a group of runs.

Runs batch together when they share everything that is not a number: the step and length,
the joints, the models, the laws and shapes, the sign modes.  :func:`batch_key` returns
that structure (or None with :func:`fallback_reason` saying why the run is not batched:
it then runs through :func:`adaptive_friction_ros.simulator.simulate`);
:func:`build_group` builds the batch plant, reference, estimator and controller of runs
with one key, their numbers stacked into ``(runs, joints)`` arrays.
"""

from __future__ import annotations

from typing import Any, Sequence

from adaptive_friction_ros.batch.controller import BatchController
from adaptive_friction_ros.batch.estimator import BatchFixed, BatchLyapunov
from adaptive_friction_ros.batch.reference import BatchReference
from adaptive_friction_ros.core.scenarios import Scenario
import numpy as np
from sim_plant.batch_plant import BatchCoulombPlant
from sim_plant.sensor import is_exact

__all__ = ['batch_key', 'build_group', 'fallback_reason', 'GroupError']


class GroupError(ValueError):
    """Runs given to one group do not share one batch key."""


def fallback_reason(scenario: Scenario) -> str | None:
    """Return why ``scenario`` is not batched (a short phrase), or None when it is."""
    p = scenario.params
    plant, est, ctl = p['plant'], p['estimator'], p['controller']
    if plant['model'] != 'single_mass':
        return f'plant model {plant["model"]}'
    if plant['friction_law'] != 'constant':
        return f'friction law {plant["friction_law"]}'
    if any(plant['viscous']) or any(plant['stribeck_excess']):
        return 'viscous or Stribeck friction'
    if not is_exact(plant):
        return 'sensor model'
    if plant['joints'] != plant['command_joints']:
        return 'plant joints in another order'
    if est['law'] not in ('lyapunov', 'fixed'):
        return f'estimator law {est["law"]}'
    if est['law'] == 'lyapunov':
        if est['model'] != 'single_mass':
            return f'estimator model {est["model"]}'
        if any(est['v_eps']) or est['velocity_estimate'] != 'exact':
            return 'estimator dead zone or difference velocity'
    if ctl['law'] not in ('feedback_linearization', 'sliding_surface'):
        return f'control law {ctl["law"]}'
    if ctl['direction'] != 'measured' or any(ctl['v_eps']) or ctl['rest_push_min'] != 0.0:
        return 'controller direction for a real sensor'
    return None


def batch_key(scenario: Scenario) -> tuple | None:
    """Return the non-numeric structure of a batchable run, None when it falls back."""
    if fallback_reason(scenario) is not None:
        return None
    p = scenario.params
    est, ctl = p['estimator'], p['controller']
    lyap = est['law'] == 'lyapunov'
    return (scenario.dt_ns, scenario.steps, len(scenario.joints),
            tuple(p['reference']['shape']), est['law'],
            tuple(est['shape']) if lyap else (), est['sign_mode'] if lyap else '',
            est['stuck_learning'] if lyap else '', ctl['law'], ctl['sign_mode'],
            bool(ctl['compensate']))


def _stack(scenarios: Sequence[Scenario], section: str, key: str) -> np.ndarray:
    """Return ``params[section][key]`` of every run as a (runs, n) array (scalars broadcast)."""
    n = len(scenarios[0].joints)
    rows = []
    for scn in scenarios:
        value = scn.params[section][key]
        rows.append(list(value) if isinstance(value, list) else [value] * n)
    return np.asarray(rows, dtype=float)


def build_group(scenarios: Sequence[Scenario]) -> dict[str, Any]:
    """Return the batch plant, reference, estimator and controller of runs with one key."""
    keys = {batch_key(s) for s in scenarios}
    if len(keys) != 1 or None in keys:
        raise GroupError(f'runs of {len(keys)} batch structures given to one group')
    first = scenarios[0].params

    def arr(section: str, key: str) -> np.ndarray:
        return _stack(scenarios, section, key)

    plant = BatchCoulombPlant(mass=arr('plant', 'mass'), kc=arr('plant', 'kc'),
                              effort_limit=arr('plant', 'effort_limit'),
                              x0=arr('plant', 'initial_position'),
                              v0=arr('plant', 'initial_velocity'))
    reference = BatchReference(shapes=first['reference']['shape'],
                               amplitude=arr('reference', 'amplitude'),
                               period=arr('reference', 'period'),
                               offset=arr('reference', 'offset'))
    est = first['estimator']
    if est['law'] == 'lyapunov':
        estimator = BatchLyapunov(shapes=est['shape'], k=arr('estimator', 'k'),
                                  mu=arr('estimator', 'mu'), mass=arr('estimator', 'mass'),
                                  khat_initial=arr('estimator', 'khat_initial'),
                                  khat_max=arr('estimator', 'khat_max'),
                                  intent=est['sign_mode'] == 'intent',
                                  stuck_learning=est['stuck_learning'])
    else:
        estimator = BatchFixed(khat_initial=arr('estimator', 'khat_initial'),
                               khat_max=arr('estimator', 'khat_max'))
    ctl = first['controller']
    if ctl['law'] == 'feedback_linearization':
        gains = {'g1': arr('controller', 'g1'), 'g2': arr('controller', 'g2')}
    else:
        gains = {'alpha': arr('controller', 'alpha'), 'lam': arr('controller', 'lambda'),
                 'mass': arr('controller', 'mass')}
    controller = BatchController(law=ctl['law'], effort_limit=arr('controller', 'effort_limit'),
                                 intent=ctl['sign_mode'] == 'intent',
                                 compensate=bool(ctl['compensate']), **gains)
    return {'plant': plant, 'reference': reference, 'estimator': estimator,
            'controller': controller}
