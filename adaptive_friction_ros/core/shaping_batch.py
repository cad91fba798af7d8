r"""
The chord slopes of :mod:`.shaping` over arrays of speeds (numpy), for batched estimators.

``chord(name, k, mu, s0, s1)`` returns, elementwise, what ``make_shaping(name, k, mu).chord``
returns for each pair of speeds (m/s, rad/s):
:math:`\sigma = (g(s_1) - g(s_0)) / (s_1 - s_0)`, or :math:`g'(s_0)` where the speeds are
equal, by the same cancellation-free formulas (the exponential and log-sigmoid shapes
through expm1 / log1p, the power shape through :math:`k s_0^\mu
\mathrm{expm1}(\mu\,\mathrm{log1p}(\Delta s / s_0)) / \Delta s`); numpy's functions may
differ from :mod:`math`'s by an ulp, nothing more.
"""

from __future__ import annotations

import numpy as np

__all__ = ['chord']

#: As in :mod:`.shaping`: above this argument expm1 overflows; the plain difference is exact.
_EXPM1_MAX = 700.0


def _power(k: float, mu: float, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    lo, hi = np.minimum(s0, s1), np.maximum(s0, s1)
    ds = hi - lo
    if mu == 1.0:
        at_zero = k
    else:
        at_zero = 0.0 if mu > 1.0 else np.inf
    safe_lo = np.where(lo > 0.0, lo, 1.0)
    slope = np.where(lo == 0.0, at_zero, k * mu * safe_lo ** (mu - 1.0))
    safe_ds = np.where(ds > 0.0, ds, 1.0)
    from_rest = k * hi ** (mu - 1.0)
    moving = k * safe_lo ** mu * np.expm1(mu * np.log1p(safe_ds / safe_lo)) / safe_ds
    return np.where(ds == 0.0, slope, np.where(lo == 0.0, from_rest, moving))


def _exponential(k: float, mu: float, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    ds = s1 - s0
    safe = np.where(ds != 0.0, ds, 1.0)
    slope = k * mu * np.exp(-mu * s0)
    big = -mu * ds > _EXPM1_MAX
    diff = (-k * np.exp(-mu * s1) - -k * np.exp(-mu * s0)) / safe
    smooth = -k * np.exp(-mu * s0) * np.expm1(np.where(big, 0.0, -mu * ds)) / safe
    return np.where(ds == 0.0, slope, np.where(big, diff, smooth))


def _log_sigmoid(k: float, mu: float, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    ds = s1 - s0
    safe = np.where(ds != 0.0, ds, 1.0)
    q0 = np.exp(-mu * s0)
    slope = k * mu * q0 / (1.0 + q0)
    big = -mu * ds > _EXPM1_MAX
    diff = (-k * np.log1p(np.exp(-mu * s1)) - -k * np.log1p(q0)) / safe
    smooth = -k * np.log1p(q0 * np.expm1(np.where(big, 0.0, -mu * ds)) / (1.0 + q0)) / safe
    return np.where(ds == 0.0, slope, np.where(big, diff, smooth))


_CHORDS = {'power': _power, 'exponential': _exponential, 'log_sigmoid': _log_sigmoid}


def chord(name: str, k: float, mu: float, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """Return the chord slope of shape ``name`` (gain k, rate mu) between speeds s0 and s1."""
    try:
        fn = _CHORDS[name]
    except KeyError:
        raise ValueError(f'unknown shape {name!r}; known: {", ".join(_CHORDS)}') from None
    s0 = np.asarray(s0, dtype=float)
    s1 = np.asarray(s1, dtype=float)
    with np.errstate(all='ignore'):
        return fn(float(k), float(mu), s0, s1)
