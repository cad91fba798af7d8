# Layered over two_masses.yaml: the same robot, its plant listing the joints in the other
# order (its kc follows its joints); effort_commands stay in the controller's order.
/**/plant:
  ros__parameters:
    joints: [elbow, wrist]
    command_joints: [wrist, elbow]
    kc: [20.0, 50.0]
