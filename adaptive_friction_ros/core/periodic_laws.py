"""
The memory laws of EQUATIONS.md section 4: the periodic law in time and the state table.

Both learn ``khat = memory - P s E`` with the controller's ``s`` and the sliding variable E
(:mod:`.sliding_laws`), the periodic law indexed by time within the period T of kc(t), the
state-periodic law by position.  Both are exact and unclipped unless ``memory_projection``.
"""

from __future__ import annotations

import math
from typing import Sequence

from adaptive_friction_ros.core.sliding_laws import SlidingLaw

__all__ = ['PeriodicAdaptiveLaw', 'StatePeriodicLaw']

#: a sample within this fraction of a memory cell of a grid point is taken as on it
_ON_GRID = 1e-6


class _MemoryLaw(SlidingLaw):
    """The shared parts of the two memory laws: the gain P and the optional projection."""

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.gain = float(params['gain_P'])
        self.projected = bool(params['memory_projection'])

    def _clip(self, i: int, value: float) -> float:
        """Return ``value``, projected on [0, khat_max] only with memory_projection."""
        return self._project(i, value) if self.projected else value


class PeriodicAdaptiveLaw(_MemoryLaw):
    r"""
    Periodic adaptive law :math:`\hat k(t) = \hat k(t - T) - P s(t) E(t)` on a time grid.

    ``T`` (s) is the period of kc(t), ``P`` (N s/m) the learning gain, E (m/s) the sliding
    variable and s the controller's compensation direction at the same time.  Before the
    first period the memory holds ``khat_initial`` (the paper's khat = 0 on [-T, 0) with
    the default 0; a law started from a current estimate does not jump to 0).

    **Memory.**  The law is kept at the grid points :math:`t_n = n w` (n integer), where
    :math:`w = T / N`, :math:`N = \max(1, \mathrm{round}(T \cdot rate\_hz))` (the nominal step
    when T is a whole number of steps); the value :math:`\mu_n` lives in cell
    :math:`n \bmod N` (phase :math:`t \bmod T`).  The value one period ago is
    :math:`R_n = \mu_{n-N}`, or with ``memory_filter``
    :math:`R_n = \tfrac14 \mu_{n-N-1} + \tfrac12 \mu_{n-N} + \tfrac14 \mu_{n-N+1}`.

    **Update at a sample** :math:`(t_k, s_k, E_k)`.  Let :math:`g(t)` be the last grid point
    at or before t (a sample within 1e-6 of a cell of a grid point is on it).  Every grid
    point the sample covers, :math:`g(t_{k-1}) < n \le g(t_k)` (the first sample covers only
    :math:`g(t_0)`; at most N points), is written once:

    .. math::

        \mu_n = R_n - P\,[(1 - \theta_n)\, s_{k-1} E_{k-1} + \theta_n\, s_k E_k],
        \qquad \theta_n = \frac{t_n - t_{k-1}}{t_k - t_{k-1}}

    (:math:`\theta_n = 1` for a sample on its grid point), and the estimate returned is the
    law at the sample time itself,

    .. math::

        \hat k_k = (1 - \varphi) R_{g} + \varphi R_{g+1} - P s_k E_k,
        \qquad g = g(t_k), \quad \varphi = t_k / w - g.

    So the memory receives :math:`P s E` once per grid point and period whatever the sample
    times: at a regular step (:math:`t_k = k w`) exactly one point is written and
    :math:`\hat k_k = \mu_k` (the sampled law, bit-for-bit); a late sample (dropped ones
    before it) writes every point it jumped over with s E interpolated; a doubled or early
    sample that reaches no new grid point writes nothing (it cannot add :math:`P s E` twice)
    and only returns the law at its own time.  ``dt`` is not needed: the previous sample is
    remembered.

    **Projection.**  None by default: the law is exact as written (its Delta V argument needs
    the exact update) and khat may dip below 0 for a few samples at reversals.  With
    ``memory_projection`` every stored value and the estimate are clipped to
    ``[0, khat_max]``; the clipped memory is then replayed every period, which biases the
    estimate where the exact law dips below 0 (fig6: RMS e [15, 30] 1.8e-4 instead of 1.5e-4).

    **Long runs.**  E at a sample sees the estimate applied before it, not the one being
    written, so an error confined to a few cells that E does not see (the start-up kick at
    t = 0, the cells of a rest at a reversal) is not corrected and its neighbours drift: on
    fig6 the exact law's memory reaches [-1528, 2394] N after 120 s and the tracking is lost
    after ~300 s (RMS e [285, 300] 2.5e-2).  ``memory_filter`` damps those cell-to-cell
    errors (3e-6); ``memory_projection`` bounds them (9e-4).
    """

    law = 'periodic'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.period = float(params['period_T'])
        self.filtered = bool(params['memory_filter'])
        self.rate_hz = float(params['rate_hz'])
        size = max(1, int(round(self.period * self.rate_hz)))
        grid = (size, self.period / size)
        if getattr(self, '_grid', None) != grid:
            self._grid = grid
            if hasattr(self, '_mem'):   # a new grid at run time: restart from the estimate
                self._allocate(self.khat)

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._allocate(self.khat)

    def _allocate(self, fill: Sequence[float]) -> None:
        size = self._grid[0]
        # _mem[i][c]: the latest value written in cell c; _prev[i][c]: the one before it
        self._mem = [[float(fill[i])] * size for i in range(self.n)]
        self._prev = [[float(fill[i])] * size for i in range(self.n)]
        self._last: int | None = None           # latest grid index written
        self._t_prev: float | None = None       # previous sample time and its s E
        self._se_prev = [0.0] * self.n
        self._restart = False

    def restart(self) -> None:  # noqa: D102
        self._restart = True

    @property
    def memory(self) -> list[list[float]]:
        """Return the stored estimate per joint and cell; cell c holds phase c T / N."""
        return [list(row) for row in self._mem]

    def _recall(self, i: int, n: int) -> float:
        """Return mu_{n-N}: the value of grid point n one period ago."""
        c = n % self._grid[0]
        last = self._last
        return self._prev[i][c] if last is not None and n <= last else self._mem[i][c]

    def _recalled(self, i: int, n: int) -> float:
        """Return R_n (filtered with [1/4 1/2 1/4] when memory_filter is set)."""
        if self.filtered and self._grid[0] > 2:
            return (0.25 * self._recall(i, n - 1) + 0.5 * self._recall(i, n)
                    + 0.25 * self._recall(i, n + 1))
        return self._recall(i, n)

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        signs, errors = self._signed_errors(x, v, ref, u)
        se = [signs[i] * errors[i] for i in range(self.n)]
        size, width = self._grid
        q = t / width
        g = int(round(q))
        on_grid = abs(q - g) <= _ON_GRID
        if not on_grid:
            g = math.floor(q)
        if self._restart:        # no step from the last sample: this one starts again
            self._restart = False
            if self._last is not None:
                self._t_prev, self._last = None, min(self._last, g - 1)
        t_prev, last = self._t_prev, self._last
        first = g if last is None else max(last + 1, g - size + 1)
        phi = 0.0 if on_grid else q - g
        for i in range(self.n):      # anti-windup: no update that saturates the command
            if se[i] and self._saturates(i, self._at(i, g, phi) - self.gain * se[i], signs[i]):
                se[i] = 0.0
        for n in range(first, g + 1):
            on_sample = n == g and on_grid or t_prev is None
            theta = 1.0 if on_sample else min(max((n * width - t_prev) / (t - t_prev), 0.0), 1.0)
            c = n % size
            for i in range(self.n):
                inc = se[i] if on_sample else (1.0 - theta) * self._se_prev[i] + theta * se[i]
                value = self._clip(i, self._recalled(i, n) - self.gain * inc)
                self._prev[i][c] = self._mem[i][c]
                self._mem[i][c] = value
            self._last = n
        if on_grid and first <= g:      # a sample on its new grid point: khat_k = mu_g
            for i in range(self.n):
                self.khat[i] = self._mem[i][g % size]
        else:
            for i in range(self.n):
                self.khat[i] = self._clip(i, self._at(i, g, phi) - self.gain * se[i])
        self._t_prev, self._se_prev = t, se
        return list(self.khat)

    def _at(self, i: int, g: int, phi: float) -> float:
        """Return the recalled law at a sample a fraction ``phi`` past grid point g."""
        recalled = self._recalled(i, g)
        if phi:
            recalled = (1.0 - phi) * recalled + phi * self._recalled(i, g + 1)
        return recalled

    @property
    def label(self) -> str:  # noqa: D102
        suffix = (' filtered' if self.filtered else '') + (' projected' if self.projected else '')
        return f'periodic T={self.period:g} P={self.gain:g}' + suffix


