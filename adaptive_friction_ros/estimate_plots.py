"""
The figure of ``analyze --estimate``: khat over time per joint, every setting, the truth.

One panel per joint; one line per setting (labelled by its swept values when there are few,
coloured along the settings otherwise); the true kc from ``/plant/friction_truth`` dashed
when the bag has it.  Matplotlib on the Agg backend (no display, no rclpy).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

from adaptive_friction_ros.plots import _decimate, _pyplot
import numpy as np

__all__ = ['write_estimate_figure', 'FIGURE']

#: The file name written into the output directory.
FIGURE = 'estimate_khat.png'
_LEGEND_MAX = 12


def write_estimate_figure(out_dir: str | os.PathLike, t: np.ndarray, khat: np.ndarray, *,
                          joints: Sequence[str], labels: Sequence[str],
                          truth: np.ndarray | None, title: str, unit: str = 'N') -> Path:
    """
    Write ``FIGURE``: khat (settings, states, joints) over t (s), truth (states, joints) dashed.

    Returns the path written.
    """
    plt = _pyplot()
    n = len(joints)
    fig, axes = plt.subplots(n, 1, figsize=(8.0, 2.8 * n + 0.6), sharex=True, squeeze=False)
    count = khat.shape[0]
    cmap = plt.get_cmap('viridis')
    for j, ax in enumerate(axes[:, 0]):
        for i in range(count):
            colour = cmap(i / max(count - 1, 1)) if count > 1 else 'C0'
            tt, yy = _decimate(t, khat[i, :, j])
            ax.plot(tt, yy, color=colour, lw=1.0,
                    label=labels[i] if count <= _LEGEND_MAX else None)
        if truth is not None:
            ax.plot(t, truth[:, j], 'k--', lw=1.2, label='kc (friction_truth)')
        ax.set_ylabel(f'khat {joints[j]} [{unit}]')
        ax.grid(True, alpha=0.3)
        if count <= _LEGEND_MAX or truth is not None:
            ax.legend(loc='lower right', fontsize=7)
    axes[-1, 0].set_xlabel('t [s]')
    note = '' if count <= _LEGEND_MAX else f' ({count} settings, dark to light in order)'
    fig.suptitle(title + note, fontsize=10)
    fig.tight_layout()
    path = Path(out_dir) / FIGURE
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
