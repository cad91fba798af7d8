"""
When a realtime graph's loop is closed: one rule for the reference and the estimator.

The loop is closed at the first joint state that reports an applied effort (the first
command has reached the plant), or at the state ``START_TIMEOUT_NS`` after the first one
when no effort is reported.  The reference starts its time there (so the graph's start-up,
tens of ms, does not open an error the periodic laws would memorise) and the estimator
starts learning there, on the same state: both clocks are the same.
"""

from __future__ import annotations

from typing import Sequence

__all__ = ['LoopStart', 'START_TIMEOUT_NS']

#: The loop counts as closed this long after the first state even if no effort is reported.
START_TIMEOUT_NS = 500_000_000


class LoopStart:
    """Watch the joint states until the loop is closed (see the module docstring)."""

    def __init__(self) -> None:
        self.first_ns: int | None = None
        self.closed_ns: int | None = None

    @property
    def closed(self) -> bool:
        """Return whether the loop has been closed."""
        return self.closed_ns is not None

    def see(self, stamp_ns: int, effort: Sequence[float] | None) -> str | None:
        """Take one state; return why the loop closes at it (once), else None."""
        if self.closed_ns is not None:
            return None
        if self.first_ns is None:
            self.first_ns = stamp_ns
        if effort is not None and any(e != 0.0 for e in effort):
            why = 'loop closed (first applied effort)'
        elif stamp_ns - self.first_ns >= START_TIMEOUT_NS:
            why = f'no effort reported {START_TIMEOUT_NS / 1e9:g} s after the first state'
        else:
            return None
        self.closed_ns = stamp_ns
        return why
