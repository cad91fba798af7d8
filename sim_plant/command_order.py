"""
The plant's joints against the graph's: commands taken by joint name.

A robot lists its joints in its own order (its model's, its driver's /joint_states), and
a controller commands them in the order of its ``joints`` parameter, as ros2_control's
forward_command_controller does: effort_commands carry one value per joint in the
controller's order.  :class:`CommandOrder` maps that order (the plant's
``command_joints``) onto the plant's ``joints``; :class:`GraphOrderPlant` shows a plant in
the graph's order, which is how the offline simulator steps a plant whose joints are
listed in another order.  /joint_states stays in the plant's own order: it carries names.
"""

from __future__ import annotations

from typing import Sequence

from sim_plant.models import Plant

__all__ = ['CommandOrder', 'GraphOrderPlant']


class CommandOrder:
    """
    The permutation between the graph's joint order and the plant's.

    ``plant_values(u)[i]`` is the graph-ordered ``u`` entry of the plant's joint ``i``;
    ``graph_values(p)[j]`` is the plant-ordered ``p`` entry of the graph's joint ``j``.
    ``identity`` is True when both orders are one (then both return their input).
    """

    def __init__(self, joints: Sequence[str], command_joints: Sequence[str]) -> None:
        joints, command_joints = list(joints), list(command_joints)
        if sorted(joints) != sorted(command_joints) or len(set(joints)) != len(joints):
            raise ValueError(f'command_joints {command_joints} are not the joints {joints} '
                             'in another order')
        self.identity = joints == command_joints
        self._from_graph = [command_joints.index(name) for name in joints]
        self._from_plant = [joints.index(name) for name in command_joints]

    def plant_values(self, graph_values: Sequence[float]) -> Sequence[float]:
        """Return graph-ordered values (a command) in the plant's joint order."""
        if self.identity:
            return graph_values
        return [graph_values[j] for j in self._from_graph]

    def graph_values(self, plant_values: Sequence[float]) -> Sequence[float]:
        """Return plant-ordered values (a state, the true kc) in the graph's order."""
        if self.identity:
            return plant_values
        return [plant_values[i] for i in self._from_plant]


class GraphOrderPlant:
    """A :class:`~sim_plant.models.Plant` seen, and commanded, in the graph's joint order."""

    def __init__(self, plant: Plant, order: CommandOrder) -> None:
        self.plant = plant
        self.order = order
        self.n = plant.n

    @property
    def t_ns(self) -> int:
        """Plant time, ns."""
        return self.plant.t_ns

    @property
    def x(self) -> Sequence[float]:
        """Positions in the graph's order."""
        return self.order.graph_values(self.plant.x)

    @property
    def v(self) -> Sequence[float]:
        """Velocities in the graph's order."""
        return self.order.graph_values(self.plant.v)

    @property
    def u_applied(self) -> Sequence[float]:
        """Efforts applied over the last step (after saturation), in the graph's order."""
        return self.order.graph_values(self.plant.u_applied)

    @property
    def saturated(self) -> bool:
        """Whether the last step's command was saturated."""
        return self.plant.saturated

    def true_kc(self) -> Sequence[float]:
        """Return the true Coulomb level per joint, in the graph's order."""
        return self.order.graph_values(self.plant.true_kc())

    def step(self, u: Sequence[float], dt_ns: int) -> None:
        """Apply the graph-ordered command ``u`` for ``dt_ns`` (see Plant.step)."""
        self.plant.step(self.order.plant_values(u), dt_ns)
