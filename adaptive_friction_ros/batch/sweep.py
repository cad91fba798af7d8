"""
A sweep: load every run's scenario, run them (batched where possible), one metrics row each.

:func:`load_runs` builds the validated scenario of every setting (each axis value checked
alone first, so a bad value is named by its ``--grid``); :func:`run_sweep` runs them with
:func:`~adaptive_friction_ros.batch.runner.run_all`, over ``jobs`` worker processes when
asked (each takes whole chunks of one batch group), and returns per run the metrics.json
object of :func:`~adaptive_friction_ros.core.metrics.compute_metrics` and its engine.
"""

from __future__ import annotations

import multiprocessing
from typing import Any, Callable, Sequence

from adaptive_friction_ros.batch.grid import Axis, overrides
from adaptive_friction_ros.batch.runner import CHUNK_ELEMENTS, plan, run_all
from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario, Scenario, ScenarioError

__all__ = ['check_axes', 'load_runs', 'run_sweep', 'SweepError']

Progress = Callable[[int, int], None]

#: The scenarios of the sweep a forked worker reads (set before the pool starts).
_SCENARIOS: list[Scenario] = []


class SweepError(ValueError):
    """A sweep that cannot run (a bad setting); the message is one line."""


def check_axes(scenario: str, sets: Sequence[str], axes: Sequence[Axis]) -> None:
    """Load the scenario once per axis value alone: a bad value is named by its axis."""
    try:
        load_scenario(scenario, list(sets))
    except ScenarioError as exc:
        raise SweepError(str(exc)) from None
    for axis in axes:
        for value in axis.values:
            try:
                load_scenario(scenario, list(sets) + overrides([(axis.key, value)]))
            except ScenarioError as exc:
                raise SweepError(f'--grid {axis.key}: value {value!r}: {exc}') from None


def load_runs(scenario: str, sets: Sequence[str], runs: Sequence[Sequence[tuple[str, Any]]],
              *, duration: float | None = None) -> list[Scenario]:
    """Return the validated scenario of every run (``sets`` first, then the run's values)."""
    out = []
    for run in runs:
        try:
            out.append(load_scenario(scenario, list(sets) + overrides(run), duration=duration))
        except ScenarioError as exc:
            where = ', '.join(f'{k}={v!r}' for k, v in run)
            raise SweepError(f'run {where}: {exc}') from None
    return out


def _metrics(indices: Sequence[int]) -> list[tuple[int, dict[str, Any], str]]:
    """Run the scenarios ``indices`` of the sweep and return (index, metrics, engine)."""
    scenarios = [_SCENARIOS[i] for i in indices]
    rows = []
    for j, trace, engine in run_all(scenarios, chunk_elements=CHUNK_ELEMENTS * 4):
        rows.append((indices[j], compute_metrics(trace, source='offline', mode='offline'),
                     engine))
    return rows


def run_sweep(scenarios: Sequence[Scenario], *, jobs: int = 1,
              progress: Progress | None = None) -> list[tuple[dict[str, Any], str]]:
    """Return (metrics, engine) of every run, in run order."""
    global _SCENARIOS
    _SCENARIOS = list(scenarios)
    work = plan(_SCENARIOS)
    tasks = list(work.chunks) + [[i] for i in sorted(work.fallback)]
    results: dict[int, tuple[dict[str, Any], str]] = {}
    total = len(_SCENARIOS)
    pool = None
    try:
        if jobs <= 1 or len(tasks) <= 1:
            mapped = map(_metrics, tasks)
        else:
            pool = multiprocessing.get_context('fork').Pool(min(jobs, len(tasks)))
            mapped = pool.imap_unordered(_metrics, tasks)
        for rows in mapped:
            for i, metrics, engine in rows:
                results[i] = (metrics, engine)
            if progress is not None:
                progress(len(results), total)
        if pool is not None:
            pool.close()
            pool.join()
            pool = None
    finally:
        if pool is not None:    # an error or an interrupt: stop the workers now
            pool.terminate()
            pool.join()
        _SCENARIOS = []
    if len(results) != total:
        raise SweepError(f'{total - len(results)} runs returned no result')
    return [results[i] for i in range(total)]
