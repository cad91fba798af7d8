"""Vectorised closed loops: many runs of one scenario structure stepped at once (numpy)."""
