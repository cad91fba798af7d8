"""
ROS 2 nodes: thin adapters between topics/parameters/services and the numerical core.

Every node module holds one small node class and a ``main(args=None)``; the shared
plumbing (QoS profiles, parameter declaration from :mod:`adaptive_friction_ros.core.params`,
diagnostics, message conversions, the spin loop) is in :mod:`adaptive_friction_ros.nodes.common`.
"""
