"""
PNG figures of a closed-loop trace (matplotlib, Agg backend, no display, no rclpy).

:func:`write_figures` writes the four standard figures of one run (tracking, friction
estimate, effort, tracking error); :func:`write_comparison` overlays several runs (the
paper's figure comparisons in the ``reproduce`` report).  Long traces are decimated for
plotting with a min/max envelope per bucket, so peaks survive and 10 000 samples plot fast.
"""

from __future__ import annotations

import os
from pathlib import Path
import textwrap
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.metrics import (CHATTER_HZ, effort_hf_rms,
                                                friction_reversal_steps,
                                                friction_reversals_per_s)
import numpy as np

__all__ = ['FIGURES', 'write_figures', 'write_comparison', 'units_for']

#: File names written by :func:`write_figures`, in order.
FIGURES = ('tracking.png', 'khat.png', 'effort.png', 'error.png')

_MAX_POINTS = 2000      # buckets per plotted series (each keeps its min and max)
_DPI = 100
_PANEL_W, _PANEL_H = 8.0, 2.6   # inches per joint panel


def _pyplot():
    """Import pyplot on the Agg backend (never opens a display)."""
    os.environ.setdefault('MPLBACKEND', 'Agg')
    import matplotlib
    matplotlib.use('Agg', force=True)
    import matplotlib.pyplot as plt
    return plt


def units_for(trace: Any) -> tuple[str, str]:
    """
    Return (position unit, effort unit) of a trace's plant.

    The two-link arm is revolute (rad, N m); the single mass is linear (m, N).  The model is
    read from ``meta['plant']['model']`` when present (not for an MJCF plant), else guessed
    from the joint count.
    """
    meta = getattr(trace, 'meta', None) or {}
    plant = meta.get('plant') if isinstance(meta, Mapping) else None
    model = plant.get('model') if isinstance(plant, Mapping) else meta.get('model')
    if isinstance(plant, Mapping) and plant.get('backend') == 'mujoco':
        model = None            # an MJCF: its joints' kinds are not in the trace
    if model is None:
        model = 'two_link' if len(trace.joints) >= 2 else 'single_mass'
    return ('rad', 'N m') if model == 'two_link' else ('m', 'N')


