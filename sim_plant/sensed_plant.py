"""
A plant seen through its sensor: the state the estimator and the controller are given.

:class:`SensedPlant` steps the true :class:`~sim_plant.models.Plant` and takes one
:class:`~sim_plant.sensor.Sensor` sample per state (the initial one included); ``x``, ``v``
and ``u_applied`` are that report, what /joint_states carries.  Time, the true kc and the
saturation flag are the plant's.  The offline simulator and the plant node both use it, so
a lockstep run with a sensor equals ``simulate`` of the same scenario.
"""

from __future__ import annotations

from typing import Sequence

from sim_plant.models import Plant
from sim_plant.sensor import Sensor

__all__ = ['SensedPlant']


class SensedPlant:
    """``plant`` reported through ``sensor`` (see the module docstring)."""

    def __init__(self, plant: Plant, sensor: Sensor) -> None:
        self.plant = plant
        self.sensor = sensor
        self.n = plant.n
        self._sample()

    def _sample(self) -> None:
        plant = self.plant
        self.x, self.v, self.u_applied = self.sensor.measure(plant.t_ns, plant.x, plant.v,
                                                             plant.u_applied)

    @property
    def t_ns(self) -> int:
        """Plant time, ns."""
        return self.plant.t_ns

    @property
    def saturated(self) -> bool:
        """Whether the last step's command was saturated."""
        return self.plant.saturated

    def true_kc(self) -> list[float]:
        """Return the true Coulomb level per joint (the plant's, at its true position)."""
        return self.plant.true_kc()

    def step(self, u: Sequence[float], dt_ns: int) -> None:
        """Advance the true plant (see Plant.step), then take the new state's sample."""
        self.plant.step(u, dt_ns)
        self._sample()
