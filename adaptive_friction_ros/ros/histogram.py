"""
:class:`WindowedHistogram`: percentiles of the last N samples at O(1) per sample.

The nodes report p50/p99 figures (period jitter, latency, cycle cost) on /diagnostics at
1 Hz.  Sorting the window for each report (``np.percentile`` over thousands of samples)
costs about a millisecond inside the node's only thread, long enough to make the next
cycle late; a histogram kept over the window costs one store and a few counter updates
per sample.  A report reads the counts of blocks of :data:`BLOCK` bins first, then the bins
of one block per percentile: a few kilobytes, where the bins themselves are 160 kB at 1 us
up to 20 ms, which a report once a second finds out of the cache (a cumulative sum over
them took 40-130 us cold).
"""

from __future__ import annotations

import array

import numpy as np

__all__ = ['WindowedHistogram', 'BLOCK']

#: Bins per block of the coarse counts (a power of two: the block of bin b is b >> _SHIFT).
BLOCK = 64
_SHIFT = BLOCK.bit_length() - 1


class WindowedHistogram:
    """
    Histogram of the last ``window`` samples, bins of ``bin_width`` from 0 to ``limit``.

    A sample above ``limit`` counts in the last bin; a percentile is the upper edge of the
    bin it falls in (resolution ``bin_width``; the last bin reports the largest sample of
    the window that fell there, so an outlier is not hidden at ``limit``).
    """

    def __init__(self, *, window: int, bin_width: float, limit: float) -> None:
        if window < 1 or bin_width <= 0.0 or limit <= bin_width:
            raise ValueError('need window >= 1 and 0 < bin_width < limit')
        self.window = int(window)
        self.bin_width = float(bin_width)
        self.bins = int(np.ceil(limit / bin_width)) + 1
        self.counts = array.array('q', bytes(8 * self.bins))
        self.block_counts = array.array('q', bytes(8 * (-(-self.bins // BLOCK))))
        self._ring = array.array('l', bytes(8 * self.window))   # the bin of each sample
        self._over = array.array('d', bytes(8 * self.window))   # values of last-bin samples
        self.samples = 0

    def add(self, value: float) -> None:
        """Add one sample (non-negative; the oldest leaves when the window is full)."""
        b = int(value / self.bin_width)
        if b >= self.bins - 1:
            b = self.bins - 1
        elif b < 0:
            b = 0
        slot = self.samples % self.window
        counts, blocks = self.counts, self.block_counts
        if self.samples >= self.window:
            old = self._ring[slot]
            counts[old] -= 1
            blocks[old >> _SHIFT] -= 1
        self._ring[slot] = b
        self._over[slot] = value if b == self.bins - 1 else 0.0
        counts[b] += 1
        blocks[b >> _SHIFT] += 1
        self.samples += 1

    def __len__(self) -> int:
        return min(self.samples, self.window)

    def percentile(self, q: float) -> float | None:
        """Return the q-th percentile of the window (q in 0..100); None when it is empty."""
        return self.percentiles(q)[0]

    def percentiles(self, *qs: float) -> list[float | None]:
        """
        Return the ``qs``-th percentiles of the window (each in 0..100; None when empty).

        The q-th percentile is the upper edge of the first bin whose cumulative count
        reaches the rank ``max(1, ceil(q n / 100))`` of the window's ``n`` samples (the
        nearest-rank rule); the block counts find that bin's block, its bins the bin.
        """
        n = len(self)
        if not n:
            return [None] * len(qs)
        ranks = [max(1, int(np.ceil(q / 100.0 * n))) for q in qs]
        by_block = np.cumsum(np.frombuffer(self.block_counts, dtype=np.int64))
        counts = np.frombuffer(self.counts, dtype=np.int64)
        out: list[float | None] = []
        for rank, k in zip(ranks, np.searchsorted(by_block, ranks).tolist()):
            left = rank - (int(by_block[k - 1]) if k else 0)      # rank within block k
            b = k * BLOCK + int(np.searchsorted(np.cumsum(counts[k * BLOCK:(k + 1) * BLOCK]),
                                                left))
            if b == self.bins - 1:
                out.append(float(np.frombuffer(self._over, dtype=np.float64, count=n).max()))
            else:
                out.append((b + 1) * self.bin_width)
        return out
