"""
:class:`WindowedHistogram`: percentiles of the last N samples, one store per sample.

The nodes report p50/p99 figures (period jitter, latency, cycle cost) on /diagnostics at
1 Hz, and add a sample to each figure every cycle: up to nine adds a cycle in the composed
graph, so the add is what has to be cheap.  A sample is one store into a ring of the last
``window`` values (0.17 us warm; the bin counts this replaced cost 0.9 us warm and about
2.5 us inside a running graph, where 160 kB of counts are out of the cache).  A report
selects the ranks it needs from the ring with ``np.partition`` (O(N): 20-30 us warm for
4096 samples, 65-135 us cold), once a second, where the old full sort with
``np.percentile`` took about a millisecond.
"""

from __future__ import annotations

import array

import numpy as np

__all__ = ['WindowedHistogram']


class WindowedHistogram:
    """
    Percentiles of the last ``window`` samples, in bins of ``bin_width`` from 0 to ``limit``.

    A percentile is the upper edge of the bin its sample falls in (resolution
    ``bin_width``; a sample below 0 counts in the first bin); a sample at or above the last
    bin's lower edge (``limit``, rounded up to a bin) reports the largest sample of the
    window instead, so an outlier is not hidden at ``limit``.
    """

    def __init__(self, *, window: int, bin_width: float, limit: float) -> None:
        if window < 1 or bin_width <= 0.0 or limit <= bin_width:
            raise ValueError('need window >= 1 and 0 < bin_width < limit')
        self.window = int(window)
        self.bin_width = float(bin_width)
        self.bins = int(np.ceil(limit / bin_width)) + 1
        self._ring = array.array('d', bytes(8 * self.window))   # slot k: sample k mod N
        self.samples = 0

    def add(self, value: float) -> None:
        """Add one sample (the oldest leaves when the window is full)."""
        self._ring[self.samples % self.window] = value
        self.samples += 1

    def __len__(self) -> int:
        return min(self.samples, self.window)

    def percentile(self, q: float) -> float | None:
        """Return the q-th percentile of the window (q in 0..100); None when it is empty."""
        return self.percentiles(q)[0]

    def percentiles(self, *qs: float) -> list[float | None]:
        """
        Return the ``qs``-th percentiles of the window (each in 0..100; None when empty).

        The q-th percentile is the sample of rank ``max(1, ceil(q n / 100))`` among the
        window's ``n`` samples (the nearest-rank rule), reported as its bin's upper edge.
        """
        n = len(self)
        if not n:
            return [None] * len(qs)
        ranks = [max(1, int(np.ceil(q / 100.0 * n))) for q in qs]
        window = np.frombuffer(self._ring, dtype=np.float64, count=n)
        chosen = np.partition(window, sorted({r - 1 for r in ranks}))
        last = self.bins - 1
        out: list[float | None] = []
        for rank in ranks:
            b = int(float(chosen[rank - 1]) / self.bin_width)
            if b >= last:
                out.append(float(window.max()))
            else:
                out.append((max(b, 0) + 1) * self.bin_width)
        return out
