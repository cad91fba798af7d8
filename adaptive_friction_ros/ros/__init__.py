"""
The ROS 2 layer's plumbing, shared by every node: parameters, QoS, messages, diagnostics.

Modules (each small, each one job): :mod:`.qos` (the profiles of the interface contract),
:mod:`.messages` (stamps, joint matching by name, input checks), :mod:`.writers`
(publishers that count and refuse non-finite values), :mod:`.parameters` (ROS parameters
declared from the core's ParamSpec tables, validated snapshots), :mod:`.diagnostics`
(/diagnostics), :mod:`.cycles` (fixed-rate cycles on absolute deadlines),
:mod:`.loop_node` (:class:`~.loop_node.LoopNode`, the base class of every node) and
:mod:`.runner` (``main()``: ``--help``, argument checks, spin, clean shutdown).  Nothing
here computes control; the numerics are in :mod:`adaptive_friction_ros.core`.
"""
