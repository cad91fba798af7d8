"""
Pure numerical core: estimators, shaping functions, control laws, references, metrics.

Nothing in this package imports rclpy; the ROS nodes are thin adapters around these objects
and the offline simulator runs exactly the same objects in the same order.
"""
