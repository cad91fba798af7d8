"""
The ROS 2 nodes: thin adapters between topics, parameters and services and the core.

One node class per module, each a :class:`~adaptive_friction_ros.ros.loop_node.LoopNode`
with a ``main(args=None)``: :mod:`.reference`, :mod:`.estimator`, :mod:`.controller`,
:mod:`.recorder` (the plant node is :mod:`sim_plant.plant_node`).  The shared plumbing is in
:mod:`adaptive_friction_ros.ros`; the launcher, which is not a node, in
:mod:`adaptive_friction_ros.launch`.
"""