def _decimate(t: np.ndarray, y: np.ndarray, max_points: int = _MAX_POINTS):
    """Min/max-envelope decimation of one series; returns (t, y) with <= 2*max_points points."""
    k = len(t)
    if k <= 2 * max_points:
        return t, y
    b = -(-k // max_points)                     # bucket length (ceil)
    m = -(-k // b)                              # number of buckets
    pad = np.full(m * b, np.nan)
    pad[:k] = y
    pad[~np.isfinite(pad)] = np.nan
    rows = pad.reshape(m, b)
    base = np.arange(m) * b
    lo = base + np.argmin(np.where(np.isnan(rows), np.inf, rows), axis=1)
    hi = base + np.argmax(np.where(np.isnan(rows), -np.inf, rows), axis=1)
    idx = np.unique(np.concatenate([lo, hi, [0, k - 1]]))
    idx = idx[idx < k]
    return t[idx], y[idx]


def _labels(trace: Any, title: str | None) -> str:
    """Figure super-title: scenario (or ``title``), then the estimator and controller labels."""
    meta = getattr(trace, 'meta', None) or {}
    head = str(title or trace.scenario or 'run')
    parts = []
    for key in ('estimator', 'controller'):
        label = meta.get(key) if isinstance(meta, Mapping) else None
        if isinstance(label, str) and label:
            parts.append(f'{key}: {label}')
    line = '  |  '.join(parts)
    if len(line) > 90:          # one label per line rather than a clipped title
        line = '\n'.join(textwrap.shorten(p, 110) for p in parts)
    return head + ('\n' + line if parts else '')


def _panels(plt, n: int, suptitle: str):
    """One figure with n stacked panels sharing the time axis."""
    fig, axes = plt.subplots(n, 1, sharex=True, squeeze=False,
                             figsize=(_PANEL_W, 0.9 + _PANEL_H * n), dpi=_DPI)
    fig.suptitle(suptitle, fontsize=10)
    return fig, [ax[0] for ax in axes]


def _finish(fig, axes, path: Path) -> Path:
    """Label the time axis, lay out and save a figure, then close it."""
    axes[-1].set_xlabel('time t [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc='best', fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def _floor(err: np.ndarray) -> float:
    """Display floor of a log-scale error plot: exact zeros would squash the axis."""
    pos = err[np.isfinite(err) & (err > 0)]
    return max(float(np.percentile(pos, 0.5)), 1e-15) if pos.size else 1e-12


def _col(a: Any, j: int) -> np.ndarray:
    """Column j of a (K, n) array as float."""
    return np.asarray(a, dtype=float)[:, j]


def _mark_chatter(ax: Any, t: np.ndarray, u: np.ndarray, khat: np.ndarray, dt: float,
                  eff_u: str) -> None:
    """Mark the friction-term reversals on an effort panel; state the last 2 s's chatter."""
    flips = friction_reversal_steps(u, khat)
    if flips.size:
        # every reversal, undecimated: chatter is what decimation would hide
        ax.plot(t[flips], u[flips], '|', color='C3', ms=7, mew=1.0,
                label=f'friction-term reversal ({flips.size})')
    last2 = t >= t[-1] + dt - 2.0 if t.size else t.astype(bool)
    span = min(2.0, float(t[-1] - t[0] + dt)) if t.size else 0.0
    rate = friction_reversals_per_s(u[last2], khat[last2], span)
    hf = effort_hf_rms(u[last2], dt)
    if rate is not None and hf is not None:
        ax.text(0.01, 0.03, f'last 2 s: {rate:g} reversals/s, {hf:.3g} {eff_u} RMS above '
                f'{CHATTER_HZ:g} Hz', transform=ax.transAxes, fontsize=8, color='C3')


def write_figures(trace: Any, out_dir: str | os.PathLike, *,
                  title: str | None = None) -> list[Path]:
    """
    Write tracking.png, khat.png, effort.png and error.png of a trace into out_dir.

    ``trace`` is a :class:`core.trace.Trace` (t in s; x, xd in m or rad; khat, kc, u in N or
    N m).  One panel per joint.  ``title`` replaces the scenario name in the figure titles.
    Returns the paths written, in the order of :data:`FIGURES`.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(trace.t, dtype=float)
    joints = list(trace.joints)
    n = len(joints)
    pos_u, eff_u = units_for(trace)
    head = _labels(trace, title)
    written: list[Path] = []

    fig, axes = _panels(plt, n, f'Tracking -- {head}')
    for j, (ax, name) in enumerate(zip(axes, joints)):
        ax.plot(*_decimate(t, _col(trace.xd, j)), 'k--', lw=1.0, label='reference $x_d$')
        ax.plot(*_decimate(t, _col(trace.x, j)), color='C0', lw=1.2, label='position $x$')
        ax.set_ylabel(f'{name} position [{pos_u}]')
    written.append(_finish(fig, axes, out / FIGURES[0]))

    fig, axes = _panels(plt, n, f'Friction estimate -- {head}')
    for j, (ax, name) in enumerate(zip(axes, joints)):
        ax.plot(*_decimate(t, _col(trace.kc, j)), 'k--', lw=1.0, label='true $k_c$')
        ax.plot(*_decimate(t, _col(trace.khat, j)), color='C3', lw=1.2,
                label=r'estimate $\hat{k}_c$')
        ax.set_ylabel(f'{name} friction level [{eff_u}]')
    written.append(_finish(fig, axes, out / FIGURES[1]))

    fig, axes = _panels(plt, n, f'Effort command -- {head}')
    for j, (ax, name) in enumerate(zip(axes, joints)):
        u, khat = _col(trace.u, j), _col(trace.khat, j)
        ax.plot(*_decimate(t, u), color='C2', lw=0.8, label='effort $u$')
        _mark_chatter(ax, t, u, khat, trace.dt, eff_u)
        ax.set_ylabel(f'{name} effort [{eff_u}]')
    written.append(_finish(fig, axes, out / FIGURES[2]))

    fig, axes = _panels(plt, n, f'Tracking error -- {head}')
    for j, (ax, name) in enumerate(zip(axes, joints)):
        err = np.abs(_col(trace.x, j) - _col(trace.xd, j))
        ax.semilogy(*_decimate(t, np.maximum(err, _floor(err))), color='C1', lw=0.8,
                    label='$|x - x_d|$')
        ax.set_ylabel(f'{name} error |e| [{pos_u}]')
    written.append(_finish(fig, axes, out / FIGURES[3]))
    return written


_WHAT = {
    'error': ('|x - x_d|', 'pos'),
    'khat': (r'$\hat{k}_c$', 'eff'),
    'x': ('position x', 'pos'),
}


def write_comparison(traces: Mapping[str, Any], out_path: str | os.PathLike, *,
                     what: str = 'error', title: str | None = None) -> Path:
    """
    Overlay several traces in one figure (one panel per joint) and save it to out_path.

    ``traces`` maps a legend label to a Trace; all traces must have the same joint count.
    ``what`` is ``'error'`` (|x - xd|, log scale), ``'khat'`` (estimate, with each run's true
    kc dashed) or ``'x'`` (position, with the first run's reference dashed).
    """
    if what not in _WHAT:
        raise ValueError(f"what must be one of {', '.join(_WHAT)}, not {what!r}")
    if not traces:
        raise ValueError('no traces to compare')
    plt = _pyplot()
    items: Sequence[tuple[str, Any]] = list(traces.items())
    first = items[0][1]
    joints = list(first.joints)
    n = len(joints)
    for label, tr in items:
        if len(tr.joints) != n:
            raise ValueError(f'{label}: {len(tr.joints)} joints, expected {n}')
    pos_u, eff_u = units_for(first)
    ylabel, kind = _WHAT[what]
    unit = pos_u if kind == 'pos' else eff_u
    head = title or ' vs '.join(label for label, _ in items)
    fig, axes = _panels(plt, n, f'{ylabel} -- {head}')
    for j, (ax, name) in enumerate(zip(axes, joints)):
        for i, (label, tr) in enumerate(items):
            t = np.asarray(tr.t, dtype=float)
            color = f'C{i % 10}'
            if what == 'error':
                err = np.abs(_col(tr.x, j) - _col(tr.xd, j))
                y = np.maximum(err, _floor(err))
                ax.semilogy(*_decimate(t, y), color=color, lw=0.8, label=label)
            elif what == 'khat':
                ax.plot(*_decimate(t, _col(tr.khat, j)), color=color, lw=1.2, label=label)
                ax.plot(*_decimate(t, _col(tr.kc, j)), color=color, ls='--', lw=0.8,
                        alpha=0.7, label=f'{label}: true $k_c$')
            else:
                if i == 0:
                    ax.plot(*_decimate(t, _col(tr.xd, j)), 'k--', lw=1.0,
                            label='reference $x_d$')
                ax.plot(*_decimate(t, _col(tr.x, j)), color=color, lw=1.0, label=label)
        ax.set_ylabel(f'{name} [{unit}]')
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return _finish(fig, axes, out)
