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

from adaptive_friction_ros.batch.arm_laws import BatchComputedTorque, BatchCoupledLyapunov
from adaptive_friction_ros.batch.controller import BatchController
from adaptive_friction_ros.batch.estimator import BatchFixed, BatchLyapunov
from adaptive_friction_ros.batch.memory_laws import BatchPeriodic, BatchStatePeriodic
from adaptive_friction_ros.batch.reference import BatchReference
from adaptive_friction_ros.batch.sliding_laws import BatchGradient
from adaptive_friction_ros.core.batch_dynamics import arm_constants
from adaptive_friction_ros.core.scenarios import Scenario
import numpy as np
from sim_plant.batch_friction import BatchFriction
from sim_plant.batch_plant import BatchCoulombPlant
from sim_plant.batch_substep import BatchSubstepPlant
from sim_plant.sensor import is_exact

__all__ = ['batch_key', 'build_group', 'fallback_reason', 'GroupError']


class GroupError(ValueError):
    """Runs given to one group do not share one batch key."""


def fallback_reason(scenario: Scenario) -> str | None:
    """Return why ``scenario`` is not batched (a short phrase), or None when it is."""
    p = scenario.params
    plant, est, ctl = p['plant'], p['estimator'], p['controller']
    if plant['backend'] != 'native':
        return f'{plant["backend"]} plant'
    if 'mujoco' in (est.get('model_source'), ctl.get('model_source')):
        return 'M and V + G from MuJoCo'
    if not is_exact(plant):
        return 'sensor model'
    if plant['joints'] != plant['command_joints']:
        return 'plant joints in another order'
    if est['law'] == 'lyapunov':
        if any(est['v_eps']) or est['velocity_estimate'] != 'exact':
            return 'estimator dead zone or difference velocity'
    if ctl['law'] not in ('feedback_linearization', 'sliding_surface', 'computed_torque'):
        return f'control law {ctl["law"]}'
    if ctl['law'] == 'computed_torque' and ctl['model'] != 'two_link':
        return 'computed torque on single masses'
    if ctl['direction'] != 'measured' or any(ctl['v_eps']) or ctl['rest_push_min'] != 0.0:
        return 'controller direction for a real sensor'
    return None


def batch_key(scenario: Scenario) -> tuple | None:
    """Return the non-numeric structure of a batchable run, None when it falls back."""
    if fallback_reason(scenario) is not None:
        return None
    p = scenario.params
    plant, est, ctl = p['plant'], p['estimator'], p['controller']
    lyap = est['law'] == 'lyapunov'
    closed = _closed_form(plant)
    return (scenario.dt_ns, scenario.steps, len(scenario.joints),
            plant['model'], plant['friction_law'], closed,
            0 if closed else plant['substeps'], len(plant['kc_position_harmonics']),
            tuple(p['reference']['shape']), est['law'],
            tuple(est['shape']) if lyap else (), est['sign_mode'] if lyap else '',
            est['stuck_learning'] if lyap else '', est['model'] if lyap else '',
            bool(est['coupled']) if lyap else False, _memory_key(est),
            ctl['law'], ctl['sign_mode'], bool(ctl['compensate']))


def _memory_key(est: dict[str, Any]) -> tuple:
    """Return what the runs of a section-4 law must share (the grid or the table)."""
    if est['law'] == 'periodic':
        return (est['sign_mode'], est['period_T'], est['memory_filter'],
                est['memory_projection'])
    if est['law'] == 'state_periodic':
        return (est['sign_mode'], est['cell_size'], est['position_period'],
                est['position_min'], est['position_max'], est['memory_projection'])
    if est['law'] == 'gradient':
        return (est['sign_mode'],)
    return ()


def _section4(scenarios: Sequence[Scenario], arr) -> Any:
    """Return the batch periodic, state-periodic or gradient law of the runs."""
    est = scenarios[0].params['estimator']
    common = {'alpha': arr('estimator', 'alpha'), 'lam': arr('estimator', 'lambda'),
              'mass': arr('estimator', 'mass'),
              'effort_limit': arr('estimator', 'effort_limit'),
              'khat_initial': arr('estimator', 'khat_initial'),
              'khat_max': arr('estimator', 'khat_max'),
              'intent': est['sign_mode'] == 'intent'}
    if est['law'] == 'gradient':
        return BatchGradient(gamma=arr('estimator', 'gradient_gain'), **common)
    if est['law'] == 'periodic':
        return BatchPeriodic(gain=arr('estimator', 'gain_P'), period=est['period_T'],
                             rate_hz=est['rate_hz'], filtered=est['memory_filter'],
                             projected=est['memory_projection'], **common)
    return BatchStatePeriodic(gain=arr('estimator', 'gain_P'), cell=est['cell_size'],
                              spatial_period=est['position_period'],
                              x_min=est['position_min'], x_max=est['position_max'],
                              projected=est['memory_projection'], **common)


