"""
The launcher's in-process observer: graph readiness, intruders, and the run's messages.

:class:`Monitor` runs two rclpy nodes in their own context (no signal handlers: the
launcher owns SIGINT), in the run's namespace.  It subscribes raw (no deserialisation on
the hot path) to ``joint_states``, ``reference``, ``friction_estimate``,
``effort_commands`` and ``plant/friction_truth``, polling them (no executor) into an
:class:`~.observed.ObservedRun`, which gives the trace and the timing at the end.  With
``tap`` (composed lockstep) the container's :class:`~.stream_tap.StreamTap` reads them
instead: the monitor follows its ``observer/progress`` and fetches its streams through
``observer/dump`` (:meth:`Monitor.complete_rows`).

:meth:`Monitor.intruders` names any node of this graph's names seen twice (another graph):
the launcher refuses to start (or stops) rather than report another graph's numbers as its
own.  :meth:`Monitor.foreign_publishers` names other writers on the run's topics (a fault
injector, a tool): the launcher warns, and the trace keeps only messages the nodes accept.
"""

from __future__ import annotations

import os
import time
from typing import Callable

from adaptive_friction_ros.core import topics
from adaptive_friction_ros.core.scenarios import Scenario
from adaptive_friction_ros.launch.children import LaunchError
from adaptive_friction_ros.launch.observed import ObservedRun, TOPICS
from adaptive_friction_ros.launch.runfile import node_name
from adaptive_friction_ros.launch.stream_tap import (DUMP_SERVICE, PROGRESS_TOPIC,
                                                     read_streams, StreamsError, TAP_NAME)
from adaptive_friction_ros.ros.qos import observer_qos
from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from sim_plant.plant_node import NOT_MATCHED
from std_msgs.msg import Int64MultiArray
from std_srvs.srv import Trigger

__all__ = ['Monitor', 'GRAPH_NODES', 'MONITOR_NAME']

#: The nodes of a launched graph (and the monitor's own name).
GRAPH_NODES = ('plant', 'reference', 'estimator', 'controller', 'recorder')
MONITOR_NAME = 'launcher_monitor'
_UNKNOWN = '_NODE_NAME_UNKNOWN_'
#: Poll period of the subscriptions, s (the reader queues hold STREAM_DEPTH messages).
POLL_S = 0.001
#: The tap's streams are fetched at most this often, s (only once in a clean run).
FETCH_S = 0.5


def _unused(_msg) -> None:  # the subscriptions are polled, never spun
    pass


def _answer(client, wait_step: Callable[[], None], deadline: float, what: str):
    """Call a Trigger service; ``wait_step()`` until it answers (RuntimeError past deadline)."""
    future = client.call_async(Trigger.Request())
    while not future.done():
        wait_step()
        if time.monotonic() > deadline:
            raise RuntimeError(f'{what} did not answer in time')
    return future.result()


