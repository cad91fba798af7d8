"""
The message streams of one launched run as the monitor received them, and what they give.

:class:`ObservedRun` keeps, per topic, the raw bytes and the middleware's message info
(publication sequence number, source and reception times).  :meth:`ObservedRun.trace`
decodes them once at the end into a core :class:`Trace` with the rows of
:func:`simulator.simulate`, aligned by the rule of :mod:`adaptive_friction_ros.core.alignment`
(the bag reader's too):

* lockstep: row k = state k, the reference sample stamped like it, and the k-th estimate,
  truth and command by publication sequence number (every writer publishes once per
  step), so a lost message cannot shift the rows;
* realtime: each row takes, per topic, the last message that arrived before the next state
  (the reference sample carried to the state's stamp by its derivatives, as the nodes use
  it); rows before a topic's first message are dropped (counted in the meta).

:meth:`ObservedRun.timing` gives metrics.json's ``timing`` from the same streams.
"""

from __future__ import annotations

from typing import Callable

from adaptive_friction_ros.core import topics
from adaptive_friction_ros.core.alignment import (by_sequence, latest_before, loop_timing,
                                                  next_arrivals)
from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.references import sample_at
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.trace import FIELDS, Trace
from adaptive_friction_ros.ros.messages import InputRejected, JointOrder, read_array, \
    read_serialized, stamp_to_ns
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

__all__ = ['ObservedRun', 'StreamLog', 'TOPICS', 'resume_arguments']

#: The observed streams: key -> (topic, message type).
TOPICS = {'state': (topics.JOINT_STATES, JointState), 'ref': (topics.REFERENCE, JointTrajectory),
          'khat': (topics.FRICTION_ESTIMATE, Float64MultiArray),
          'cmd': (topics.EFFORT_COMMANDS, Float64MultiArray),
          'truth': (topics.FRICTION_TRUTH, Float64MultiArray)}


class StreamLog:
    """Per stream of :data:`TOPICS`: the payloads and their message info, as taken."""

    #: The message info kept per message: publication sequence number, reception and
    #: source times (ns).
    COLUMNS = ('seq', 'recv', 'sent')

    def __init__(self) -> None:
        self.data: dict[str, list[bytes]] = {key: [] for key in TOPICS}
        self.seq: dict[str, list[int]] = {key: [] for key in TOPICS}
        self.recv: dict[str, list[int]] = {key: [] for key in TOPICS}
        self.sent: dict[str, list[int]] = {key: [] for key in TOPICS}

    def add(self, key: str, data: bytes, info: dict) -> None:
        """Keep one message of stream ``key`` with its message info."""
        self.data[key].append(data)
        self.seq[key].append(info['publication_sequence_number'])
        self.recv[key].append(info['received_timestamp'])
        self.sent[key].append(info['source_timestamp'])

    def counts(self) -> dict[str, int]:
        """Return the number of messages received per stream."""
        return {key: len(buf) for key, buf in self.data.items()}


