"""
The section-4 laws driven by the sliding variable E: shared parts, the gradient baseline.

``s_k`` is the controller's ``s_k`` at the same step: ``sgn(v_k)`` while moving, at rest the
sign of the sliding-surface push :func:`~adaptive_friction_ros.core.sliding.sliding_push`
of (x_k, v_k, ref_k), through the controller's own
:func:`~adaptive_friction_ros.core.control.compensation_sign`.

Anti-windup (conditional integration, as in an anti-windup PID): while the actuator is
saturated the loop is open and E says nothing about friction, so these laws do not learn
from it.  A joint holds (E counts as 0: the gradient estimate stays, a periodic law replays
the value it recalls) when the effort applied over the last step was at ``effort_limit``,
or when its update would drive this step's command ``khat s + push`` (the controller's own,
computed with the same arithmetic) past ``effort_limit``.  Without the second rule the first
sample of an unreachable step writes ``P s E`` of a huge E into the memory.  The Lyapunov
estimator needs no such rule: it integrates the applied effort.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.control import compensation_sign
from adaptive_friction_ros.core.estimator_base import Estimator, Ref
from adaptive_friction_ros.core.sliding import sliding_error, sliding_push

__all__ = ['SlidingLaw', 'GradientLaw']


class SlidingLaw(Estimator):
    """
    Shared parts of the section-4 laws, driven by the sliding variable E (need /reference).

    ``s_k`` and ``E_k`` come from (x_k, v_k, ref_k) exactly as the sliding-surface controller
    computes them at the same step (``alpha``, ``lambda``, ``mass`` must be the controller's;
    the scenario loader checks it), so the estimate is learnt in the direction in which it
    is applied.  ``direction`` holds the ``s_k`` of the last update.
    """

    needs_reference = True

    def retune(self, params: Mapping[str, Any]) -> None:  # noqa: D102
        super().retune(params)
        self.alpha = float(params['alpha'])
        self.mass = float(params['mass'])
        self.effort_limit = [float(e) for e in params['effort_limit']]
        self._intent = self.sign_mode == 'intent'

    def reset(self) -> None:  # noqa: D102
        super().reset()
        self.direction = [0.0] * self.n
        self.held = [False] * self.n

    def _signed_errors(self, x: Sequence[float], v: Sequence[float], ref: Ref,
                       u: Sequence[float]) -> tuple[list[float], list[float]]:
        """
        Return (s_k, E_k) per joint; s_k is also kept in ``direction``.

        E_k is 0 for a joint whose applied effort ``u`` (over the last step) was at its
        ``effort_limit`` (anti-windup, see the module docstring); ``held`` says which.  The
        sliding-surface push of every joint is kept for :meth:`_saturates`.
        """
        pos, vel, acc = ref
        lam, signs, errors, pushes = self.lam, [], [], []
        for i in range(self.n):
            lim = self.effort_limit[i]
            self.held[i] = lim > 0.0 and abs(u[i]) >= lim
            errors.append(0.0 if self.held[i] else
                          sliding_error(x[i], v[i], pos[i], vel[i], lam))
            # same arithmetic as the controller, so s and the command are its own; the push
            # is needed at rest (the intent sign) and for the saturation check only
            push = sliding_push(x[i], v[i], pos[i], vel[i], acc[i], alpha=self.alpha, lam=lam,
                                mass=self.mass) if v[i] == 0.0 or lim > 0.0 else 0.0
            pushes.append(push)
            signs.append(compensation_sign(v[i], push, self._intent))
        self.direction = signs
        self._push = pushes
        return signs, errors

    def _saturates(self, i: int, khat: float, s: float) -> bool:
        """
        Return whether the controller's command with estimate ``khat`` exceeds the limit.

        The command is ``khat s + push`` (the sliding-surface law, as the controller computes
        it at this step); a law whose update would drive it past ``effort_limit`` holds
        instead (conditional integration), and ``held`` says so.
        """
        lim = self.effort_limit[i]
        if lim > 0.0 and abs(khat * s + self._push[i]) > lim:
            self.held[i] = True
            return True
        return False


class GradientLaw(SlidingLaw):
    r"""
    Constant-parameter gradient law :math:`\hat k' = -\gamma s E` (baseline), Euler in dt.

    ``gamma`` in N/m (khat in N, E in m/s); the estimate is kept in ``[0, khat_max]``.
    """

    law = 'gradient'

    def retune(self, params):  # noqa: D102
        super().retune(params)
        self.gamma = float(params['gradient_gain'])

    def update(self, *, t, dt, x, v, u, ref):  # noqa: D102
        signs, errors = self._signed_errors(x, v, ref, u)
        if dt > 0.0:
            for i in range(self.n):
                k = self._project(i, self.khat[i] - self.gamma * signs[i] * errors[i] * dt)
                if not self._saturates(i, k, signs[i]):
                    self.khat[i] = k
        return list(self.khat)

    @property
    def label(self) -> str:  # noqa: D102
        return f'gradient gamma={self.gamma:g}'
