"""
The estimator interface: :class:`Estimator` (khat per joint, projection), FixedEstimate.

Every estimator is called once per plant state::

    khat = estimator.update(t=t_k, dt=t_k - t_{k-1}, x=x_k, v=v_k, u=u_{k-1}, ref=ref_k)

where ``t`` is the time since the run started (s), ``u`` the effort applied over the step
that ended at ``t_k`` (``JointState.effort``) and ``ref`` the reference sample (positions,
velocities, accelerations) at ``t_k``.  After a gap the caller will not integrate over (a
plant restart, a stall), it calls :meth:`Estimator.restart` and passes ``dt = 0``: the next
sample then starts the law again from the current estimate and memory.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

__all__ = ['Estimator', 'FixedEstimate', 'Ref']

Ref = tuple[Sequence[float], Sequence[float], Sequence[float]]


class Estimator:
    """Base class: holds ``khat`` per joint and the projection to ``[0, khat_max]``."""

    needs_reference = False
    law = 'estimator'

    def __init__(self, params: Mapping[str, Any], *,
                 initial: Sequence[float] | None = None) -> None:
        self.n = len(params['joints'])
        source = initial if initial is not None else params['khat_initial']
        self._initial = [float(k) for k in source]
        self.retune(params)
        self.reset()

    def retune(self, params: Mapping[str, Any]) -> None:
        """Take new (validated) parameters; the current estimate is kept."""
        self.khat_max = [float(k) for k in params['khat_max']]
        self.sign_mode = params['sign_mode']
        self.lam = float(params['lambda'])

    def reset(self) -> None:
        """Return to the initial estimate and forget all memory."""
        self.khat = [min(max(k, 0.0), self.khat_max[i]) for i, k in enumerate(self._initial)]

    def update(self, *, t: float, dt: float, x: Sequence[float], v: Sequence[float],
               u: Sequence[float], ref: Ref | None) -> list[float]:
        """Process the state at step k and return the estimate khat_k (a new list)."""
        raise NotImplementedError

    def restart(self) -> None:
        """Forget the previous sample (not the estimate or the memory): no step from it."""

    def _project(self, i: int, value: float) -> float:
        """Return ``value`` projected on ``[0, khat_max[i]]`` (the one projection rule)."""
        hi = self.khat_max[i]
        return 0.0 if value < 0.0 else (hi if value > hi else value)

    @property
    def label(self) -> str:
        """Short human-readable description, for figure titles and logs."""
        return self.law


class FixedEstimate(Estimator):
    """A constant estimate (0 = no compensation, kc = oracle)."""

    law = 'fixed'

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        return 'fixed khat=' + ','.join(f'{k:g}' for k in self.khat)
