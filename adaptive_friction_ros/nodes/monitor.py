"""
The launcher's in-process observer: graph readiness, the run's trace and its timing.

:class:`Monitor` is an rclpy node in its own context (no signal handlers: the launcher owns
SIGINT).  It subscribes raw (no deserialisation on the hot path) to ``/joint_states``,
``/reference``, ``/friction_estimate``, ``/effort_commands`` and ``/plant/friction_truth``,
polling them (no executor) and storing the bytes and the message info; :meth:`trace`
decodes them once at the end into a core :class:`Trace` with the rows of
:func:`simulator.simulate`:

* lockstep: row k = state k, the reference sample stamped like it, and the k-th estimate,
  truth and command (every writer publishes once per step; the k-th message is the one
  with publication sequence number k + 1, so a lost message cannot shift the rows);
* realtime: row k = state k, the newest reference stamped at or before it, the k-th
  estimate and truth, and as command the effort the plant applied over step k (the effort
  field of state k + 1); rows with a message missing are dropped (counted in the meta).

:meth:`timing` (realtime, over the run) uses the middleware's message info, so the
monitor's own scheduling does not enter: ``control_rate_hz``, ``period_jitter_p99_us``
(|period - nominal|) and ``overruns`` (periods > 1.5 nominal) from the commands' publish
times; ``latency_p50_us``/``latency_p99_us``: state stamp -> reception of the command built
from it (the first command published after the state arrived here).
"""

from __future__ import annotations

from bisect import bisect_right
import time
from typing import Callable

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.trace import Trace
from adaptive_friction_ros.nodes import common
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

TOPICS = {'state': ('/joint_states', JointState), 'ref': ('/reference', JointTrajectory),
          'khat': ('/friction_estimate', Float64MultiArray),
          'cmd': ('/effort_commands', Float64MultiArray),
          'truth': ('/plant/friction_truth', Float64MultiArray)}


#: Poll period of the subscriptions, s (the reader queues hold STREAM_DEPTH messages).
POLL_S = 0.001


def _unused(_msg) -> None:  # the subscriptions are polled, never spun
    pass


