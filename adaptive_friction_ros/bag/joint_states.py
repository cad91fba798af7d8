"""
The recorded joint states of a bag, by joint name: :func:`read_joint_states`.

What an offline estimator needs from a robot's bag: ``/joint_states`` (position, velocity
and the applied effort of every joint, matched by name: a message may list its joints in
any order, and more joints than are used) ordered by stamp, and, when the bag has it, the
true friction ``/plant/friction_truth`` (simulation only; an array in the recorded graph's
joint order, the bag's ``joints`` metadata, else the first state's name order), one row
per state (lockstep: the k-th message; realtime: the last one logged before the next
state, the rule of :mod:`adaptive_friction_ros.core.alignment`).  No reference, estimate
or command is needed.  Bad input raises :class:`BagError` with a one-line message.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import os
from typing import Callable, Sequence

from adaptive_friction_ros.bag.decode import Decoder, fill_by_name, stamp_ns
from adaptive_friction_ros.bag.errors import BagError
from adaptive_friction_ros.bag.reader import read_raw
from adaptive_friction_ros.bag.trace import graph_namespace
from adaptive_friction_ros.bag.types import normalize_type
from adaptive_friction_ros.core import topics
from adaptive_friction_ros.core.alignment import by_order, latest_before, next_arrivals
import numpy as np

__all__ = ['RecordedStates', 'read_joint_states']


@dataclass
class RecordedStates:
    """
    A bag's joint states by name: stamps (int ns, sorted), every joint's arrays, the truth.

    ``names`` lists every joint of the states in the order first logged.  ``position``,
    ``velocity``, ``effort`` map a joint name to its array over the states
    (m or rad, m/s or rad/s, N or N m; NaN where a state did not carry the joint or the
    field).  ``truth`` maps a joint name to its true kc per state (NaN where none was
    logged); it is empty when the bag has no ``/plant/friction_truth``.
    """

    bag: str
    stamps: np.ndarray
    names: list[str]
    position: dict[str, np.ndarray]
    velocity: dict[str, np.ndarray]
    effort: dict[str, np.ndarray]
    truth: dict[str, np.ndarray] = field(default_factory=dict)
    custom_data: dict[str, str] = field(default_factory=dict)
    mode: str = 'realtime'
    notes: list[str] = field(default_factory=list)

    def select(self, joints: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Return (x, v, u) of ``joints`` as (states, joints) arrays, in the order given.

        Raises BagError when a joint is not in the bag, or has no position, velocity or
        effort in some state (the estimator's update needs all three at every step).
        """
        missing = [j for j in joints if j not in self.position]
        if missing:
            raise BagError(f'{self.bag}: joints {", ".join(missing)} not in joint_states '
                           f'(the bag has {", ".join(self.names)}); pick others with --joints')
        out = []
        for label, table in (('position', self.position), ('velocity', self.velocity),
                             ('effort', self.effort)):
            cols = np.column_stack([table[j] for j in joints])
            bad = ~np.isfinite(cols)
            if bad.any():
                j = joints[int(np.nonzero(bad.any(axis=0))[0][0])]
                rows = int(np.count_nonzero(bad.any(axis=1)))
                what = ('no effort (the estimator needs the applied effort, '
                        'JointState.effort)') if label == 'effort' else f'no {label}'
                raise BagError(f'{self.bag}: joint_states: {j}: {what} in {rows} of '
                               f'{cols.shape[0]} states')
            out.append(cols)
        return out[0], out[1], out[2]

    def truth_of(self, joints: Sequence[str]) -> np.ndarray | None:
        """Return the true kc of ``joints`` per state, or None when the bag has none."""
        if not self.truth or any(j not in self.truth for j in joints):
            return None
        return np.column_stack([self.truth[j] for j in joints])


def _truth_names(custom: dict[str, str], first_names: Sequence[str]) -> list[str]:
    text = custom.get('joints')
    if text:
        try:
            names = json.loads(text)
        except ValueError:
            names = None
        if isinstance(names, list) and names:
            return [str(n) for n in names]
    return list(first_names)


def read_joint_states(bag: str | os.PathLike, *,
                      progress: Callable[[float], None] | None = None) -> RecordedStates:
    """Read a bag's ``/joint_states`` (and ``/plant/friction_truth``) by joint name."""
    raw = read_raw(bag, progress=progress)
    name = str(bag)
    by_topic: dict[str, list] = {}
    for m in raw.messages:
        by_topic.setdefault(m.topic, []).append(m)
    if not raw.messages:
        raise BagError(f'{name}: bag holds no messages')
    ns = graph_namespace(list(by_topic), name)
    state_topic = ns + topics.JOINT_STATES
    found = raw.types.get(state_topic)
    if found and normalize_type(found) != topics.TOPIC_TYPES[topics.JOINT_STATES]:
        raise BagError(f'{name}: {state_topic} has type {found}, expected '
                       f'{topics.TOPIC_TYPES[topics.JOINT_STATES]}')
    raws = by_topic[state_topic]
    decoder = Decoder(name, len(raws), progress)
    states = decoder.messages(raws)
    names: list[str] = []
    for msg in states:
        names.extend(n for n in msg.name if n not in names)
    if not names:
        raise BagError(f'{name}: joint_states carries no joint names')
    stamps = np.array([stamp_ns(m.header) for m in states], dtype=np.int64)
    order = np.argsort(stamps, kind='stable')
    k = len(states)
    cols = {f: np.full((k, len(names)), np.nan) for f in ('position', 'velocity', 'effort')}
    for row, i in enumerate(order):
        msg = states[i]
        fill_by_name(row, names, msg.name, [(cols[f], getattr(msg, f)) for f in cols])
    custom = dict(raw.custom_data)
    mode = custom.get('mode') or ('lockstep' if by_topic.get(
        '/clock' if ns == '/' else ns + 'clock') else 'realtime')
    rec = RecordedStates(
        bag=name, stamps=stamps[order], names=names,
        position={j: cols['position'][:, c] for c, j in enumerate(names)},
        velocity={j: cols['velocity'][:, c] for c, j in enumerate(names)},
        effort={j: cols['effort'][:, c] for c, j in enumerate(names)},
        custom_data=custom, mode=mode, notes=list(raw.notes))
    truth_msgs = by_topic.get(ns + topics.FRICTION_TRUTH, [])
    if truth_msgs:
        values = Decoder(name, len(truth_msgs)).arrays(truth_msgs)
        if mode == 'lockstep':
            idx = by_order(len(truth_msgs), k)
        else:
            logs = np.array([raws[i].log_time for i in order], dtype=np.int64)
            idx = latest_before(np.array([m.log_time for m in truth_msgs], dtype=np.int64),
                                next_arrivals(logs))
        truth_names = _truth_names(custom, states[0].name)
        table = np.full((k, len(truth_names)), np.nan)
        for row, i in enumerate(idx):
            if i >= 0 and len(values[i]) == len(truth_names):
                table[row] = values[i]
        rec.truth = {j: table[:, c] for c, j in enumerate(truth_names)}
    return rec
