r"""
Friction estimators: the Lyapunov family, the periodic laws and the baselines; the factory.

The laws live in :mod:`.lyapunov`, :mod:`.periodic_laws` and :mod:`.sliding_laws` (their
interface in :mod:`.estimator_base`); this module names them for ``law`` and builds one.

Every estimator has the same digital interface, called once per plant state::

    khat = estimator.update(t=t_k, dt=t_k - t_{k-1}, x=x_k, v=v_k, u=u_{k-1}, ref=ref_k)

where ``t`` is the time since the run started (s), ``u`` is the effort applied over the step
that ended at ``t_k`` (``JointState.effort``) and ``ref`` is the reference sample (positions,
velocities, accelerations) at ``t_k``.

Direction of friction ``s`` (EQUATIONS.md sections 1, 2 and 4):

* Lyapunov family (section 2): the estimate integrates over the step that ended at ``t_k``,
  so ``s`` is ``sgn(v)`` while moving and, for a mass stuck over the whole step, the
  direction the applied effort pushed (``sgn`` of the friction-free acceleration
  ``M^-1 (u - V - G)``; for a single mass ``sgn(u)``);
* periodic, state-periodic and gradient laws (section 4): ``s_k`` is the controller's
  ``s_k`` at the same step: ``sgn(v_k)`` while moving, at rest the sign of the sliding-surface
  push :func:`~adaptive_friction_ros.core.sliding.sliding_push` of (x_k, v_k, ref_k), through
  the controller's own :func:`~adaptive_friction_ros.core.control.compensation_sign`.

The ``velocity`` sign mode is the paper's literal ``sgn(0) = 0`` (hold while stuck).  The
Lyapunov and gradient estimates are kept in ``[0, khat_max]`` (projection); the periodic
laws are exact and unclipped unless ``memory_projection`` is set.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.estimator_base import Estimator, FixedEstimate
from adaptive_friction_ros.core.lyapunov import LyapunovEstimator
from adaptive_friction_ros.core.periodic_laws import PeriodicAdaptiveLaw, StatePeriodicLaw
from adaptive_friction_ros.core.sliding_laws import GradientLaw

__all__ = ['Estimator', 'LyapunovEstimator', 'PeriodicAdaptiveLaw', 'StatePeriodicLaw',
           'GradientLaw', 'FixedEstimate', 'make_estimator', 'LAWS']


LAWS: dict[str, type[Estimator]] = {
    cls.law: cls for cls in (LyapunovEstimator, PeriodicAdaptiveLaw, StatePeriodicLaw,
                             GradientLaw, FixedEstimate)
}


def make_estimator(params: Mapping[str, Any], *,
                   initial: Sequence[float] | None = None) -> Estimator:
    """
    Build the estimator named by ``params['law']`` from a validated section.

    ``initial`` overrides ``khat_initial`` (used when the law changes at run time, so the
    new law starts from the current estimate).
    """
    return LAWS[params['law']](params, initial=initial)