class Monitor:
    """Observe a launched graph: readiness, start, progress, trace and timing."""

    def __init__(self, scenario: Scenario, *, mode: str, recording: bool = False) -> None:
        self.scenario = scenario
        self.mode = mode
        self.n = len(scenario.joints)
        self.needs_reference = make_estimator(scenario.params['estimator']).needs_reference
        self.recording = recording
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        # subscriptions are polled (take_message: a few us per message, with the message
        # info, and fair between topics); only the service client node is spun
        self.node = rclpy.create_node('launcher_monitor', context=self.context)
        self.control = rclpy.create_node('launcher_control', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.control)
        self.data: dict[str, list[bytes]] = {key: [] for key in TOPICS}
        # middleware receive time of states and commands, publish time of commands
        self.recv: dict[str, list[int]] = {'state': [], 'cmd': []}
        self.sent: list[int] = []
        self.seq: dict[str, list[int]] = {key: [] for key in TOPICS}
        qos = common.stream_qos(mode)
        self.subs = {key: self.node.create_subscription(cls, topic, _unused, qos, raw=True)
                     for key, (topic, cls) in TOPICS.items()}
        self.start_client = self.control.create_client(Trigger, '/plant/start')
        self._calling = False
        self.missing: list[str] = ['(graph not checked yet)']

    def drain(self) -> int:
        """Take every message waiting in the subscriptions; return how many."""
        total = 0
        for key, sub in self.subs.items():
            buf, seq, received = self.data[key], self.seq[key], self.recv.get(key)
            sent = self.sent if key == 'cmd' else None
            with sub.handle:
                while True:
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    buf.append(taken[0])
                    seq.append(taken[1]['publication_sequence_number'])
                    total += 1
                    if received is not None:
                        received.append(taken[1]['received_timestamp'])
                    if sent is not None:
                        sent.append(taken[1]['source_timestamp'])
        return total

    # -- graph ------------------------------------------------------------------------------
    def _expected(self) -> dict[str, tuple[set, set]]:
        """Return topic -> (publisher nodes, subscriber nodes) the run needs."""
        rec = {'recorder'} if self.recording else set()
        me = {'launcher_monitor'}
        state_subs = {'estimator', 'controller'}
        if self.mode == 'realtime':
            state_subs.add('reference')  # it starts its clock at the first state
        ref_subs = {'controller'} | ({'estimator'} if self.needs_reference else set())
        out = {'/joint_states': ({'plant'}, state_subs | me | rec),
               '/reference': ({'reference'}, ref_subs | me | rec),
               '/friction_estimate': ({'estimator'}, {'controller'} | me | rec),
               '/effort_commands': ({'controller'}, {'plant'} | me | rec),
               '/plant/friction_truth': ({'plant'}, me | rec)}
        if self.mode == 'lockstep':
            out['/clock'] = ({'plant'}, {'reference'} | rec)
        return out

    def connected(self) -> bool:
        """Return whether every expected publisher/subscriber and plant/start are there."""
        missing = []
        for topic, (pubs, subs) in self._expected().items():
            have_p = {i.node_name for i in self.node.get_publishers_info_by_topic(topic)}
            have_s = {i.node_name for i in self.node.get_subscriptions_info_by_topic(topic)}
            missing += [f'{n} -> {topic}' for n in sorted(pubs - have_p)]
            missing += [f'{topic} -> {n}' for n in sorted(subs - have_s)]
        if not self.start_client.service_is_ready():
            missing.append('service /plant/start')
        self.missing = missing
        return not missing

    @property
    def missing_text(self) -> str:
        """Return what :meth:`connected` found missing, one line."""
        return 'missing ' + ', '.join(self.missing) if self.missing else 'nothing missing'

    def start_plant(self, wait_step: Callable[[], None], timeout_s: float = 10.0) -> None:
        """Call ``plant/start``; ``wait_step()`` spins (and checks the children) meanwhile."""
        future = self.start_client.call_async(Trigger.Request())
        deadline = time.monotonic() + timeout_s
        self._calling = True
        try:
            while not future.done():
                wait_step()
                if time.monotonic() > deadline:
                    raise RuntimeError('plant/start did not answer in time')
        finally:
            self._calling = False
        result = future.result()
        if result is None or not result.success:
            raise RuntimeError('plant/start refused: '
                               + (result.message if result is not None else 'no response'))

    # -- progress ---------------------------------------------------------------------------
    def spin(self, timeout_s: float) -> None:
        """Process the incoming messages for about ``timeout_s`` seconds."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.drain()
            left = deadline - time.monotonic()
            if left <= 0.0:
                return
            if self._calling:  # the service response needs the executor
                self.executor.spin_once(timeout_sec=min(left, POLL_S))
            else:
                time.sleep(min(left, POLL_S))

    def counts(self) -> dict[str, int]:
        """Return the number of messages received per topic key."""
        return {key: len(buf) for key, buf in self.data.items()}

    def complete_rows(self) -> int:
        """Return how many trace rows have every message (lockstep progress)."""
        return min(self.counts().values())

    def progress_text(self) -> str:
        """Return the message counts per topic, one line."""
        return ', '.join(f'{TOPICS[k][0]} {c}' for k, c in self.counts().items())

    # -- results ----------------------------------------------------------------------------
    def _decode(self, key: str) -> list:
        cls = TOPICS[key][1]
        return [deserialize_message(data, cls) for data in self.data[key]]

    def _by_seq(self, key: str) -> dict[int, list[float]]:
        """Return publication sequence number -> per-joint values of an array topic."""
        return {seq: common.array_values(msg, self.n)
                for seq, msg in zip(self.seq[key], self._decode(key))}

    def trace(self) -> Trace:
        """
        Return the trace of the run (see the module docstring).

        Messages are paired by their writers' publication sequence numbers (every writer
        publishes once per step), so a message lost on the way here drops its row instead
        of shifting the others; lockstep rows must all be complete.
        """
        matcher = common.JointMatcher(self.scenario.joints)
        states = []
        for seq, msg in zip(self.seq['state'], self._decode('state')):
            xvu = matcher.joint_state(msg, need_effort=True)
            if xvu is None:
                raise RuntimeError('a /joint_states message lacks a configured joint')
            states.append((seq, common.stamp_to_ns(msg.header.stamp)) + xvu)
        refs = {}
        for msg in self._decode('ref'):
            sample = matcher.trajectory_point(msg)
            if sample is not None:
                refs[common.stamp_to_ns(msg.header.stamp)] = sample
        khat, truth = self._by_seq('khat'), self._by_seq('truth')
        lockstep = self.mode == 'lockstep'
        if lockstep:
            cmds = self._by_seq('cmd')
            states = states[:self.scenario.steps]
        else:  # the effort applied over step k is reported with state k + 1
            cmds = {s[0] - 1: s[4] for s in states}
            end = states[0][1] + self.scenario.steps * self.scenario.dt_ns if states else 0
            states = [s for s in states if s[1] < end]
        keys = sorted(refs)
        rows: dict[str, list] = {name: [] for name in ('t', 'x', 'v', 'xd', 'vd', 'ad', 'khat',
                                                       'kc', 'u')}
        t0 = 0 if lockstep or not states else states[0][1]
        dropped = 0
        for seq, stamp, x, v, _ in states:
            if lockstep:
                ref = refs.get(stamp)
            else:
                ref = refs[keys[max(0, bisect_right(keys, stamp) - 1)]] if keys else None
            row = (khat.get(seq), truth.get(seq), cmds.get(seq), ref)
            if any(item is None for item in row):
                if lockstep:
                    raise RuntimeError(f'step at t={seconds(stamp):g} s is incomplete: '
                                       + self.progress_text())
                dropped += 1
                continue
            rows['t'].append(seconds(stamp - t0))
            rows['x'].append(x)
            rows['v'].append(v)
            for name, value in zip(('khat', 'kc', 'u'), row[:3]):
                rows[name].append(value)
            for name, value in zip(('xd', 'vd', 'ad'), ref):
                rows[name].append(value)
        if not rows['t']:
            raise RuntimeError('no complete step was observed: ' + self.progress_text())
        p = self.scenario.params
        meta = {'estimator': make_estimator(p['estimator']).label,
                'controller': make_controller(p['controller']).label,
                'reference': p['reference'], 'source': 'launcher', 'mode': self.mode,
                'incomplete_rows_dropped': dropped}
        return Trace.from_rows(scenario=self.scenario.name, joints=self.scenario.joints,
                               dt=self.scenario.dt, rows=rows, meta=meta)

    def timing(self) -> dict:
        """Return the realtime timing figures of metrics.json (see the module docstring)."""
        nominal = self.scenario.dt_ns
        stamps = np.asarray([common.stamp_to_ns(m.header.stamp) for m in self._decode('state')],
                            dtype=np.int64)
        sent = np.asarray(self.sent, dtype=np.int64)
        cmd_recv = np.asarray(self.recv['cmd'], dtype=np.int64)
        if stamps.size:  # the run's window only
            keep = sent < stamps[0] + self.scenario.steps * nominal
            sent, cmd_recv = sent[keep], cmd_recv[keep]
        periods = np.diff(sent)
        state_recv = np.asarray(self.recv['state'][:stamps.size], dtype=np.int64)
        # the command built from state k: the first one published after state k arrived
        idx = np.searchsorted(sent, state_recv, side='left')
        ok = idx < sent.size
        latency = (cmd_recv[idx[ok]] - stamps[ok]) / 1e3

        def pct(values: np.ndarray, q: float) -> float | None:
            return float(np.percentile(values, q)) if values.size else None
        return {'control_rate_hz': (float(periods.size * 1e9 / (sent[-1] - sent[0]))
                                    if periods.size else None),
                'period_jitter_p99_us': pct(np.abs(periods - nominal) / 1e3, 99.0),
                'latency_p50_us': pct(latency, 50.0), 'latency_p99_us': pct(latency, 99.0),
                'overruns': int(np.count_nonzero(periods > 1.5 * nominal))}

    def close(self) -> None:
        """Destroy the node and shut its context down (idempotent)."""
        if self.context.ok():
            self.executor.shutdown(timeout_sec=1.0)
            self.control.destroy_node()
            self.node.destroy_node()
            self.context.try_shutdown()
