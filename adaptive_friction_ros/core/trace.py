"""
Per-step traces of a closed-loop run (offline, lockstep ROS or read back from a bag).

Row k holds the state at step k (time ``t[k]``, positions ``x``, velocities ``v``), the
reference sample (``xd``, ``vd``, ``ad``), the estimate ``khat`` computed from that state,
the true Coulomb level ``kc`` at step k and the command ``u`` computed at step k.  Arrays
are ``(K,)`` for ``t`` and ``(K, n)`` otherwise, one column per joint in ``joints`` order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ['Trace', 'FIELDS']

FIELDS = ('x', 'v', 'xd', 'vd', 'ad', 'khat', 'kc', 'u')


@dataclass
class Trace:
    """Arrays of one run, plus ``meta`` (reference params, estimator/controller labels)."""

    scenario: str
    joints: list[str]
    dt: float
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    xd: np.ndarray
    vd: np.ndarray
    ad: np.ndarray
    khat: np.ndarray
    kc: np.ndarray
    u: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """Return the number of recorded steps K."""
        return int(self.t.shape[0])

    @property
    def error(self) -> np.ndarray:
        """Tracking error x - xd, shape (K, n)."""
        return self.x - self.xd

    def window(self, t0: float, t1: float | None = None) -> np.ndarray:
        """Boolean mask of the rows with t0 <= t (< t1 when given)."""
        mask = self.t >= t0 - 1e-12
        if t1 is not None:
            mask &= self.t < t1 - 1e-12
        return mask

    def save(self, path: str | Path) -> Path:
        """
        Write the trace to a compressed ``.npz`` file; return the path written.

        numpy appends ``.npz`` to a name without it; the path returned is the file's own.
        """
        path = Path(path)
        if path.suffix != '.npz':
            path = path.with_name(path.name + '.npz')
        arrays = {name: getattr(self, name) for name in FIELDS}
        np.savez_compressed(path, t=self.t, **arrays,
                            header=np.array(json.dumps({
                                'scenario': self.scenario, 'joints': self.joints,
                                'dt': self.dt, 'meta': self.meta})))
        return path

    @classmethod
    def load(cls, path: str | Path) -> 'Trace':
        """Read a trace written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as data:
            header = json.loads(str(data['header']))
            arrays = {name: data[name] for name in FIELDS}
            return cls(scenario=header['scenario'], joints=list(header['joints']),
                       dt=float(header['dt']), t=data['t'], meta=header['meta'], **arrays)

    @classmethod
    def from_rows(cls, *, scenario: str, joints: list[str], dt: float,
                  rows: dict[str, list], meta: dict[str, Any] | None = None) -> 'Trace':
        """Build a trace from per-step lists: ``rows['t']`` and one list per field."""
        n = len(joints)
        arrays = {name: np.asarray(rows[name], dtype=float).reshape(-1, n)
                  for name in FIELDS}
        return cls(scenario=scenario, joints=list(joints), dt=float(dt),
                   t=np.asarray(rows['t'], dtype=float), meta=dict(meta or {}), **arrays)
