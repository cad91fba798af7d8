"""
The ``recorder`` node: writes every message of the run's topics into a rosbag2 (mcap) bag.

Parameters (docs/PARAMETERS.md): ``output`` (a new or empty bag directory; default
``rosbag2_YYYY_MM_DD-HH_MM_SS`` in the working directory), ``topics`` (default: every topic of
the interface contract, relative names resolved in the node's namespace), ``scenario``
(stored as custom metadata with the joints, the node parameters and the labels),
``metadata`` (a JSON object of extra custom metadata), ``mode`` (auto = lockstep with
``use_sim_time:=true``), ``flush_interval``.  The parameters of the graph's ``plant``,
``reference``, ``estimator`` and ``controller`` nodes (in the recorder's namespace) are read
through their parameter services once they appear and override the scenario file's, so
``analyze`` knows the run's reference, units and labels.

Subscriptions are RELIABLE with a deep queue and ``raw=True``: the CDR bytes are written as
received (no re-serialisation) with the node clock's time (sim time with use_sim_time) as
log time.  On SIGINT / SIGTERM the recorder drains what is still queued, then closes the
bag (summary, footer, metadata.yaml) and logs the message count per topic; a second signal
closes at once.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
import time
from typing import Any

from adaptive_friction_ros.bag import (BagError, BagWriter, make_qos, normalize_type,
                                       qos_from_rclpy)
from adaptive_friction_ros.core.params import LOOP_SECTIONS, SECTIONS, validate_section
from adaptive_friction_ros.core.paramspec import ParameterError
from adaptive_friction_ros.core.topics import DIAGNOSTICS, TOPIC_TYPES
from adaptive_friction_ros.ros.loop_node import LoopNode
from adaptive_friction_ros.ros.qos import recorder_qos
from adaptive_friction_ros.ros.runner import run_node
from rcl_interfaces.srv import GetParameters
from rclpy.clock import Clock, ClockType
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import DurabilityPolicy, QoSProfile

_DRAIN_QUIET_S, _DRAIN_MAX_S = 0.3, 5.0
#: A run node's parameters, asked for and not answered in this long, are asked again, s.
PARAM_RETRY_S = 2.0


def section_metadata(sections: dict[str, dict]) -> dict[str, str]:
    """Return custom metadata from validated core sections (joints, dt, params, labels)."""
    from adaptive_friction_ros.core.timebase import period_ns
    data: dict[str, str] = {name: json.dumps(values) for name, values in sections.items()}
    plant = sections.get('plant')
    if plant:
        data['joints'] = json.dumps(list(plant['joints']))
        data['dt_ns'] = str(period_ns(plant['rate_hz']))
    try:
        if 'estimator' in sections:
            from adaptive_friction_ros.core.estimators import make_estimator
            data['estimator_label'] = str(make_estimator(sections['estimator']).label)
        if 'controller' in sections:
            from adaptive_friction_ros.core.control import make_controller
            data['controller_label'] = str(make_controller(sections['controller']).label)
    except Exception:  # noqa: B902 -- labels are optional
        pass
    return data


def scenario_metadata(scenario: str) -> dict[str, str]:
    """Return the custom metadata of a scenario; raises ScenarioError when it cannot load."""
    from adaptive_friction_ros.core.scenarios import load_scenario
    scn = load_scenario(scenario)
    data = section_metadata({s: scn.params[s] for s in LOOP_SECTIONS})
    data.update({'scenario': scn.name, 'joints': json.dumps(scn.joints),
                 'dt_ns': str(scn.dt_ns)})
    return data


def _message_class(msgtype: str) -> Any:
    pkg, kind, name = normalize_type(msgtype).split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


class Recorder(LoopNode):
    """Subscribe raw to the configured topics and append every message to a bag."""

    section = 'recorder'

    def __init__(self) -> None:
        super().__init__('recorder')
        values = self.parameters.values
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        output = values['output'] or time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        custom: dict[str, str] = {'mode': self.mode, 'namespace': self.get_namespace()}
        if values['scenario']:
            try:
                custom.update(scenario_metadata(values['scenario']))
            except Exception as exc:  # noqa: B902 -- metadata is best effort
                custom['scenario'] = Path(values['scenario']).stem
                self.get_logger().warning(f'scenario {values["scenario"]!r} not loaded for '
                                          f'the bag metadata: {exc}')
        custom.update(self._extra_metadata(values['metadata']))
        self.writer = BagWriter(output, custom_data=custom,
                                flush_interval_s=values['flush_interval'])
        try:
            self.writer.open()
        except BagError as exc:
            raise ParameterError('output', str(exc)) from None
        self.output = Path(output)
        self._subs: dict[str, Any] = {}
        self._types: dict[str, str] = {}
        self._pending = [self.resolve_topic_name(t) for t in values['topics']]
        self._latched = {self.resolve_topic_name(name) for name in TOPIC_TYPES
                         if name != DIAGNOSTICS}
        self._subscribe_known()
        # graph polling and draining run on the steady clock (sim time stops with the plant)
        self._graph_timer = self.create_timer(0.2, self._poll_graph, clock=steady)
        # the live nodes' parameters win over the scenario file (--params, overrides)
        self._params: dict[str, dict | None] = dict.fromkeys(LOOP_SECTIONS)
        self._param_clients: dict[str, Any] = {}
        self._param_futures: dict[str, tuple[Any, float]] = {}   # (future, sent at)
        self._last_msg = time.monotonic()
        self._stop_since: float | None = None
        self._drain_timer = self.create_timer(0.05, self._check_drain, clock=steady)
        self.get_logger().info(f'recording {len(self._pending) + len(self._subs)} topics '
                               f'to {self.output} (mode {self.mode})')

    def timing_mode(self, values: dict) -> str:  # noqa: D102
        if values['mode'] != 'auto':
            return values['mode']
        return 'lockstep' if self.get_parameter('use_sim_time').value else 'realtime'

    @staticmethod
    def _extra_metadata(text: str) -> dict[str, str]:
        if not text:
            return {}
        try:
            more = json.loads(text)
            if not isinstance(more, dict):
                raise ValueError('not a JSON object')
        except ValueError as exc:
            raise ParameterError('metadata', f'invalid JSON object: {exc}') from None
        return {str(k): v if isinstance(v, str) else json.dumps(v) for k, v in more.items()}

    # -- stopping: drain first -------------------------------------------------------------
    def on_signal(self, signum: int) -> None:  # noqa: D102
        if self._stop_since is None:
            self._stop_since = time.monotonic()
            self.get_logger().info('stop requested: draining, then closing the bag')
        else:
            self.done = True     # a second signal: close now

    def _check_drain(self) -> None:
        if self._stop_since is None or self.done:
            return
        now = time.monotonic()
        if (now - max(self._last_msg, self._stop_since) >= _DRAIN_QUIET_S
                or now - self._stop_since >= _DRAIN_MAX_S):
            self.done = True

    # -- subscriptions ---------------------------------------------------------------------
    def _qos(self, topic: str) -> QoSProfile:
        qos = recorder_qos()
        if self.mode == 'lockstep' and topic in self._latched:
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL   # the lockstep writers latch
        return qos

    def _subscribe(self, topic: str, msgtype: str) -> None:
        cls = _message_class(msgtype)
        self._types[topic] = normalize_type(msgtype)
        self._subs[topic] = self.create_subscription(
            cls, topic, lambda data, topic=topic: self._on_message(topic, data),
            self._qos(topic), raw=True)

    def _subscribe_known(self) -> None:
        known = {self.resolve_topic_name(name): msgtype for name, msgtype in TOPIC_TYPES.items()}
        for topic in list(self._pending):
            if topic in known:
                self._subscribe(topic, known[topic])
                self._pending.remove(topic)

    def _poll_graph(self) -> None:
        if self._pending:
            graph = dict(self.get_topic_names_and_types())
            for topic in list(self._pending):
                types = graph.get(topic)
                if types:
                    self._pending.remove(topic)
                    try:
                        self._subscribe(topic, types[0])
                        self.get_logger().info(f'recording {topic} ({types[0]})')
                    except (ImportError, AttributeError, ValueError) as exc:
                        self.get_logger().error(f'{topic}: cannot record {types[0]}: {exc}')
        self._poll_params()

    def _poll_params(self) -> None:
        """
        Ask each run node for its parameters (for the bag's custom metadata).

        A request unanswered after PARAM_RETRY_S is dropped and sent again: a service
        whose reply writer has not yet matched the client's reader drops the reply
        (rmw: "failed to send response (timeout)"), and the bag would never get them.
        """
        now = time.monotonic()
        for section, values in self._params.items():
            if values is not None:
                continue
            client = self._param_clients.get(section)
            pending = self._param_futures.get(section)
            if pending is not None:
                future, sent = pending
                if future.done() or now - sent < PARAM_RETRY_S:
                    continue
                client.remove_pending_request(future)
                del self._param_futures[section]
                self.get_logger().info(f'no reply from {section}/get_parameters in '
                                       f'{PARAM_RETRY_S:g} s; asking again')
            if client is None:
                client = self.create_client(GetParameters, f'{section}/get_parameters')
                self._param_clients[section] = client
            if not client.service_is_ready():
                continue
            names = [spec.name for spec in SECTIONS[section]]
            future = client.call_async(GetParameters.Request(names=names))
            self._param_futures[section] = (future, now)
            future.add_done_callback(
                lambda fut, section=section, names=names: self._on_params(section, names, fut))

    def _on_params(self, section: str, names: list[str], future: Any) -> None:
        try:
            raw = {n: parameter_value_to_python(v)
                   for n, v in zip(names, future.result().values)}
            values = validate_section(section, {k: list(v) if isinstance(v, tuple) else v
                                                for k, v in raw.items()})
        except Exception as exc:  # noqa: B902 -- metadata is best effort
            self.get_logger().warning(f'parameters of {section} not usable: {exc}')
            self._params[section] = {}
            return
        self._params[section] = values
        self.writer.update_custom_data(section_metadata({section: values}))
        self.get_logger().info(f'stored the parameters of {section} in the bag metadata')

    # -- messages ----------------------------------------------------------------------------
    def _on_message(self, topic: str, data: bytes) -> None:
        if self.writer.closed:
            return
        self._last_msg = time.monotonic()
        if not self.writer.has_topic(topic):
            infos = self.get_publishers_info_by_topic(topic)
            qos = [qos_from_rclpy(i.qos_profile) for i in infos] or [make_qos()]
            self.writer.add_topic(topic, self._types[topic], qos=qos)
        self.writer.write(topic, data, self.get_clock().now().nanoseconds)
        self.diagnostics.cycles += 1

    def status(self):  # noqa: D102
        level, message, _ = super().status()
        counts = self.writer.counts
        extra: dict[str, Any] = {'messages': sum(counts.values()),
                                 'bytes': self.writer.payload_bytes, 'topics': len(counts),
                                 'metadata_pending': sum(1 for v in self._params.values()
                                                         if v is None)}
        extra.update({f'count {t}': c for t, c in counts.items()})
        return level, message, extra

    def close(self, **kwargs: Any) -> None:
        """Close the bag and log what was written (idempotent)."""
        if self.writer.closed:
            return
        self.writer.close()
        counts = self.writer.counts
        text = ', '.join(f'{t} {c}' for t, c in counts.items()) or 'no messages'
        self.get_logger().info(f'closed bag {self.output}: {sum(counts.values())} messages '
                               f'({text})')


def main(args: list[str] | None = None) -> int:
    """Run the recorder node until Ctrl-C or SIGTERM; the bag is closed on the way out."""
    return run_node(Recorder, args, doc=__doc__)


if __name__ == '__main__':
    raise SystemExit(main())
