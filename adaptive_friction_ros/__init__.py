"""Adaptive Coulomb-friction compensation for ROS 2 (nodes, core, command-line tools)."""