class ObservedRun(StreamLog):
    """The streams of one run (see the module docstring)."""

    def __init__(self, scenario: Scenario, *, mode: str, namespace: str = '',
                 resolve: Callable[[str], str] = str) -> None:
        super().__init__()
        self.scenario = scenario
        self.mode = mode
        self.namespace = namespace
        self.resolve = resolve
        self.n = len(scenario.joints)
        self.rejected: dict[str, int] = {}
        self._usable: tuple[tuple[int, ...], int] | None = None

    def load(self, log: StreamLog) -> None:
        """Hold the streams of ``log`` (a :class:`~.stream_tap.StreamTap`'s), replacing these."""
        for key in TOPICS:
            self.data[key] = list(log.data[key])
            for column in self.COLUMNS:
                getattr(self, column)[key] = list(getattr(log, column)[key])
        self._usable = None

    def lost(self) -> dict[str, int]:
        """
        Return per topic how many messages never reached the monitor.

        From the publication sequence numbers in arrival order: a jump from n to n + j
        lost j - 1 messages; a number not above the last one is a new writer (a restarted
        node numbers from 1 again), not a loss.
        """
        out = {}
        for key, seq in self.seq.items():
            order = np.argsort(np.asarray(self.recv[key], dtype=np.int64), kind='stable')
            steps = np.diff(np.asarray(seq, dtype=np.int64)[order])
            out[self.resolve(TOPICS[key][0])] = int(np.sum(steps[steps > 1] - 1))
        return out

    def complete_rows(self) -> int:
        """
        Return how many trace rows have every message (lockstep progress).

        The raw counts while the run goes; once they cover the run, the counts of the
        messages the nodes accept: a fault injector's rejected messages inflate the raw
        counts, and a trace taken on them alone could miss its last rows' valid messages.
        """
        counts = self.counts()
        if min(counts.values()) < self.scenario.steps:
            return min(counts.values())
        key = tuple(counts.values())
        if self._usable is None or self._usable[0] != key:   # parsed once per new message
            self._usable = (key, self._usable_rows())
        return self._usable[1]

    def steps_per_s(self) -> float | None:
        """
        Return the graph's lockstep speed: states published per second of wall time.

        From the source times of the run's first and last state, so the launcher's start
        call and the collection of the streams (the stream tap's dump) do not count.
        """
        sent = sorted(self.sent['state'])[:self.scenario.steps]
        span = sent[-1] - sent[0] if len(sent) > 1 else 0
        return (len(sent) - 1) * 1e9 / span if span > 0 else None

    def _usable_rows(self) -> int:
        order = JointOrder(self.scenario.joints)
        rows = [len(self._states(order)[0]),
                len(self._newer(self._valid('ref', lambda m: (stamp_to_ns(m.header.stamp),
                                                              order.trajectory_point(m))),
                                'ref')[0])]
        rows += [len(self._valid(key, lambda m: read_array(m, self.n))[0])
                 for key in ('khat', 'truth', 'cmd')]
        self.rejected = {}
        return min(rows)

    def progress_text(self) -> str:
        """Return the message counts per topic, one line."""
        return ', '.join(f'{self.resolve(TOPICS[k][0])} {c}' for k, c in self.counts().items())

    def _valid(self, key: str, parse) -> tuple[list, np.ndarray, np.ndarray]:
        """
        Return the usable messages of a stream in arrival order: values, arrivals, indices.

        A message the nodes would reject (``parse`` raises InputRejected) is left out and
        counted, so a fault injected on the graph never enters the trace.
        """
        cls = TOPICS[key][1]
        recv = np.asarray(self.recv[key], dtype=np.int64)
        order = np.argsort(recv, kind='stable')
        values, keep = [], []
        for i in order:
            try:
                values.append(parse(read_serialized(self.data[key][i], cls)))
            except InputRejected:
                self.rejected[key] = self.rejected.get(key, 0) + 1
                continue
            keep.append(i)
        keep = np.asarray(keep, dtype=np.int64)
        return values, recv[keep], keep

    def _states(self, order: JointOrder) -> tuple[list, np.ndarray, np.ndarray]:
        """Return the usable states (stamps strictly increasing), arrivals and indices."""
        def parse(msg):
            x, v, _ = order.joint_state(msg, need_effort=True)
            return stamp_to_ns(msg.header.stamp), x, v
        return self._newer(self._valid('state', parse), 'state')

    def _newer(self, stream, key: str):
        """Keep the messages whose stamp (first item) is newer than every earlier one."""
        values, arrivals, kept = stream
        out, keep, last = [], [], None
        for i, value in enumerate(values):
            if last is not None and value[0] <= last:
                self.rejected[key] = self.rejected.get(key, 0) + 1
                continue
            last = value[0]
            out.append(value)
            keep.append(i)
        return out, arrivals[keep], kept[keep]

    def last(self, key: str) -> list[float] | None:
        """Return the newest usable per-joint array of stream ``key`` (None if none)."""
        cls = TOPICS[key][1]
        for data in reversed(self.data[key]):
            try:
                return read_array(read_serialized(data, cls), self.n)
            except InputRejected:
                continue
        return None

    def last_state(self) -> tuple[int, list[float], list[float]] | None:
        """Return the newest usable state (stamp, x, v), or None."""
        order = JointOrder(self.scenario.joints)
        for data in reversed(self.data['state']):
            try:
                msg = read_serialized(data, JointState)
                x, v, _ = order.joint_state(msg)
            except InputRejected:
                continue
            return stamp_to_ns(msg.header.stamp), x, v
        return None

    def trace(self) -> Trace:
        """Return the trace of the run (see the module docstring)."""
        self.rejected = {}
        order = JointOrder(self.scenario.joints)
        states, arrivals, _ = self._states(order)
        bounds = next_arrivals(arrivals)
        lockstep = self.mode == 'lockstep'
        if lockstep:
            states = states[:self.scenario.steps]
        elif states:  # the run's window: duration from the first state
            end = states[0][0] + self.scenario.steps * self.scenario.dt_ns
            keep = [i for i, s in enumerate(states) if s[0] < end]
            states, bounds = [states[i] for i in keep], bounds[keep]
        rows_k = len(states)
        streams = {key: self._valid(key, lambda m: read_array(m, self.n))
                   for key in ('khat', 'truth', 'cmd')}
        refs = self._newer(self._valid('ref', lambda m: (stamp_to_ns(m.header.stamp),
                                                         order.trajectory_point(m))), 'ref')
        ref_by_stamp = dict(refs[0])
        columns = {}
        for key, (values, recv, kept) in list(streams.items()) + [('ref', refs)]:
            seq = np.asarray(self.seq[key], dtype=np.int64)[kept]
            idx = by_sequence(seq, rows_k) if lockstep else latest_before(recv, bounds)
            columns[key] = (values, idx)
        rows: dict[str, list] = {name: [] for name in ('t',) + FIELDS}
        t0 = 0 if lockstep or not states else states[0][0]
        dropped = 0
        for k, (stamp, x, v) in enumerate(states):
            row = {}
            for key, (values, idx) in columns.items():
                if lockstep and key == 'ref':
                    row[key] = ref_by_stamp.get(stamp)
                else:
                    row[key] = values[idx[k]] if idx[k] >= 0 else None
                    if key == 'ref' and row[key] is not None:   # at the state's stamp
                        ref_ns, sample = row[key]
                        row[key] = sample_at(sample, seconds(stamp - ref_ns))
            if any(item is None for item in row.values()):
                if lockstep:
                    raise RuntimeError(f'step at t={seconds(stamp):g} s is incomplete: '
                                       + self.progress_text())
                dropped += 1
                continue
            rows['t'].append(seconds(stamp - t0))
            rows['x'].append(x)
            rows['v'].append(v)
            rows['khat'].append(row['khat'])
            rows['kc'].append(row['truth'])
            rows['u'].append(row['cmd'])
            for name, value in zip(('xd', 'vd', 'ad'), row['ref']):
                rows[name].append(value)
        if not rows['t']:
            raise RuntimeError('no complete step was observed: ' + self.progress_text())
        p = self.scenario.params
        meta = {'estimator': make_estimator(p['estimator']).label,
                'controller': make_controller(p['controller']).label,
                'reference': p['reference'], 'source': 'launcher', 'mode': self.mode,
                'namespace': self.namespace or '/', 'incomplete_rows_dropped': dropped,
                'lost_messages': self.lost(),
                'rejected_messages': {self.resolve(TOPICS[k][0]): c
                                      for k, c in self.rejected.items()}}
        return Trace.from_rows(scenario=self.scenario.name, joints=self.scenario.joints,
                               dt=self.scenario.dt, rows=rows, meta=meta)

    def timing(self) -> dict | None:
        """Return the realtime timing figures of metrics.json (see core.alignment)."""
        self.rejected = {}
        states, _, kept_states = self._states(JointOrder(self.scenario.joints))
        stamps = np.asarray([state[0] for state in states], dtype=np.int64)
        # when each state was published: a command follows the publication of its state
        published = np.asarray(self.sent['state'], dtype=np.int64)[kept_states]
        _, cmd_arrivals, kept = self._valid('cmd', lambda m: read_array(m, self.n))
        sent = np.asarray(self.sent['cmd'], dtype=np.int64)[kept]
        if stamps.size:   # the run's window: duration from the first state
            keep = sent < stamps[0] + self.scenario.steps * self.scenario.dt_ns
            sent, cmd_arrivals = sent[keep], cmd_arrivals[keep]
        return loop_timing(sent, published, stamps, nominal_ns=self.scenario.dt_ns,
                           command_arrivals=cmd_arrivals)


def resume_arguments(observed: ObservedRun, name: str) -> list[str]:
    """
    Return the ``-p`` arguments that resume a restarted node from the graph's state.

    The estimator resumes from the last estimate seen, the plant from the last state seen
    (and starts by itself: no plant/start call in the middle of a run); the controller
    and the reference hold no state.
    """
    def param(key: str, values) -> list[str]:
        return ['-p', f'{key}:=[' + ', '.join(f'{float(v)!r}' for v in values) + ']']
    if name == 'estimator':
        khat = observed.last('khat')
        return param('khat_initial', [max(k, 0.0) for k in khat]) if khat else []
    if name == 'plant':
        state = observed.last_state()
        args = ['-p', 'autostart:=true']
        if state is not None:   # seen in the graph's joint order, given in the plant's
            by_name = dict(zip(observed.scenario.joints, zip(state[1], state[2])))
            own = [by_name[j] for j in observed.scenario.params['plant']['joints']]
            args += (param('initial_position', [x for x, _ in own])
                     + param('initial_velocity', [v for _, v in own]))
        return args
    return []
