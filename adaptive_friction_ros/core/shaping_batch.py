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

from adaptive_friction_ros.core.batch_scalars import ONE, ZERO
import numpy as np

__all__ = ['chord', 'Chords', 'ShapingError', 'SHAPES']

#: Above this argument the scalar chord takes the difference of values (no expm1).
_EXPM1_MAX = 700.0

SHAPES = ('power', 'exponential', 'log_sigmoid')


class ShapingError(ValueError):
    """An unknown shape name."""


class _Gains:
    """A shape's gains and what its formulas take of them: -k, -mu, k mu, mu - 1 (once)."""

    def __init__(self, k: np.ndarray | float, mu: np.ndarray | float) -> None:
        self.k, self.mu = k, mu
        self.neg_k, self.neg_mu = -k, -mu
        self.k_mu, self.mu_less_1 = k * mu, mu - 1.0


def _power(g: _Gains, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    k, mu = g.k, g.mu
    lo, hi = np.minimum(s0, s1), np.maximum(s0, s1)
    ds = hi - lo
    growth = mu * np.log1p(ds / lo)
    out = k * lo ** mu * np.expm1(growth) / ds
    big = growth > _EXPM1_MAX          # hi dwarfs lo: the scalar's difference of values
    if np.count_nonzero(big):
        np.copyto(out, (k * hi ** mu - k * lo ** mu) / ds, where=big)
    from_rest = lo == ZERO
    if np.count_nonzero(from_rest):
        np.copyto(out, k * hi ** g.mu_less_1, where=from_rest)
    equal = ds == ZERO
    if np.count_nonzero(equal):
        at_zero = np.where(mu == 1.0, k, np.where(mu > 1.0, 0.0, np.inf))
        np.copyto(out, np.where(lo == 0.0, at_zero, g.k_mu * lo ** g.mu_less_1), where=equal)
    return out


def _exponential(g: _Gains, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    ds = s1 - s0
    e0 = np.exp(g.neg_mu * s0)
    neg_mu_ds = g.neg_mu * ds
    out = g.neg_k * e0 * np.expm1(neg_mu_ds) / ds
    equal = ds == ZERO
    if np.count_nonzero(equal):
        np.copyto(out, g.k_mu * e0, where=equal)
    big = neg_mu_ds > _EXPM1_MAX
    if np.count_nonzero(big):
        np.copyto(out, (g.neg_k * np.exp(g.neg_mu * s1) - g.neg_k * e0) / ds, where=big)
    return out


def _log_sigmoid(g: _Gains, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    ds = s1 - s0
    q0 = np.exp(g.neg_mu * s0)
    neg_mu_ds = g.neg_mu * ds
    out = g.neg_k * np.log1p(q0 * np.expm1(neg_mu_ds) / (ONE + q0)) / ds
    equal = ds == ZERO
    if np.count_nonzero(equal):
        np.copyto(out, g.k_mu * q0 / (ONE + q0), where=equal)
    big = neg_mu_ds > _EXPM1_MAX
    if np.count_nonzero(big):
        v1 = g.neg_k * np.log1p(np.exp(g.neg_mu * s1))
        v0 = g.neg_k * np.log1p(q0)
        np.copyto(out, (v1 - v0) / ds, where=big)
    return out


_CHORDS = {'power': _power, 'exponential': _exponential, 'log_sigmoid': _log_sigmoid}


def _formula(shape: str):
    try:
        return _CHORDS[shape]
    except KeyError:
        raise ShapingError(f'unknown shape {shape!r}; known: {", ".join(SHAPES)}') from None


def chord(shape: str, k: np.ndarray, mu: np.ndarray, s0: np.ndarray,
          s1: np.ndarray) -> np.ndarray:
    """
    Return the chord slope of ``shape`` between speeds ``s0`` and ``s1`` (>= 0).

    Units: those of g per m/s.  Call it under ``np.errstate(all='ignore')``: the branches
    not taken divide by zero (the callers step thousands of times under one errstate; one
    here per call cost the batch engine 3 %).
    """
    return _formula(shape)(_Gains(k, mu), np.asarray(s0, dtype=float),
                           np.asarray(s1, dtype=float))


class Chords:
    """
    The chord slopes of joint j's ``shapes[j]`` with fixed gains ``k``, ``mu`` (runs, n).

    For the laws that take a chord at every step: the gains' negations and products are
    taken once, and joints that share a shape take one call.
    """

    def __init__(self, shapes: Sequence[str], k: np.ndarray, mu: np.ndarray) -> None:
        self.formulas = [_formula(shape) for shape in shapes]
        self._one_shape = len(set(shapes)) == 1
        self._gains = [_Gains(k, mu)] if self._one_shape else \
            [_Gains(k[:, j], mu[:, j]) for j in range(len(self.formulas))]

    def __call__(self, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
        """Return the slopes between speeds ``s0`` and ``s1`` (runs, n), under errstate."""
        if self._one_shape:
            return self.formulas[0](self._gains[0], s0, s1)
        out = np.empty_like(s0)
        for j, (formula, gains) in enumerate(zip(self.formulas, self._gains)):
            out[:, j] = formula(gains, s0[:, j], s1[:, j])
        return out
