"""
Offline closed loop: the plant, reference, estimator and controller of a scenario.

One step is exactly the lockstep ROS step (docs/ARCHITECTURE.md)::

    state k    -> plant.t_ns, plant.x, plant.v, plant.u_applied
    ref k      =  reference.sample(t_k)
    khat k     =  estimator.update(t=t_k, dt=t_k - t_{k-1}, x, v, u=u_applied, ref)
    u k        =  controller.compute(x, v, ref, khat)
    plant.step(u_k, dt_ns)
"""

from __future__ import annotations

from typing import Callable

from adaptive_friction_ros.core.control import Controller, make_controller
from adaptive_friction_ros.core.estimators import Estimator, make_estimator
from adaptive_friction_ros.core.references import make_reference, Reference
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.trace import FIELDS, Trace
from sim_plant.command_order import CommandOrder, GraphOrderPlant
from sim_plant.models import make_plant, Plant
from sim_plant.sensed_plant import SensedPlant
from sim_plant.sensor import make_sensor

__all__ = ['ClosedLoop', 'build_closed_loop', 'simulate']

Progress = Callable[[int, int], None]


class ClosedLoop:
    """The four core objects of a run, stepped in the lockstep order."""

    def __init__(self, *, plant: Plant | SensedPlant | GraphOrderPlant, reference: Reference,
                 estimator: Estimator,
                 controller: Controller, dt_ns: int, scenario: Scenario | None = None) -> None:
        self.plant = plant
        self.reference = reference
        self.estimator = estimator
        self.controller = controller
        self.dt_ns = int(dt_ns)
        self.scenario = scenario
        self._last_ns: int | None = None

    def run(self, steps: int, *, progress: Progress | None = None) -> Trace:
        """Run ``steps`` steps and return their trace (row k = step k)."""
        plant, reference, estimator, controller = (self.plant, self.reference,
                                                   self.estimator, self.controller)
        cols: dict[str, list] = {name: [] for name in FIELDS}
        times: list[float] = []
        every = max(1, steps // 20)
        for k in range(steps):
            t_ns = plant.t_ns
            t = seconds(t_ns)
            dt = 0.0 if self._last_ns is None else seconds(t_ns - self._last_ns)
            self._last_ns = t_ns
            x, v = plant.x, plant.v
            ref = reference.sample(t)
            khat = estimator.update(t=t, dt=dt, x=x, v=v, u=plant.u_applied, ref=ref)
            u = controller.compute(x=x, v=v, ref=ref, khat=khat)
            times.append(t)
            cols['x'].append(x)
            cols['v'].append(v)
            cols['xd'].append(ref[0])
            cols['vd'].append(ref[1])
            cols['ad'].append(ref[2])
            cols['khat'].append(khat)
            cols['kc'].append(plant.true_kc())
            cols['u'].append(u)
            plant.step(u, self.dt_ns)
            if progress is not None and (k % every == 0 or k == steps - 1):
                progress(k + 1, steps)
        scn = self.scenario
        meta = {'estimator': estimator.label, 'controller': controller.label,
                'reference': scn.params['reference'] if scn else None,
                'source': 'offline', 'mode': 'offline'}
        rows = dict(cols, t=times)
        return Trace.from_rows(scenario=scn.name if scn else '', dt=seconds(self.dt_ns),
                               joints=scn.joints if scn else [f'joint{i + 1}' for i in
                                                              range(plant.n)],
                               rows=rows, meta=meta)


def build_closed_loop(scenario: Scenario) -> ClosedLoop:
    """
    Build the closed loop of a validated scenario.

    A plant with a sensor model is seen through it (:class:`~sim_plant.sensed_plant.
    SensedPlant`: the trace holds what /joint_states would carry).  A plant whose ``joints``
    list the graph's joints in another order is stepped through
    :class:`~sim_plant.command_order.GraphOrderPlant`, as the plant node takes
    effort_commands by name: the loop and its trace are in the graph's order either way.
    """
    p = scenario.params
    plant: Plant | SensedPlant | GraphOrderPlant = make_plant(p['plant'])
    sensor = make_sensor(p['plant'])
    if sensor is not None:
        plant = SensedPlant(plant, sensor)
    order = CommandOrder(p['plant']['joints'], p['plant']['command_joints'])
    if not order.identity:
        plant = GraphOrderPlant(plant, order)
    return ClosedLoop(plant=plant, reference=make_reference(p['reference']),
                      estimator=make_estimator(p['estimator']),
                      controller=make_controller(p['controller']), dt_ns=scenario.dt_ns,
                      scenario=scenario)


def simulate(scenario: Scenario, *, progress: Progress | None = None) -> Trace:
    """Run a scenario offline for its duration and return the trace."""
    return build_closed_loop(scenario).run(scenario.steps, progress=progress)
