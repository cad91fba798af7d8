"""
Run any list of scenarios: batchable ones grouped and stepped together, the rest one by one.

:func:`plan` sorts runs into groups of one
:func:`~adaptive_friction_ros.batch.groups.batch_key` (split into chunks whose recorded
arrays stay within a memory budget) and the runs that fall back to
:func:`~adaptive_friction_ros.simulator.simulate`; :func:`run_all` runs them and yields
``(index, trace, engine)`` per run (``engine`` is ``'batch'`` or ``'simulate'``), in
completion order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterator, Sequence

from adaptive_friction_ros.batch.engine import run_group
from adaptive_friction_ros.batch.groups import batch_key, fallback_reason
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.trace import Trace
from adaptive_friction_ros.simulator import simulate

__all__ = ['Plan', 'plan', 'run_all', 'CHUNK_ELEMENTS']

#: Recorded floats per field and chunk (steps x runs x joints): 2e6 is 16 MB a field.
CHUNK_ELEMENTS = 2_000_000

#: Called with (runs done, runs in all).
Progress = Callable[[int, int], None]


@dataclass
class Plan:
    """Chunks of run indices to batch, and the runs that fall back (index -> reason)."""

    chunks: list[list[int]] = field(default_factory=list)
    fallback: dict[int, str] = field(default_factory=dict)


def plan(scenarios: Sequence[Scenario], *, chunk_elements: int = CHUNK_ELEMENTS) -> Plan:
    """Group the runs by batch key and split the groups into chunks."""
    groups: dict[tuple, list[int]] = {}
    out = Plan()
    for i, scn in enumerate(scenarios):
        key = batch_key(scn)
        if key is None:
            out.fallback[i] = fallback_reason(scn) or 'not batched'
        else:
            groups.setdefault(key, []).append(i)
    for indices in groups.values():
        scn = scenarios[indices[0]]
        per_run = max(1, scn.steps * len(scn.joints))
        size = max(1, chunk_elements // per_run)
        for start in range(0, len(indices), size):
            out.chunks.append(indices[start:start + size])
    return out


def run_all(scenarios: Sequence[Scenario], *, progress: Progress | None = None,
            chunk_elements: int = CHUNK_ELEMENTS) -> Iterator[tuple[int, Trace, str]]:
    """Yield ``(index, trace, engine)`` for every scenario (batched where it can be)."""
    work = plan(scenarios, chunk_elements=chunk_elements)
    total, done = len(scenarios), 0
    for chunk in work.chunks:
        result = run_group([scenarios[i] for i in chunk])
        for j, i in enumerate(chunk):
            yield i, result.trace(j), 'batch'
        done += len(chunk)
        if progress is not None:
            progress(done, total)
    for i in sorted(work.fallback):
        yield i, simulate(scenarios[i]), 'simulate'
        done += 1
        if progress is not None:
            progress(done, total)
