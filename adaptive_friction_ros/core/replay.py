r"""
Estimators replayed over recorded joint states: no plant, no controller, no reference.

A recorded run gives, per state k, its stamp t_k (integer ns), the positions x_k, the
velocities v_k and the effort u_k applied over the step that ended at t_k
(``JointState.effort``): exactly the inputs of the estimators' update
``khat_k = estimator.update(t=t_k - t_0, dt=t_k - t_{k-1}, x=x_k, v=v_k, u=u_k, ref=None)``
(:mod:`.estimator_base`).  Given the motion, the Lyapunov law's error obeys
:math:`e_{k+1} = (1 - \sigma_k dt / m) e_k` while moving whatever produced u, so any gains
that see motion converge to the friction the states were recorded with, without being told kc.

:func:`replay` runs S settings (validated estimator sections) over the same states: the
settings of the Lyapunov law that share everything but the shapes, gains, initial estimate
and bound run as one :class:`~.lyapunov_batch.LyapunovBatch` (numpy over settings, from
:data:`BATCH_MIN` settings on); any other (another law, the ``difference`` velocity
estimate, a lone setting, ``batch=False``) runs one estimator object per setting, step by
step.  A gap between states longer than ``gap_ns`` (the
estimator node's ``state_timeout`` in realtime) is not integrated, as in the node: the law
restarts from the current estimate.  Laws that need the reference are refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.estimators import LAWS, make_estimator
from adaptive_friction_ros.core.lyapunov_batch import batch_key, LyapunovBatch
from adaptive_friction_ros.core.timebase import seconds
import numpy as np

__all__ = ['ReplayError', 'Replay', 'replay', 'replay_times', 'replay_one', 'BATCH_MIN',
           'BATCH_CHUNK']

#: The fewest settings run as a batch (one setting is quicker as one estimator object).
BATCH_MIN = 2
#: The most settings in one batch (its slopes take settings x states x joints floats).
BATCH_CHUNK = 256


class ReplayError(ValueError):
    """Settings that cannot be replayed on recorded states; the message is one line."""


@dataclass
class Replay:
    """khat (settings, states, joints) and, per setting, how it ran: 'batch' or 'loop'."""

    khat: np.ndarray
    methods: list[str]


def replay_times(stamps_ns: np.ndarray, *,
                 gap_ns: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return (t, dt, restart) of sorted integer-ns stamps, converted as the nodes do.

    ``t_k = seconds(stamp_k - stamp_0)``, ``dt_k = seconds(stamp_k - stamp_{k-1})`` (0 for
    the first state), ``restart_k`` where the gap exceeds ``gap_ns`` > 0 (then dt_k = 0).
    """
    stamps = [int(s) for s in np.asarray(stamps_ns, dtype=np.int64)]
    if not stamps:
        return np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool)
    t = np.array([seconds(s - stamps[0]) for s in stamps])
    dt = np.zeros(len(stamps))
    restart = np.zeros(len(stamps), dtype=bool)
    for k in range(1, len(stamps)):
        gap = stamps[k] - stamps[k - 1]
        if gap_ns and gap > gap_ns:
            restart[k] = True
        else:
            dt[k] = seconds(gap)
    return t, dt, restart


def replay_one(section: Mapping[str, Any], t: np.ndarray, dt: np.ndarray,
               restart: np.ndarray, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Return khat (states, joints) of one estimator object stepped over the states."""
    est = make_estimator(section)
    out = np.empty((len(t), est.n))
    xs, vs, us = x.tolist(), v.tolist(), u.tolist()
    for k in range(len(t)):
        if restart[k]:
            est.restart()
        out[k] = est.update(t=float(t[k]), dt=float(dt[k]), x=xs[k], v=vs[k], u=us[k],
                            ref=None)
    return out


def replay(sections: Sequence[Mapping[str, Any]], stamps_ns: np.ndarray, x: np.ndarray,
           v: np.ndarray, u: np.ndarray, *, gap_ns: int = 0, batch: bool = True,
           progress=None) -> Replay:
    """
    Replay every setting over the states; return their khat and how each ran.

    ``x``, ``v``, ``u`` are (states, joints) arrays in the sections' ``joints`` order.
    ``progress(done, total)`` is called after each batch or loop setting.
    """
    if not sections:
        raise ReplayError('no settings to replay')
    for p in sections:
        if LAWS[p['law']].needs_reference:
            raise ReplayError(f'estimator law {p["law"]} needs the reference; replay runs '
                              'laws that use only the joint states (lyapunov, fixed)')
        if len(p['joints']) != x.shape[1]:
            raise ReplayError(f'{len(p["joints"])} estimator joints, {x.shape[1]} recorded')
    t, dt, restart = replay_times(stamps_ns, gap_ns=gap_ns)
    khat = np.empty((len(sections), len(t), x.shape[1]))
    methods = [''] * len(sections)
    groups: dict[Any, list[int]] = {}
    for i, p in enumerate(sections):
        key = batch_key(p) if batch else None
        groups.setdefault(key if key is not None else ('loop', i), []).append(i)
    done = 0
    for key, members in groups.items():
        if key[0] == 'loop' or len(members) < BATCH_MIN:
            for i in members:
                khat[i] = replay_one(sections[i], t, dt, restart, x, v, u)
                methods[i] = 'loop'
        else:
            for start in range(0, len(members), BATCH_CHUNK):   # bounded memory
                chunk = members[start:start + BATCH_CHUNK]
                khat[chunk] = LyapunovBatch([sections[i] for i in chunk]).run(
                    dt, x, v, u, restart)
            for i in members:
                methods[i] = 'batch'
        done += len(members)
        if progress is not None:
            progress(done, len(sections))
    return Replay(khat=khat, methods=methods)
