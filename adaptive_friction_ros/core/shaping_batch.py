r"""
Chord slopes of the shaping functions over arrays (EQUATIONS.md section 2), numpy.

:func:`chord` returns :math:`\sigma = (g(s_1) - g(s_0)) / (s_1 - s_0)`, or :math:`g'(s_0)`
where the speeds are equal, elementwise, for one shape whose gain ``k`` and rate ``mu`` are
numbers or arrays (one per run, for the batch engine; one per setting, for the replay of
recorded states): the same branches and float operations as
:meth:`adaptive_friction_ros.core.shaping.Shaping.chord` (power :math:`g = k|v|^\mu`,
exponential :math:`g = -k e^{-\mu|v|}`, log-sigmoid :math:`g = -k \ln(1 + e^{-\mu|v|})`),
so each element equals the scalar chord to rounding.  Speeds in m/s (rad/s); the slope in
the units of g per m/s.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ['chord', 'chord_per_joint', 'ShapingError', 'SHAPES']

#: Above this argument the scalar chord takes the difference of values (no expm1).
_EXPM1_MAX = 700.0

SHAPES = ('power', 'exponential', 'log_sigmoid')


class ShapingError(ValueError):
    """An unknown shape name."""


def _power(k: np.ndarray, mu: np.ndarray, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    lo, hi = np.minimum(s0, s1), np.maximum(s0, s1)
    ds = hi - lo
    out = k * lo ** mu * np.expm1(mu * np.log1p(ds / lo)) / ds
    from_rest = lo == 0.0
    if np.count_nonzero(from_rest):
        out = np.where(from_rest, k * hi ** (mu - 1.0), out)
    equal = ds == 0.0
    if np.count_nonzero(equal):
        at_zero = np.where(mu == 1.0, k, np.where(mu > 1.0, 0.0, np.inf))
        out = np.where(equal, np.where(lo == 0.0, at_zero, k * mu * lo ** (mu - 1.0)), out)
    return out


def _exponential(k: np.ndarray, mu: np.ndarray, s0: np.ndarray,
                 s1: np.ndarray) -> np.ndarray:
    ds = s1 - s0
    e0 = np.exp(-mu * s0)
    out = -k * e0 * np.expm1(-mu * ds) / ds
    equal = ds == 0.0
    if np.count_nonzero(equal):
        out = np.where(equal, k * mu * e0, out)
    big = -mu * ds > _EXPM1_MAX
    if np.count_nonzero(big):
        out = np.where(big, (-k * np.exp(-mu * s1) - -k * e0) / ds, out)
    return out


def _log_sigmoid(k: np.ndarray, mu: np.ndarray, s0: np.ndarray,
                 s1: np.ndarray) -> np.ndarray:
    ds = s1 - s0
    q0 = np.exp(-mu * s0)
    out = -k * np.log1p(q0 * np.expm1(-mu * ds) / (1.0 + q0)) / ds
    equal = ds == 0.0
    if np.count_nonzero(equal):
        out = np.where(equal, k * mu * q0 / (1.0 + q0), out)
    big = -mu * ds > _EXPM1_MAX
    if np.count_nonzero(big):
        v1 = -k * np.log1p(np.exp(-mu * s1))
        v0 = -k * np.log1p(q0)
        out = np.where(big, (v1 - v0) / ds, out)
    return out


_CHORDS = {'power': _power, 'exponential': _exponential, 'log_sigmoid': _log_sigmoid}


def chord(shape: str, k: np.ndarray, mu: np.ndarray, s0: np.ndarray,
          s1: np.ndarray) -> np.ndarray:
    """
    Return the chord slope of ``shape`` between speeds ``s0`` and ``s1`` (>= 0).

    Units: those of g per m/s.  Call it under ``np.errstate(all='ignore')``: the branches
    not taken divide by zero (the callers step thousands of times under one errstate; one
    here per call cost the batch engine 3 %).
    """
    try:
        fn = _CHORDS[shape]
    except KeyError:
        raise ShapingError(f'unknown shape {shape!r}; known: {", ".join(SHAPES)}') from None
    return fn(k, mu, np.asarray(s0, dtype=float), np.asarray(s1, dtype=float))


def chord_per_joint(shapes: Sequence[str], k: np.ndarray, mu: np.ndarray, s0: np.ndarray,
                    s1: np.ndarray) -> np.ndarray:
    """
    Return the chord slopes (runs, n) of joint j's ``shapes[j]`` (arrays (runs, n)).

    One call over every joint when they share a shape.  Under ``np.errstate(all='ignore')``.
    """
    if len(set(shapes)) == 1:
        return chord(shapes[0], k, mu, s0, s1)
    out = np.empty_like(s0)
    for j, shape in enumerate(shapes):
        out[:, j] = chord(shape, k[:, j], mu[:, j], s0[:, j], s1[:, j])
    return out