def _closed_form(plant: dict[str, Any]) -> bool:
    """Return whether the plant steps in closed form (the scalar Plant's rule)."""
    return (plant['model'] == 'single_mass' and plant['friction_law'] == 'constant'
            and not any(plant['viscous']) and not any(plant['stribeck_excess']))


def _stack(scenarios: Sequence[Scenario], section: str, key: str) -> np.ndarray:
    """Return ``params[section][key]`` of every run as a (runs, n) array (scalars broadcast)."""
    n = len(scenarios[0].joints)
    rows = []
    for scn in scenarios:
        value = scn.params[section][key]
        rows.append(list(value) if isinstance(value, list) else [value] * n)
    return np.asarray(rows, dtype=float)


def _arm(scenarios: Sequence[Scenario], section: str) -> tuple:
    """Return the arm constants of ``section``'s two_link model over the runs."""
    rows = np.asarray([list(s.params[section]['link_masses'])
                       + list(s.params[section]['link_lengths'])
                       + [s.params[section]['gravity']] for s in scenarios], dtype=float)
    return arm_constants(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4])


def _plant(scenarios: Sequence[Scenario], arr, compiled: bool | None) -> Any:
    """Return the batch plant: closed form for plain Coulomb masses, substeps otherwise."""
    plant = scenarios[0].params['plant']
    if _closed_form(plant):
        return BatchCoulombPlant(mass=arr('plant', 'mass'), kc=arr('plant', 'kc'),
                                 effort_limit=arr('plant', 'effort_limit'),
                                 x0=arr('plant', 'initial_position'),
                                 v0=arr('plant', 'initial_velocity'), compiled=compiled)

    def per_run(key: str) -> np.ndarray:
        return np.asarray([s.params['plant'][key] for s in scenarios], dtype=float)

    friction = BatchFriction(
        law=plant['friction_law'], kc=arr('plant', 'kc').T.copy(),
        viscous=arr('plant', 'viscous').T.copy(),
        excess=arr('plant', 'stribeck_excess').T.copy(), vs=per_run('stribeck_velocity'),
        time_amplitudes=per_run('kc_time_amplitudes'), time_switch=per_run('kc_time_switch'),
        time_omega=per_run('kc_time_omega'), harmonics=per_run('kc_position_harmonics'),
        position_period=per_run('kc_position_period'))
    model = {'arm': _arm(scenarios, 'plant')} if plant['model'] == 'two_link' else \
        {'mass': per_run('mass')}
    return BatchSubstepPlant(friction=friction, effort_limit=arr('plant', 'effort_limit'),
                             x0=arr('plant', 'initial_position'),
                             v0=arr('plant', 'initial_velocity'),
                             substeps=plant['substeps'], compiled=compiled, **model)


def build_group(scenarios: Sequence[Scenario], *,
                compiled: bool | None = None) -> dict[str, Any]:
    """
    Return the batch plant, reference, estimator and controller of runs with one key.

    ``compiled``: the plant's compiled step (:mod:`sim_plant.arm_kernel` for the arm,
    :mod:`sim_plant.coulomb_kernel` for plain Coulomb masses; None: when numba is
    installed, False: the numpy steps, True: required).
    """
    keys = {batch_key(s) for s in scenarios}
    if len(keys) != 1 or None in keys:
        raise GroupError(f'runs of {len(keys)} batch structures given to one group')
    first = scenarios[0].params

    def arr(section: str, key: str) -> np.ndarray:
        return _stack(scenarios, section, key)

    plant = _plant(scenarios, arr, compiled)
    reference = BatchReference(shapes=first['reference']['shape'],
                               amplitude=arr('reference', 'amplitude'),
                               period=arr('reference', 'period'),
                               offset=arr('reference', 'offset'))
    est = first['estimator']
    if est['law'] == 'lyapunov' and est['model'] == 'two_link':
        estimator = BatchCoupledLyapunov(
            arm=_arm(scenarios, 'estimator'), shapes=est['shape'], k=arr('estimator', 'k'),
            mu=arr('estimator', 'mu'), khat_initial=arr('estimator', 'khat_initial'),
            khat_max=arr('estimator', 'khat_max'), coupled=bool(est['coupled']),
            intent=est['sign_mode'] == 'intent', stuck_learning=est['stuck_learning'])
    elif est['law'] in ('periodic', 'state_periodic', 'gradient'):
        estimator = _section4(scenarios, arr)
    elif est['law'] == 'lyapunov':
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
    if ctl['law'] == 'computed_torque':
        controller = BatchComputedTorque(
            arm=_arm(scenarios, 'controller'), kp=arr('controller', 'kp'),
            kv=arr('controller', 'kv'), effort_limit=arr('controller', 'effort_limit'),
            intent=ctl['sign_mode'] == 'intent', compensate=bool(ctl['compensate']))
        return {'plant': plant, 'reference': reference, 'estimator': estimator,
                'controller': controller}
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
