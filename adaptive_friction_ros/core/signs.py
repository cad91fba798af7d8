"""
The sign and saturation rules every law and model shares (one definition each).

``sgn`` is the mathematical sign with ``sgn(0) = 0``; :func:`saturate` clips a command to
per-joint effort limits, where a limit of 0 means "no limit" (the ``effort_limit``
parameter of the plant and the controller); :func:`dead_zone` is the velocity dead zone
``v_eps`` of the estimator and the controller (a sensed speed below it is rest).
"""

from __future__ import annotations

from typing import MutableSequence, Sequence

__all__ = ['dead_zone', 'sgn', 'saturate']


def sgn(x: float) -> float:
    """Return 1.0, -1.0 or 0.0: the sign of ``x`` (0 for 0 and for NaN)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def saturate(values: MutableSequence[float], limits: Sequence[float]) -> bool:
    """
    Clip ``values[i]`` to ``[-limits[i], limits[i]]`` in place where ``limits[i] > 0``.

    Returns whether any value was clipped.
    """
    clipped = False
    for i, lim in enumerate(limits):
        if lim > 0.0 and abs(values[i]) > lim:
            values[i] = lim if values[i] > 0.0 else -lim
            clipped = True
    return clipped


def dead_zone(v: Sequence[float], v_eps: Sequence[float]) -> list[float]:
    """Return ``v`` with every joint inside its dead zone, ``|v_i| < v_eps_i``, set to 0."""
    return [0.0 if abs(vi) < eps else vi for vi, eps in zip(v, v_eps)]
