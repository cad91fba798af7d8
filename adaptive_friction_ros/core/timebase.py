"""
Integer-nanosecond step times shared by the offline simulator and the ROS nodes.

Every time is carried as an integer number of nanoseconds and converted to seconds in one
place, so a lockstep ROS run (message stamps are sec + nanosec) and the offline simulator
see bit-identical times.
"""

from __future__ import annotations

__all__ = ['period_ns', 'seconds', 'step_time_ns', 'NS_PER_S']

NS_PER_S = 1_000_000_000


def period_ns(rate_hz: float) -> int:
    """Return the period of ``rate_hz`` in integer nanoseconds (at least 1)."""
    if not rate_hz > 0.0:
        raise ValueError(f'rate_hz must be > 0, got {rate_hz!r}')
    return max(1, int(round(NS_PER_S / float(rate_hz))))


def seconds(ns: int) -> float:
    """Return integer nanoseconds as a float number of s; the one conversion everyone uses."""
    return ns / NS_PER_S


def step_time_ns(k: int, dt_ns: int) -> int:
    """Return the time of step ``k`` in nanoseconds for a step of ``dt_ns``."""
    return k * dt_ns
