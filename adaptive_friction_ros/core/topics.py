"""
The package's topics and their message types: the ROS interface contract (docs/CONTRACTS.md).

Names are relative, so a node started in a namespace (``-r __ns:=/robot1``) publishes
``/robot1/joint_states``; ``/clock`` and ``/diagnostics`` are absolute by ROS convention.
The recorder records these by default and the bag reader rebuilds traces from them.
"""

from __future__ import annotations

__all__ = ['TOPIC_TYPES', 'JOINT_STATES', 'REFERENCE', 'FRICTION_ESTIMATE', 'EFFORT_COMMANDS',
           'FRICTION_TRUTH', 'CLOCK', 'DIAGNOSTICS']

JOINT_STATES = 'joint_states'
REFERENCE = 'reference'
FRICTION_ESTIMATE = 'friction_estimate'
EFFORT_COMMANDS = 'effort_commands'
FRICTION_TRUTH = 'plant/friction_truth'
CLOCK = '/clock'
DIAGNOSTICS = '/diagnostics'

#: Topic name -> message type (``package/msg/Type``), in the order of the contract table.
TOPIC_TYPES: dict[str, str] = {
    JOINT_STATES: 'sensor_msgs/msg/JointState',
    REFERENCE: 'trajectory_msgs/msg/JointTrajectory',
    FRICTION_ESTIMATE: 'std_msgs/msg/Float64MultiArray',
    EFFORT_COMMANDS: 'std_msgs/msg/Float64MultiArray',
    CLOCK: 'rosgraph_msgs/msg/Clock',
    FRICTION_TRUTH: 'std_msgs/msg/Float64MultiArray',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
}