class Monitor:
    """Observe a launched graph: readiness, start, intruders, and its messages."""

    def __init__(self, scenario: Scenario, *, mode: str, namespace: str = '',
                 recording: bool = False, tap: bool = False) -> None:
        self.scenario = scenario
        self.mode = mode
        self.namespace = namespace
        self.recording = recording
        #: The streams are read by the container's StreamTap, not here (compose, lockstep).
        self.tap = tap
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        # subscriptions are polled (take_message: a few us per message, with the message
        # info, and fair between topics); only the service client node is spun
        # the launcher's remapping of /clock into the namespace (lockstep) applies here too
        remap = ['--ros-args', '-r', f'/clock:={namespace}/clock'] if namespace else None
        self.node = rclpy.create_node(MONITOR_NAME, namespace=namespace or '/',
                                      context=self.context, cli_args=remap)
        self.control = rclpy.create_node('launcher_control', namespace=namespace or '/',
                                         context=self.context, cli_args=remap)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.control)
        self.observed = ObservedRun(scenario, mode=mode, namespace=namespace,
                                    resolve=self.resolve)
        qos = observer_qos(mode)
        self.subs = {} if tap else {
            key: self.node.create_subscription(cls, topic, _unused, qos, raw=True)
            for key, (topic, cls) in TOPICS.items()}
        #: The tap's message counts per stream (TOPICS order), from observer/progress.
        self.tap_counts: list[int] = [0] * len(TOPICS)
        self._tapped: list[int] | None = None       # the counts of the last dump read
        self._next_fetch = 0.0
        self._progress_sub = (self.node.create_subscription(
            Int64MultiArray, PROGRESS_TOPIC, _unused, QoSProfile(depth=1)) if tap else None)
        self.dump_client = self.control.create_client(Trigger, DUMP_SERVICE) if tap else None
        #: The last /diagnostics values of each node of this graph, by status name.
        self.diagnostics: dict[str, dict[str, str]] = {}
        self._diag_sub = self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                                                       _unused, 50)
        self.start_client = self.control.create_client(Trigger, 'plant/start')
        self._calling = False
        self.missing: list[str] = ['(graph not checked yet)']

    def resolve(self, topic: str) -> str:
        """Return a topic name resolved in the run's namespace."""
        return self.node.resolve_topic_name(topic)

    def drain(self) -> int:
        """Take every message waiting in the subscriptions; return how many."""
        total = 0
        add = self.observed.add
        for key, sub in self.subs.items():
            with sub.handle:
                while True:
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    add(key, taken[0], taken[1])
                    total += 1
        if self._progress_sub is not None:
            sub = self._progress_sub
            with sub.handle:
                while (taken := sub.handle.take_message(sub.msg_type, False)) is not None:
                    self.tap_counts = [int(c) for c in taken[0].data]
        sub = self._diag_sub
        with sub.handle:
            while (taken := sub.handle.take_message(sub.msg_type, False)) is not None:
                for status in taken[0].status:
                    if status.name.rsplit(': ', 1)[0].rsplit('/', 1)[0] == self.namespace:
                        self.diagnostics[status.name] = {kv.key: kv.value
                                                         for kv in status.values}
        return total

    # -- graph ------------------------------------------------------------------------------
    def _expected(self) -> dict[str, tuple[set, set]]:
        """Return topic -> (publisher nodes, subscriber nodes) the run needs."""
        rec = {'recorder'} if self.recording else set()
        me = {TAP_NAME if self.tap else MONITOR_NAME}
        state_subs = {'estimator', 'controller'}
        if self.mode == 'realtime':
            state_subs.add('reference')  # it starts its clock at the first state
        out = {topics.JOINT_STATES: ({'plant'}, state_subs | me | rec),
               topics.REFERENCE: ({'reference'}, {'controller', 'estimator'} | me | rec),
               topics.FRICTION_ESTIMATE: ({'estimator'}, {'controller'} | me | rec),
               topics.EFFORT_COMMANDS: ({'controller'}, {'plant'} | me | rec),
               topics.FRICTION_TRUTH: ({'plant'}, me | rec)}
        if self.mode == 'lockstep':
            out[topics.CLOCK] = ({'plant'}, {'reference'} | rec)
        return out

    def _ours(self, infos) -> set[str]:
        return {i.node_name for i in infos if i.node_namespace.rstrip('/') == self.namespace}

    def connected(self) -> bool:
        """Return whether every expected publisher/subscriber and plant/start are there."""
        missing = []
        for topic, (pubs, subs) in self._expected().items():
            name = self.resolve(topic)
            have_p = self._ours(self.node.get_publishers_info_by_topic(name))
            have_s = self._ours(self.node.get_subscriptions_info_by_topic(name))
            missing += [f'{n} -> {name}' for n in sorted(pubs - have_p)]
            missing += [f'{name} -> {n}' for n in sorted(subs - have_s)]
        if not self.start_client.service_is_ready():
            missing.append(f'service {self.resolve("plant/start")}')
        if self.dump_client is not None and not self.dump_client.service_is_ready():
            missing.append(f'service {self.resolve(DUMP_SERVICE)}')
        self.missing = missing
        return not missing

    def intruders(self, *, started: bool, ghosts: dict[str, int] | None = None,
                  external: tuple[str, ...] = ()) -> list[str]:
        """
        Return what shows another graph in this domain and namespace (empty: none).

        Before the children start no node of the graph's names may exist; after, each may
        exist once (ours), plus ``ghosts[name]`` times (a killed node of ours stays on the
        graph until its DDS lease expires); the ``external`` nodes (started elsewhere for
        this run) may exist once from the start; another launcher's monitor is an intruder
        at any time.
        """
        counts: dict[str, int] = {}
        for name, ns in self.node.get_node_names_and_namespaces():
            full = node_name(ns.rstrip('/'), name)
            counts[full] = counts.get(full, 0) + 1
        found = []
        for name in GRAPH_NODES:
            full = node_name(self.namespace, name)
            allowed = 1 if started or name in external else 0
            if counts.get(full, 0) > allowed + (ghosts or {}).get(name, 0):
                found.append(f'node {full} (x{counts[full]})')
        me = node_name(self.namespace, MONITOR_NAME)
        if counts.get(me, 0) > 1:
            found.append(f'another launcher ({me})')
        return found

    def foreign_publishers(self) -> dict[str, list[str]]:
        """Return topic -> publishers on the run's topics that are not the expected node."""
        out = {}
        for topic, (pubs, _) in self._expected().items():
            name = self.resolve(topic)
            # an endpoint seen before its participant's names are known is not judged
            writers = {node_name(i.node_namespace.rstrip('/'), i.node_name)
                       for i in self.node.get_publishers_info_by_topic(name)
                       if i.node_name != _UNKNOWN}
            extra = sorted(w for w in writers if w not in
                           {node_name(self.namespace, p) for p in pubs})
            if extra:
                out[name] = extra
        return out

    @property
    def missing_text(self) -> str:
        """Return what :meth:`connected` found missing, one line."""
        return 'missing ' + ', '.join(self.missing) if self.missing else 'nothing missing'

    def start_plant(self, wait_step: Callable[[], None], timeout_s: float = 10.0) -> None:
        """
        Call ``plant/start``; ``wait_step()`` spins (and checks the children) meanwhile.

        While the plant answers that it has not matched a controller yet (discovery across
        machines lags behind what the launcher sees), the call is repeated.
        """
        deadline = time.monotonic() + timeout_s
        self._calling = True
        try:
            while True:
                result = _answer(self.start_client, wait_step, deadline, 'plant/start')
                if result is None or result.message != NOT_MATCHED:
                    break
                if time.monotonic() > deadline:
                    raise RuntimeError(f'plant/start refused: {result.message}')
                wait_step()
        finally:
            self._calling = False
        if result is None or not result.success:
            raise RuntimeError('plant/start refused: '
                               + (result.message if result is not None else 'no response'))

    # -- progress ---------------------------------------------------------------------------
    def complete_rows(self) -> int:
        """
        Return how many trace rows have every message (:meth:`.ObservedRun.complete_rows`).

        With the tap, the raw counts come from its progress; once they cover the run, its
        streams are fetched (``observer/dump``, again only after new messages) and judged
        here, as the monitor's own would be.
        """
        if not self.tap:
            return self.observed.complete_rows()
        counts = self.tap_counts
        if min(counts) < self.scenario.steps:
            return min(counts)
        now = time.monotonic()
        if counts != self._tapped and now >= self._next_fetch:
            # each fetch stalls the container while it writes: at most every FETCH_S
            self._tapped, self._next_fetch = list(counts), now + FETCH_S
            self.fetch_tapped()
        return self.observed.complete_rows()

    def fetch_tapped(self, timeout_s: float = 30.0) -> None:
        """Have the tap write its streams and hold them in :attr:`observed` (LaunchError)."""
        name = self.resolve(DUMP_SERVICE)
        try:
            result = _answer(self.dump_client, lambda: self.executor.spin_once(timeout_sec=0.01),
                             time.monotonic() + timeout_s, name)
        except RuntimeError as exc:
            raise LaunchError(f'no usable trace: {exc}') from None
        if result is None or not result.success:
            raise LaunchError(f'no usable trace: {name} failed: '
                              + (result.message if result is not None else 'no response'))
        try:
            self.observed.load(read_streams(result.message))
            os.remove(result.message)
        except (StreamsError, OSError) as exc:
            raise LaunchError(f'no usable trace: {exc}') from None

    def progress_text(self) -> str:
        """Return the message counts per topic, one line."""
        if not self.tap:
            return self.observed.progress_text()
        return ', '.join(f'{self.resolve(TOPICS[k][0])} {c}'
                         for k, c in zip(TOPICS, self.tap_counts))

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

    def close(self) -> None:
        """Destroy the nodes and shut the context down (idempotent)."""
        if self.context.ok():
            self.executor.shutdown(timeout_sec=1.0)
            self.control.destroy_node()
            self.node.destroy_node()
            self.context.try_shutdown()
