r"""
The memory laws over runs: the periodic law on a time grid and the state table.

:class:`BatchPeriodic` is :class:`~adaptive_friction_ros.core.periodic_laws.
PeriodicAdaptiveLaw` (:math:`\hat k(t) = \hat k(t - T) - P s E`) with one grid for all runs
of a batch (the same T and step), so every run writes the same grid points at a step and
only the values differ: memory arrays (runs, n, N).  :class:`BatchStatePeriodic` is
:class:`~adaptive_friction_ros.core.periodic_laws.StatePeriodicLaw` (a table over position,
one cell layout for all runs), with each run's cell found by its own position and the cells
a sample jumped over written in crossing order.  The float operations are the scalar laws'.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.batch.sliding_laws import BatchSlidingLaw
import numpy as np

__all__ = ['BatchPeriodic', 'BatchStatePeriodic']

_ON_GRID = 1e-6


class BatchPeriodic(BatchSlidingLaw):
    """Periodic law: ``gain`` P (runs, n); ``period`` T (s) and ``rate_hz`` shared."""

    def __init__(self, *, gain: np.ndarray, period: float, rate_hz: float, filtered: bool,
                 projected: bool, **kwargs) -> None:
        self.gain = np.asarray(gain, dtype=float)
        size = max(1, int(round(float(period) * float(rate_hz))))
        self.size, self.width = size, float(period) / size
        self.filtered, self.projected = bool(filtered), bool(projected)
        super().__init__(**kwargs)

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._mem = np.repeat(self.khat[:, :, None], self.size, axis=2)
        self._prev = self._mem.copy()
        self._last: int | None = None
        self._t_prev: float | None = None
        self._se_prev = np.zeros_like(self.khat)
        self._restart = False

    def restart(self) -> None:  # noqa: D102
        self._restart = True

    def _clip(self, value: np.ndarray) -> np.ndarray:
        return self._project(value) if self.projected else value

    def _recall(self, n: int) -> np.ndarray:
        c = n % self.size
        last = self._last
        return self._prev[:, :, c] if last is not None and n <= last else self._mem[:, :, c]

    def _recalled(self, n: int) -> np.ndarray:
        if self.filtered and self.size > 2:
            return (0.25 * self._recall(n - 1) + 0.5 * self._recall(n)
                    + 0.25 * self._recall(n + 1))
        return self._recall(n)

    def _at(self, g: int, phi: float) -> np.ndarray:
        recalled = self._recalled(g)
        if phi:
            recalled = (1.0 - phi) * recalled + phi * self._recalled(g + 1)
        return recalled

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref: tuple) -> np.ndarray:
        """Return khat_k (runs, n), N."""
        s, e = self.signed_errors(x, v, ref, u)
        se = s * e
        size, width = self.size, self.width
        q = t / width
        g = int(round(q))
        on_grid = abs(q - g) <= _ON_GRID
        if not on_grid:
            g = math.floor(q)
        if self._restart:
            self._restart = False
            if self._last is not None:
                self._t_prev, self._last = None, min(self._last, g - 1)
        t_prev, last = self._t_prev, self._last
        first = g if last is None else max(last + 1, g - size + 1)
        phi = 0.0 if on_grid else q - g
        sat = (se != 0.0) & self.saturates(self._at(g, phi) - self.gain * se, s)
        se = np.where(sat, 0.0, se)
        for n in range(first, g + 1):
            on_sample = n == g and on_grid or t_prev is None
            c = n % size
            if on_sample:
                inc = se
            else:
                theta = min(max((n * width - t_prev) / (t - t_prev), 0.0), 1.0)
                inc = (1.0 - theta) * self._se_prev + theta * se
            value = self._clip(self._recalled(n) - self.gain * inc)
            self._prev[:, :, c] = self._mem[:, :, c]
            self._mem[:, :, c] = value
            self._last = n
        if on_grid and first <= g:
            self.khat = self._mem[:, :, g % size].copy()
        else:
            self.khat = self._clip(self._at(g, phi) - self.gain * se)
        self._t_prev, self._se_prev = t, se
        return self.khat


class BatchStatePeriodic(BatchSlidingLaw):
    """State table: ``gain`` P (runs, n); the cell layout shared by the runs."""

    def __init__(self, *, gain: np.ndarray, cell: float, spatial_period: float,
                 x_min: float, x_max: float, projected: bool, **kwargs) -> None:
        self.gain = np.asarray(gain, dtype=float)
        self.cell, self.spatial_period = float(cell), float(spatial_period)
        self.x_min, self.x_max = float(x_min), float(x_max)
        span = self.spatial_period if self.spatial_period > 0.0 else self.x_max - self.x_min
        self.size = max(1, int(math.ceil(span / self.cell)))
        self._short = 1 if span - (self.size - 1) * self.cell < (1.0 - 1e-9) * self.cell \
            else 0
        self.projected = bool(projected)
        super().__init__(**kwargs)

    def reset(self) -> None:  # noqa: D102
        super().reset()
        flat = self.khat.ravel()
        self._table = np.repeat(flat[:, None], self.size, axis=1)
        self._recalled = self._table.copy()
        self._cell = np.full(flat.shape, -1)
        self._x_prev = np.zeros(flat.shape)
        self._se_prev = np.zeros(flat.shape)

    def restart(self) -> None:  # noqa: D102
        self._cell = np.full(self._cell.shape, -1)

    def _clip(self, value: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(value, 0.0), self.khat_max.ravel()) \
            if self.projected else value

    def _index(self, x: np.ndarray) -> np.ndarray:
        if self.spatial_period > 0.0:
            return (np.mod(x, self.spatial_period) / self.cell).astype(int) % self.size
        return np.clip(((x - self.x_min) / self.cell).astype(int), 0, self.size - 1)

    def _crossed(self, c: np.ndarray, x: np.ndarray) -> np.ndarray:
        prev = self._cell
        dx = x - self._x_prev
        ahead = np.where(dx >= 0.0, (c - prev) % self.size, (prev - c) % self.size)
        d = np.minimum(ahead, (np.abs(dx) / self.cell).astype(int) + 1 + self._short)
        if self.spatial_period <= 0.0:
            d = np.where((c - prev) * dx < 0.0, 1, d)
        return np.where((prev < 0) | (prev == c), 0, d)

    def update(self, t: float, dt: float, x: np.ndarray, v: np.ndarray, u: np.ndarray,
               ref: tuple) -> np.ndarray:
        """Return khat_k (runs, n), N."""
        shape = self.khat.shape
        s, e = self.signed_errors(x, v, ref, u)
        se = (s * e).ravel()
        s = s.ravel()
        xf = np.asarray(x, dtype=float).ravel()
        rows = np.arange(xf.size)
        gain = self.gain.ravel()
        c = self._index(xf)
        d = self._crossed(c, xf)
        step = np.where(xf >= self._x_prev, 1, -1)
        table, recalled = self._table, self._recalled
        entered = c != self._cell
        base = np.where(entered, table[rows, c], recalled[rows, c])
        sat = (se != 0.0) & self.saturates(base.reshape(shape) - (gain * se).reshape(shape),
                                           s.reshape(shape)).ravel()
        se = np.where(sat, 0.0, se)
        for j in range(1, int(d.max()) if d.size else 0):
            r = np.flatnonzero(j < d)
            cj = (c[r] - (d[r] - j) * step[r]) % self.size
            recalled[r, cj] = table[r, cj]
            theta = j / d[r]
            inc = (1.0 - theta) * self._se_prev[r] + theta * se[r]
            table[r, cj] = self._clip_rows(recalled[r, cj] - gain[r] * inc, r)
        r = np.flatnonzero(entered)
        recalled[r, c[r]] = table[r, c[r]]
        self._cell = c
        k = self._clip(recalled[rows, c] - gain * se)
        table[rows, c] = k
        self._x_prev, self._se_prev = xf, se
        self.khat = k.reshape(shape)
        return self.khat

    def _clip_rows(self, value: np.ndarray, r: np.ndarray) -> np.ndarray:
        if not self.projected:
            return value
        return np.minimum(np.maximum(value, 0.0), self.khat_max.ravel()[r])
