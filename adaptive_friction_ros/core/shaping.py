r"""
Shaping functions g(|v|) of the Lyapunov estimator family (EQUATIONS.md section 2).

The estimator is :math:`\hat k = z - g(|v|)` with :math:`z' = g'(|v|)(u - \hat k s) s / m`,
which gives :math:`e' = -g'(|v|) e / m` for :math:`e = k_c - \hat k` while the mass moves.
Any g with a positive, bounded derivative works.  Each shape provides the value ``g``, the
true derivative ``slope`` and the ``chord`` slope between two speeds; the digital estimator
uses the chord so that the recursion :math:`e_{k+1} = (1 - \sigma_k dt/m) e_k` is exact.

All speeds are magnitudes |v| >= 0 in m/s (rad/s for a revolute joint).
"""

from __future__ import annotations

import math
from typing import Callable

__all__ = ['Shaping', 'PowerShaping', 'ExponentialShaping', 'LogSigmoidShaping',
           'make_shaping', 'SHAPES']


class Shaping:
    """Base class: a shaping function g of the speed with gain ``k`` and rate ``mu``."""

    name = 'shaping'

    def __init__(self, k: float, mu: float) -> None:
        if not (k > 0.0 and mu > 0.0):
            raise ValueError(f'{self.name}: k and mu must be > 0, got k={k!r}, mu={mu!r}')
        self.k = float(k)
        self.mu = float(mu)

    def value(self, speed: float) -> float:
        """Return g(speed)."""
        raise NotImplementedError

    def slope(self, speed: float) -> float:
        """Return the true derivative g'(speed)."""
        raise NotImplementedError

    def chord(self, s0: float, s1: float) -> float:
        """
        Return (g(s1) - g(s0)) / (s1 - s0), or g'(s0) when the speeds are equal.

        Computed without cancellation, so the chord stays accurate for tiny speed changes.
        """
        raise NotImplementedError

    def chord_function(self) -> Callable[[float, float], float]:
        """
        Return ``chord`` as a plain function of (s0, s1), for the per-step fast loops.

        The same float operations in the same order, so the same bits; a shape may bind
        its constants in a closure (a method call and its attribute reads cost about as
        much as the arithmetic).  Default: the bound method.
        """
        return self.chord

    def __repr__(self) -> str:
        return f'{type(self).__name__}(k={self.k:g}, mu={self.mu:g})'


#: Above this argument expm1 overflows (e^709.8 is the largest double); the chord's
#: difference form is exact there, since the two values differ by far more than rounding.
_EXPM1_MAX = 700.0


class PowerShaping(Shaping):
    r"""
    Friedland-Park shape :math:`g = k |v|^\mu`, :math:`g' = k \mu |v|^{\mu-1}`.

    With mu > 1, g'(0) = 0: the estimate cannot learn while the mass is at rest.
    """

    name = 'power'

    def value(self, speed: float) -> float:
        return self.k * speed ** self.mu

    def slope(self, speed: float) -> float:
        if speed == 0.0:
            if self.mu == 1.0:
                return self.k
            return 0.0 if self.mu > 1.0 else math.inf
        return self.k * self.mu * speed ** (self.mu - 1.0)

    def chord(self, s0: float, s1: float) -> float:
        if s1 < s0:
            s0, s1 = s1, s0
        ds = s1 - s0
        if ds == 0.0:
            return self.slope(s0)
        if s0 == 0.0:
            return self.k * s1 ** (self.mu - 1.0)
        growth = self.mu * math.log1p(ds / s0)     # ln (s1 / s0)^mu
        if growth > _EXPM1_MAX:   # s1 dwarfs s0: no cancellation to avoid
            return (self.value(s1) - self.value(s0)) / ds
        return self.k * s0 ** self.mu * math.expm1(growth) / ds


class ExponentialShaping(Shaping):
    r"""
    Proposed shape :math:`g = -k e^{-\mu |v|}`, :math:`g' = k \mu e^{-\mu |v|}`.

    g'(0) = k mu > 0, so the estimate learns while the mass is stuck.
    """

    name = 'exponential'

    def value(self, speed: float) -> float:
        return -self.k * math.exp(-self.mu * speed)

    def slope(self, speed: float) -> float:
        return self.k * self.mu * math.exp(-self.mu * speed)

    def chord(self, s0: float, s1: float) -> float:
        ds = s1 - s0
        if ds == 0.0:
            return self.slope(s0)
        if -self.mu * ds > _EXPM1_MAX:   # a large slow-down: no cancellation to avoid
            return (self.value(s1) - self.value(s0)) / ds
        return -self.k * math.exp(-self.mu * s0) * math.expm1(-self.mu * ds) / ds

    def chord_function(self) -> Callable[[float, float], float]:  # noqa: D102
        # -k and -mu are the negations the expressions above apply first (exact), k mu
        # the product the slope forms first, left to right
        nk, nmu, kmu = -self.k, -self.mu, self.k * self.mu
        exp, expm1 = math.exp, math.expm1

        def chord(s0: float, s1: float) -> float:
            ds = s1 - s0
            if ds == 0.0:
                return kmu * exp(nmu * s0)
            if nmu * ds > _EXPM1_MAX:
                return (nk * exp(nmu * s1) - nk * exp(nmu * s0)) / ds
            return nk * exp(nmu * s0) * expm1(nmu * ds) / ds
        return chord


class LogSigmoidShaping(Shaping):
    r"""
    Log-sigmoid shape :math:`g = -k \ln(1 + e^{-\mu |v|})`.

    :math:`g' = k \mu e^{-\mu |v|} / (1 + e^{-\mu |v|})`, bounded by k mu / 2.
    """

    name = 'log_sigmoid'

    def value(self, speed: float) -> float:
        return -self.k * math.log1p(math.exp(-self.mu * speed))

    def slope(self, speed: float) -> float:
        q = math.exp(-self.mu * speed)
        return self.k * self.mu * q / (1.0 + q)

    def chord(self, s0: float, s1: float) -> float:
        ds = s1 - s0
        if ds == 0.0:
            return self.slope(s0)
        if -self.mu * ds > _EXPM1_MAX:   # a large slow-down: no cancellation to avoid
            return (self.value(s1) - self.value(s0)) / ds
        q0 = math.exp(-self.mu * s0)
        return -self.k * math.log1p(q0 * math.expm1(-self.mu * ds) / (1.0 + q0)) / ds


SHAPES: dict[str, type[Shaping]] = {
    cls.name: cls for cls in (PowerShaping, ExponentialShaping, LogSigmoidShaping)
}


def make_shaping(name: str, k: float, mu: float) -> Shaping:
    """Return the shaping function called ``name`` (power, exponential, log_sigmoid)."""
    try:
        return SHAPES[name](k, mu)
    except KeyError:
        raise ValueError(f'unknown shape {name!r}; known: {", ".join(SHAPES)}') from None
