"""Fused plain-float forms of the offline closed loop (selected by the simulator)."""
