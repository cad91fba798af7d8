"""
The outputs of a sweep: one flat row a run (results.csv) and the summary (summary.json).

A row holds the run number, the engine that ran it (``batch`` or ``simulate``), the swept
values, and every metric of metrics.json: a per-joint metric is one column for a single
joint (``rms_error``) and one a joint otherwise (``rms_error[joint2]``); ``converged`` is
whether every joint's khat settled (``khat_settling_time_s`` not null).  Empty cells are
nulls (never settled, no steady-state error for a non-square reference).
"""

from __future__ import annotations

import csv
from pathlib import Path
import statistics
from typing import Any, Sequence

__all__ = ['flat_row', 'main_value', 'summary', 'write_csv', 'SKIPPED']

#: metrics.json fields that are the run's identity, not a metric (the same in every row).
SKIPPED = ('scenario', 'source', 'mode', 'joints')


def flat_row(index: int, engine: str, run: Sequence[tuple[str, Any]],
             metrics: dict[str, Any]) -> dict[str, Any]:
    """Return run ``index``'s CSV row: run, engine, swept values, converged, metrics."""
    row: dict[str, Any] = {'run': index, 'engine': engine}
    row.update(dict(run))
    joints = metrics['joints']
    settle = metrics['khat_settling_time_s']
    row['converged'] = all(t is not None for t in settle)
    for key, value in metrics.items():
        if key in SKIPPED:
            continue
        if isinstance(value, list):
            if len(joints) == 1:
                row[key] = value[0]
            else:
                row.update({f'{key}[{j}]': v for j, v in zip(joints, value)})
        else:
            row[key] = value
    return row


def main_value(metrics: dict[str, Any], key: str) -> float | None:
    """
    Return one number for a per-joint metric: its worst joint (the largest), None if any is.

    For ``khat_settling_time_s`` None means that some joint never settled.
    """
    values = metrics[key]
    if any(v is None for v in values):
        return None
    return max(values)


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> Path:
    """Write the rows as CSV (columns in first-seen order, None as an empty cell)."""
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns)
    with path.open('w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ('' if v is None else v) for k, v in row.items()})
    return path


def _stats(values: list[float]) -> dict[str, Any]:
    if not values:
        return {'count': 0}
    return {'count': len(values), 'min': min(values), 'median': statistics.median(values),
            'max': max(values)}


def summary(*, scenario: str, sets: Sequence[str], axes: Sequence[Any], mode: str,
            rows: Sequence[dict[str, Any]], metrics: Sequence[dict[str, Any]],
            fallback: dict[str, int], wall_s: float, figures: Sequence[str]) -> dict[str, Any]:
    """Return summary.json: the sweep's settings, counts, the best run and metric ranges."""
    settle = [main_value(m, 'khat_settling_time_s') for m in metrics]
    converged = [i for i, t in enumerate(settle) if t is not None]
    best = min(converged, key=lambda i: settle[i]) if converged else None
    out: dict[str, Any] = {
        'scenario': scenario, 'set': list(sets), 'mode': mode,
        'axes': {a.key: a.values for a in axes} if mode == 'grid' else
        {a.key: ([a.low, a.high] if a.is_range else a.values) for a in axes},
        'runs': len(rows), 'batched': sum(r['engine'] == 'batch' for r in rows),
        'simulated': sum(r['engine'] == 'simulate' for r in rows),
        'fallback_reasons': dict(fallback), 'converged': len(converged),
        'unconverged': len(rows) - len(converged), 'wall_s': round(wall_s, 3),
        'best_settling': None if best is None else {
            'run': best, 'khat_settling_time_s': settle[best],
            'values': {a.key: rows[best][a.key] for a in axes}},
        'metrics': {}, 'figures': list(figures),
    }
    for key in ('khat_settling_time_s', 'steady_state_error', 'rms_error', 'effort_rms'):
        values = [main_value(m, key) for m in metrics]
        out['metrics'][key] = _stats([v for v in values if v is not None])
    return out
