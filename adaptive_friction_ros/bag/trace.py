"""
Rebuilding a run's per-step :class:`~adaptive_friction_ros.core.trace.Trace` from a bag.

:func:`read_trace` matches joints by name from ``joint_states`` and ``reference``;
``friction_estimate``, ``effort_commands`` and ``plant/friction_truth`` are arrays in the
bag's joint order.  Row k holds state k (stamp t_k), reference k, estimate k, true kc k and
the command u_k computed at step k, exactly like the offline simulator's trace.  The rows
follow :mod:`adaptive_friction_ros.core.alignment` (the rule of the launcher's monitor too):
in lockstep runs (``/clock`` recorded) the k-th message of each array topic is row k's and
the reference is matched by stamp; in realtime runs a row takes the last message logged
before the next state (the reference sample carried to the state's stamp by its
derivatives, as the nodes use it).  A graph recorded in a namespace
(``/robot1/joint_states``) is found by its topic names.  Only complete steps are kept (what
was dropped is listed in ``info['warnings']``).  Bad input raises :class:`BagError` with a
one-line message.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable, Mapping
import warnings

from adaptive_friction_ros.bag.decode import Decoder, fill_by_name, stamp_ns
from adaptive_friction_ros.bag.errors import BagError, BagWarning
from adaptive_friction_ros.bag.reader import RawBag, RawMessage, read_raw
from adaptive_friction_ros.bag.types import normalize_type
from adaptive_friction_ros.core import topics
from adaptive_friction_ros.core.alignment import by_order, latest_before, next_arrivals
from adaptive_friction_ros.core.references import sample_at
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.trace import Trace
import numpy as np

__all__ = ['read_trace', 'graph_namespace']


def _json(custom: Mapping[str, str], key: str) -> Any:
    text = custom.get(key)
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


def graph_namespace(topic_names: list[str], bag: str) -> str:
    """Return the namespace prefix ('/' or '/robot1/') of the one graph in a bag."""
    suffix = '/' + topics.JOINT_STATES
    found = sorted(t[:-len(topics.JOINT_STATES)] for t in topic_names if t.endswith(suffix))
    if not found:
        raise BagError(f'{bag}: no /joint_states messages (topics: '
                       f'{", ".join(sorted(topic_names))})')
    if len(found) > 1:
        names = ', '.join(t + topics.JOINT_STATES for t in found)
        raise BagError(f'{bag}: several graphs recorded ({names}); analyze one per bag')
    return found[0]


class _Rows:
    """The per-step rows of one bag (see the module docstring)."""

    def __init__(self, raw: RawBag, bag: str, progress) -> None:
        self.bag = bag
        self.info: dict[str, Any] = {
            'path': bag, 'truncated': raw.truncated, 'warnings': list(raw.notes),
            'custom_data': dict(raw.custom_data), 'files': raw.files,
        }
        self.by_topic: dict[str, list[RawMessage]] = {}
        for m in raw.messages:
            self.by_topic.setdefault(m.topic, []).append(m)
        self.info['messages'] = {k: len(v) for k, v in sorted(self.by_topic.items())}
        if not raw.messages:
            raise BagError(f'{bag}: bag holds no messages'
                           + (' (truncated before the first complete chunk)'
                              if raw.truncated else ''))
        ns = graph_namespace(list(self.by_topic), bag)
        self.topic = {name: (name if name.startswith('/') else ns + name)
                      for name in topics.TOPIC_TYPES}
        if ns != '/':
            self.topic[topics.CLOCK] = ns + 'clock'   # the launcher remaps /clock there
        self._check_types(raw)
        self.custom = raw.custom_data
        self.mode = self.custom.get('mode') or (
            'lockstep' if self.by_topic.get(self.topic[topics.CLOCK]) else 'realtime')
        self.info['mode'] = self.mode
        self.decoder = Decoder(bag, len(raw.messages), progress)

    def _check_types(self, raw: RawBag) -> None:
        for name, expected in topics.TOPIC_TYPES.items():
            topic = self.topic[name]
            found = raw.types.get(topic)
            if found and self.by_topic.get(topic) and normalize_type(found) != expected:
                if name == topics.JOINT_STATES:
                    raise BagError(f'{self.bag}: {topic} has type {found}, expected {expected}')
                self.info['warnings'].append(f'{topic}: type {found}, expected {expected}; '
                                             'ignored')
                self.by_topic.pop(topic)

    def messages(self, name: str) -> list[RawMessage]:
        return self.by_topic.get(self.topic[name], [])

    def states(self) -> None:
        """Decode every state, ordered by stamp: the joints and x, v per row."""
        raws = self.messages(topics.JOINT_STATES)
        js = self.decoder.messages(raws)
        joints = _json(self.custom, 'joints')
        if not isinstance(joints, list) or not joints:
            joints = list(js[0].name)
        self.joints = [str(j) for j in joints]
        if not self.joints:
            raise BagError(f'{self.bag}: joint_states carries no joint names')
        # order by stamp (the log order can differ from the step order in realtime)
        stamps = np.array([stamp_ns(m.header) for m in js], dtype=np.int64)
        order = np.argsort(stamps, kind='stable')
        self.stamps = stamps[order]
        self.k = len(js)
        n = len(self.joints)
        self.x = np.full((self.k, n), np.nan)
        self.v = np.full((self.k, n), np.nan)
        for row, i in enumerate(order):
            fill_by_name(row, self.joints, js[i].name, ((self.x, js[i].position),
                                                        (self.v, js[i].velocity)))
        missing = [name for j, name in enumerate(self.joints) if np.all(np.isnan(self.x[:, j]))]
        if missing:
            raise BagError(f'{self.bag}: joints {", ".join(missing)} not in joint_states')
        logs = np.array([raws[i].log_time for i in order], dtype=np.int64)
        self.bounds = next_arrivals(logs)

    def _index(self, msgs: list[RawMessage]) -> np.ndarray:
        if self.mode == 'lockstep':
            return by_order(len(msgs), self.k)
        return latest_before(np.array([m.log_time for m in msgs], dtype=np.int64), self.bounds)

    def arrays(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Return the (rows, joints) values of an array topic and which rows have one."""
        msgs = self.messages(name)
        out = np.full((self.k, len(self.joints)), np.nan)
        if not msgs:
            self.info['warnings'].append(f'{self.topic[name]}: not in the bag (NaN)')
            return out, np.zeros(self.k, dtype=bool)
        values = self.decoder.arrays(msgs)
        idx = self._index(msgs)
        bad = 0
        for row, i in enumerate(idx):
            if i < 0:
                continue
            if len(values[i]) != len(self.joints):
                bad += 1
                continue
            out[row] = values[i]
        if bad:
            self.info['warnings'].append(f'{self.topic[name]}: {bad} messages with a wrong '
                                         'length (NaN)')
        return out, idx >= 0

    def references(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return xd, vd, ad per row (matched by joint name) and which rows have one."""
        shape = (self.k, len(self.joints))
        xd, vd, ad = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
        has = np.zeros(self.k, dtype=bool)
        msgs = self.messages(topics.REFERENCE)
        if not msgs:
            self.info['warnings'].append(f'{self.topic[topics.REFERENCE]}: not in the bag (NaN)')
            return xd, vd, ad, has
        refs = self.decoder.messages(msgs)
        if self.mode == 'lockstep':
            by_stamp = {stamp_ns(r.header): i for i, r in enumerate(refs)}
            idx = np.array([by_stamp.get(int(s), -1) for s in self.stamps], dtype=np.int64)
        else:
            idx = self._index(msgs)
        for row, i in enumerate(idx):
            if i < 0 or not refs[i].points:
                continue
            pt = refs[i].points[0]
            has[row] = True
            sample = (pt.positions, pt.velocities, pt.accelerations)
            if self.mode != 'lockstep' and len(pt.velocities) == len(pt.positions) \
                    and len(pt.accelerations) == len(pt.positions):   # at the state's stamp
                dt = seconds(int(self.stamps[row]) - stamp_ns(refs[i].header))
                sample = sample_at(sample, dt)
            fill_by_name(row, self.joints, refs[i].joint_names,
                         ((xd, sample[0]), (vd, sample[1]), (ad, sample[2])))
        return xd, vd, ad, has

    def complete_span(self, inputs: list[tuple[np.ndarray, str]]) -> slice:
        """
        Return the rows to keep: complete steps (state, reference, estimate, command).

        Lockstep keeps the steps before the first incomplete one (a cut bag, a run stopped
        mid-step); realtime the span from the first to the last complete step.
        """
        first, keep = 0, self.k
        present = [(has, name) for has, name in inputs if self.messages(name)]
        if present:
            complete = np.logical_and.reduce([has for has, _ in present])
            if not complete.any():
                raise BagError(f'{self.bag}: no step has all of its inputs ('
                               + ', '.join(self.topic[n] for _, n in present) + ')')
            if self.mode == 'lockstep':
                keep = int(np.argmin(complete)) if not complete.all() else self.k
            else:
                rows = np.nonzero(complete)[0]
                first, keep = int(rows[0]), int(rows[-1]) + 1
        warn = self.info['warnings']
        if keep < self.k:
            warn.append(f'dropped the last {self.k - keep} states (incomplete step)')
        if first:
            warn.append(f'dropped the first {first} states (before the first complete step)')
        span = slice(first, keep)
        for has, name in present:
            gaps = int(np.count_nonzero(~has[span]))
            if gaps:
                warn.append(f'{self.topic[name]}: {gaps} kept steps without a message (NaN)')
        return span

    def meta(self, t0: int) -> dict[str, Any]:
        meta: dict[str, Any] = {'source': 'bag', 'mode': self.mode, 't0_ns': t0,
                                'bag': self.bag}
        for key in ('reference', 'plant', 'estimator', 'controller', 'timing'):
            val = _json(self.custom, key)
            if val is not None:
                meta[key] = val
        for key in ('estimator_label', 'controller_label'):
            if self.custom.get(key):
                meta[key.split('_')[0]] = self.custom[key]
        if self.custom.get('duration'):
            meta['duration'] = float(self.custom['duration'])
        return meta


def read_trace(bag: str | os.PathLike, *, progress: Callable[[float], None] | None = None):
    """
    Rebuild the closed-loop Trace of a recorded run; return ``(trace, info)``.

    ``progress(fraction)`` is called with 0..1 while reading.  ``info`` holds ``path``,
    ``mode`` ("lockstep" | "realtime"), ``truncated``, ``messages`` (count per topic),
    ``rows``, ``custom_data``, ``warnings`` (what was missing, salvaged or dropped).  A damaged
    bag gives a :class:`BagWarning` with what was salvaged; unusable input raises BagError.
    """
    raw = read_raw(bag, progress=progress)
    rows = _Rows(raw, str(bag), progress)
    rows.states()
    khat, has_est = rows.arrays(topics.FRICTION_ESTIMATE)
    u, has_cmd = rows.arrays(topics.EFFORT_COMMANDS)
    kc, _ = rows.arrays(topics.FRICTION_TRUTH)
    xd, vd, ad, has_ref = rows.references()
    span = rows.complete_span([(has_est, topics.FRICTION_ESTIMATE),
                               (has_cmd, topics.EFFORT_COMMANDS), (has_ref, topics.REFERENCE)])
    stamps = rows.stamps[span]
    t0 = int(stamps[0])
    t = np.array([seconds(int(s) - t0) for s in stamps], dtype=float)
    diffs = np.diff(stamps)
    dt_ns = int(rows.custom.get('dt_ns') or (int(np.median(diffs)) if diffs.size else 0))
    scenario = rows.custom.get('scenario') or Path(bag).name
    trace = Trace(scenario=scenario, joints=rows.joints, dt=seconds(dt_ns), t=t,
                  x=rows.x[span], v=rows.v[span], xd=xd[span], vd=vd[span], ad=ad[span],
                  khat=khat[span], kc=kc[span], u=u[span], meta=rows.meta(t0))
    info = rows.info
    info['rows'] = span.stop - span.start
    info['dt_ns'] = dt_ns
    info['namespace'] = rows.topic[topics.JOINT_STATES][:-len(topics.JOINT_STATES)]
    if raw.truncated:
        msg = (f'{bag}: bag truncated; salvaged {span.stop} steps '
               f'({sum(info["messages"].values())} messages): ' + '; '.join(raw.notes))
        warnings.warn(msg, BagWarning, stacklevel=2)
    if progress is not None:
        progress(1.0)
    return trace, info
