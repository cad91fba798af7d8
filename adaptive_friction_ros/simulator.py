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

from adaptive_friction_ros.core import compiled as compiled_code
from adaptive_friction_ros.core.control import Controller, make_controller
from adaptive_friction_ros.core.estimators import Estimator, make_estimator
from adaptive_friction_ros.core.references import make_reference, Reference
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.trace import FIELDS, Trace
from adaptive_friction_ros.fastloop.arm_laws import arm_controller, arm_estimator
from adaptive_friction_ros.fastloop.scalar_loop import scalar_loop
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

    def run(self, steps: int, *, progress: Progress | None = None,
            fast: bool = True, compiled: bool | None = None) -> Trace:
        """
        Run ``steps`` steps and return their trace (row k = step k).

        A one-joint loop that :func:`~adaptive_friction_ros.fastloop.scalar_loop.scalar_loop`
        covers runs fused in plain floats (the same trace to the bit); ``fast=False``, or any
        other loop, runs the general n-joint step below.  ``compiled`` (with ``fast``): the
        arm plant's substeps compiled (:func:`sim_plant.arm_scalar_step.scalar_arm_step`), and
        a single mass's kc(t) substeps (:mod:`sim_plant.mass_kernel`), the same bits; None:
        when numba is installed, False: in Python floats, True: required).
        """
        fused = scalar_loop(self, compiled=fast and self._compiles(compiled)) if fast else None
        if fused is not None:
            cols = fused.run(steps, progress=progress)
        else:
            rows = self._run_general(steps, progress, fast,
                                     fast and self._compiles(compiled))
        scn = self.scenario
        meta = {'estimator': self.estimator.label, 'controller': self.controller.label,
                'reference': scn.params['reference'] if scn else None,
                'source': 'offline', 'mode': 'offline'}
        joints = scn.joints if scn else [f'joint{i + 1}' for i in range(self.plant.n)]
        name, dt = (scn.name if scn else ''), seconds(self.dt_ns)
        if fused is not None:
            return Trace(scenario=name, joints=list(joints), dt=float(dt), t=cols['t'],
                         meta=meta, **{f: cols[f].reshape(-1, 1) for f in FIELDS})
        return Trace.from_rows(scenario=name, dt=dt, joints=joints, rows=rows, meta=meta)

    def _compiles(self, compiled: bool | None) -> bool:
        """Resolve ``compiled`` (:func:`~adaptive_friction_ros.core.compiled.wanted`)."""
        what = 'the compiled arm step' if getattr(self.plant, '_arm', False) else \
            'the compiled plant substeps'
        return compiled_code.wanted(compiled, what)

    def _run_general(self, steps: int, progress: Progress | None, fast: bool,
                     compiled: bool) -> dict[str, list]:
        """
        Step the four objects ``steps`` times; return the per-step rows.

        With ``fast``, the arm's estimator and controller run in their two-joint float forms
        (:mod:`~adaptive_friction_ros.fastloop.arm_laws`, the same bits) where they cover them;
        with ``compiled`` the arm plant's step too (numba imported only then).
        """
        plant, reference, estimator, controller = (self.plant, self.reference,
                                                   self.estimator, self.controller)
        no_store = (estimator.update, None), (controller.compute, None)
        (update, est_store), (compute, ctrl_store) = (
            (arm_estimator(estimator) or no_store[0], arm_controller(controller) or no_store[1])
            if fast else no_store)
        sample, step = reference.sample, plant.step
        if compiled and getattr(plant, '_arm', False):
            from sim_plant.arm_scalar_step import scalar_arm_step

            step = scalar_arm_step(plant) or step
        dt_ns, last_ns = self.dt_ns, self._last_ns
        rows: dict[str, list] = {name: [] for name in ('t',) + FIELDS}
        at, ax, av, axd, avd, aad, akh, akc, au = (rows[n].append for n in rows)
        every = max(1, steps // 20)
        for k in range(steps):
            t_ns = plant.t_ns
            t = seconds(t_ns)
            dt = 0.0 if last_ns is None else seconds(t_ns - last_ns)
            last_ns = t_ns
            x, v = plant.x, plant.v
            ref = sample(t)
            khat = update(t=t, dt=dt, x=x, v=v, u=plant.u_applied, ref=ref)
            u = compute(x=x, v=v, ref=ref, khat=khat)
            at(t)
            ax(x)
            av(v)
            axd(ref[0])
            avd(ref[1])
            aad(ref[2])
            akh(khat)
            akc(plant.true_kc())
            au(u)
            step(u, dt_ns)
            self._last_ns = last_ns
            if progress is not None and (k % every == 0 or k == steps - 1):
                progress(k + 1, steps)
        for store in (est_store, ctrl_store):
            if store is not None:
                store()
        return rows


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
