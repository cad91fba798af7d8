"""
Heatmaps of a sweep (matplotlib, Agg backend, no display, no rclpy).

:func:`write_heatmaps` draws, for khat's settling time, the steady-state error and the RMS
tracking error (each the worst joint's), one figure: the first swept axis across, the
second up, one panel per value of the third axis (columns) and of the further axes (rows).
Runs whose khat never settled are grey and crossed in every panel.  A ``--random`` sweep
is drawn as scatter plots over the same two axes.  A sweep of one axis is drawn as a
single row of cells.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any, Sequence

from adaptive_friction_ros.batch.table import main_value
from adaptive_friction_ros.plots import _pyplot
import numpy as np

__all__ = ['write_heatmaps', 'HEATMAPS']

#: (file, metric, title, log colour scale)
HEATMAPS = (('settling_time.png', 'khat_settling_time_s', 'khat settling time (5 %), s', True),
            ('steady_state_error.png', 'steady_state_error', 'steady-state error', True),
            ('rms_error.png', 'rms_error', 'RMS tracking error', True))


def _label(value: Any) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)


def _panels(axes: Sequence[Any]) -> tuple[list[tuple], list[Any]]:
    """Return (row combos of axes[3:], column values of axes[2]) (one each when absent)."""
    cols = axes[2].values if len(axes) > 2 else [None]
    rows = list(itertools.product(*[a.values for a in axes[3:]])) if len(axes) > 3 else [()]
    return rows, cols


def _norm(values: np.ndarray, log: bool):
    from matplotlib.colors import LogNorm, Normalize
    finite = values[np.isfinite(values)]
    if log:
        finite = finite[finite > 0.0]
    if not finite.size:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    if hi <= lo:
        hi = lo * 1.01 + 1e-12
    return LogNorm(lo, hi) if log else Normalize(lo, hi)


def write_heatmaps(out: Path, *, axes: Sequence[Any], runs: Sequence[Sequence[tuple]],
                   metrics: Sequence[dict[str, Any]], random: bool = False) -> list[str]:
    """Write the sweep's figures into ``out``; return their file names."""
    if not axes:
        return []
    plt = _pyplot()
    settle = np.array([math.nan if v is None else v for v in
                       (main_value(m, 'khat_settling_time_s') for m in metrics)])
    lookup = {tuple(v for _, v in run): i for i, run in enumerate(runs)}
    x_axis, y_axis = axes[0], axes[1] if len(axes) > 1 else None
    row_combos, col_values = _panels(axes) if not random else ([()], [None])
    written = []
    for name, key, title, log in HEATMAPS:
        values = np.array([math.nan if v is None else v for v in
                           (main_value(m, key) for m in metrics)])
        norm = _norm(values, log)
        if norm is None:
            continue
        nr, nc = len(row_combos), len(col_values)
        width, height = 3.4 * nc + 1.4, 2.5 * nr + 0.9
        fig, grid = plt.subplots(nr, nc, figsize=(width, height), squeeze=False)
        # fixed margins: constrained layout measured every tick label (seconds a figure)
        fig.subplots_adjust(left=0.9 / width, right=1.0 - 1.3 / width, bottom=0.55 / height,
                            top=1.0 - 0.8 / height, wspace=0.35, hspace=0.55)
        cmap = plt.get_cmap('viridis_r' if key == 'khat_settling_time_s' else 'magma_r').copy()
        cmap.set_bad('#d0d0d0')
        image = None
        for (r, extra), (c, col) in itertools.product(enumerate(row_combos),
                                                      enumerate(col_values)):
            ax = grid[r][c]
            fixed = ([col] if col is not None else []) + list(extra)
            ylen = len(y_axis.values) if y_axis else 1
            if random:
                pick = list(range(len(runs)))
                xs = [runs[i][0][1] for i in pick]
                ys = [runs[i][1][1] for i in pick] if y_axis else [0.0] * len(pick)
                image = ax.scatter(xs, ys, c=values[pick], cmap=cmap, norm=norm, s=14)
                bad = [i for i in pick if not math.isfinite(settle[i])]
                ax.scatter([runs[i][0][1] for i in bad],
                           [runs[i][1][1] if y_axis else 0.0 for i in bad],
                           marker='x', c='k', s=14, linewidths=0.8)
            else:
                cells = np.full((ylen, len(x_axis.values)), np.nan)
                unsettled = []
                for ix, xv in enumerate(x_axis.values):
                    for iy in range(ylen):
                        combo = (xv,) + ((y_axis.values[iy],) if y_axis else ()) + tuple(fixed)
                        i = lookup.get(combo)
                        if i is None:
                            continue
                        cells[iy, ix] = values[i]
                        if not math.isfinite(settle[i]):
                            unsettled.append((ix, iy))
                image = ax.imshow(cells, origin='lower', aspect='auto', cmap=cmap, norm=norm,
                                  interpolation='nearest')
                if unsettled:
                    ax.scatter(*zip(*unsettled), marker='x', c='k', s=10, linewidths=0.6)
                _ticks(ax.set_xticks, ax.set_xticklabels, x_axis.values)
                if y_axis:
                    _ticks(ax.set_yticks, ax.set_yticklabels, y_axis.values)
            heading = ', '.join(f'{a.key.split(".")[-1]}={_label(v)}'
                                for a, v in zip(axes[2:], fixed))
            ax.set_title(heading, fontsize=8)
            ax.set_xlabel(x_axis.key, fontsize=8)
            if y_axis:
                ax.set_ylabel(y_axis.key, fontsize=8)
            ax.tick_params(labelsize=7)
        bar = fig.add_axes((1.0 - 1.0 / width, 0.15, 0.18 / width, 0.7))
        fig.colorbar(image, cax=bar).set_label(title, fontsize=8)
        bar.tick_params(labelsize=7)
        fig.suptitle(f'{title} (worst joint; grey x: khat never settled)', fontsize=9)
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
        written.append(name)
    return written


def _ticks(set_ticks, set_labels, values: Sequence[Any], most: int = 8) -> None:
    step = max(1, math.ceil(len(values) / most))
    idx = list(range(0, len(values), step))
    set_ticks(idx)
    set_labels([_label(values[i]) for i in idx])