class StatePeriodicLaw(_MemoryLaw):
    r"""
    State-periodic law :math:`\hat k(x) = \hat k_{prev}(x) - P s E` on a table over position.

    The table has cells of width ``cell_size`` (m), indexed by ``x mod position_period`` when
    that is > 0, else over [position_min, position_max] (clamped at the ends); before the
    first pass every cell holds ``khat_initial``.  The value a cell recalls is the one stored
    there on the previous pass (snapshotted when the cell is entered), never the value written
    a sample ago: re-reading the cell being overwritten every sample diverges.

    **Update at a sample** in cell c: :math:`\mu_c = R_c - P s_k E_k`, :math:`\hat k_k = \mu_c`
    (further samples in the same cell rewrite it from the same snapshot: P s E is never
    added twice).  The memory is indexed by position, so the sample times do not matter,
    except that a sample that jumped over cells (a late sample, or fast motion) writes each
    cell it crossed, the j-th of d with
    :math:`R - P[(1 - j/d) s_{k-1} E_{k-1} + (j/d) s_k E_k]`, so that no cell keeps a value
    one pass older than its neighbours.  Projection: as for :class:`PeriodicAdaptiveLaw`
    (``memory_projection``, off by default).
    """

    law = 'state_periodic'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.cell = float(params['cell_size'])
        self.spatial_period = float(params['position_period'])
        self.x_min = float(params['position_min'])
        self.x_max = float(params['position_max'])
        span = self.spatial_period if self.spatial_period > 0.0 else self.x_max - self.x_min
        if span <= 0.0:
            raise ValueError('estimator.position_max must be above position_min')
        size = max(1, int(math.ceil(span / self.cell)))
        # a span that is not a whole number of cells ends in a shorter cell, which a move can
        # cross on top of the |dx| / cell_size + 1 whole ones
        self._short = 1 if span - (size - 1) * self.cell < (1.0 - 1e-9) * self.cell else 0
        if hasattr(self, '_table') and len(self._table[0]) != size:
            self._allocate(size, self.khat)
        self._size = size

    def _allocate(self, size: int, fill: Sequence[float]) -> None:
        self._table = [[float(fill[i])] * size for i in range(self.n)]
        self._recalled = [[float(fill[i])] * size for i in range(self.n)]
        self._cell = [-1] * self.n
        self._x_prev = [0.0] * self.n
        self._se_prev = [0.0] * self.n

    def restart(self) -> None:  # noqa: D102
        self._cell = [-1] * self.n      # the next sample fills no crossed cells

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self._allocate(self._size, self.khat)

    @property
    def memory(self) -> list[list[float]]:
        """Return the stored estimate per joint and position cell."""
        return [list(row) for row in self._table]

    def _index(self, x: float) -> int:
        size = len(self._table[0])
        if self.spatial_period > 0.0:
            return int((x % self.spatial_period) / self.cell) % size
        return min(max(int((x - self.x_min) / self.cell), 0), size - 1)

    def _crossed(self, i: int, c: int, x: float) -> int:
        """Return how many cells joint i moved through from its previous cell to cell c."""
        prev = self._cell[i]
        if prev < 0 or prev == c:
            return 0
        size = len(self._table[0])
        dx = x - self._x_prev[i]
        ahead = (c - prev) % size if dx >= 0.0 else (prev - c) % size
        if self.spatial_period <= 0.0 and (c - prev) * dx < 0.0:
            return 1            # clamped at an end of the plain table
        # a boundary rounding can make a tiny move look like a whole turn: bound by |dx|
        return min(ahead, int(abs(dx) / self.cell) + 1 + self._short)

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        signs, errors = self._signed_errors(x, v, ref, u)
        size = len(self._table[0])
        for i in range(self.n):
            se = signs[i] * errors[i]
            c = self._index(x[i])
            d = self._crossed(i, c, x[i])
            step = 1 if x[i] >= self._x_prev[i] else -1
            table, recalled = self._table[i], self._recalled[i]
            base = table[c] if c != self._cell[i] else recalled[c]  # what cell c recalls
            if se and self._saturates(i, base - self.gain * se, signs[i]):
                se = 0.0                # anti-windup: no update that saturates the command
            for j in range(1, d):       # cells jumped over, in the order they were crossed
                cj = (c - (d - j) * step) % size
                recalled[cj] = table[cj]
                theta = j / d
                inc = (1.0 - theta) * self._se_prev[i] + theta * se
                table[cj] = self._clip(i, recalled[cj] - self.gain * inc)
            if c != self._cell[i]:
                recalled[c] = table[c]
                self._cell[i] = c
            k = self._clip(i, recalled[c] - self.gain * se)
            table[c] = k
            self.khat[i] = k
            self._x_prev[i], self._se_prev[i] = x[i], se
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        mod = f' x mod {self.spatial_period:g}' if self.spatial_period > 0.0 else ''
        proj = ' projected' if self.projected else ''
        return f'state table P={self.gain:g} cell={self.cell:g}{mod}{proj}'
