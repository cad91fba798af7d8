"""
Plumbing shared by every node: QoS, parameters, diagnostics, conversions, spin loop.

Nothing here computes control: the nodes convert messages to plain lists of floats, call
the core objects and publish.  Times are integer nanoseconds (see
:mod:`adaptive_friction_ros.core.timebase`); seconds are derived only through
``timebase.seconds``.
"""

from __future__ import annotations

import array
import math
import os
import signal
import threading
import time
from typing import Any, Callable, Sequence

from adaptive_friction_ros.core import params as core_params
from adaptive_friction_ros.core.timebase import NS_PER_S
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

__all__ = [
    'MODES', 'publisher_qos', 'latest_qos', 'stream_qos', 'recorder_qos', 'clock_qos',
    'declare_mode', 'declare_section', 'SectionParameters', 'DiagnosticsReporter',
    'JointMatcher', 'stamp_to_ns', 'ns_to_stamp', 'array_msg', 'array_values', 'run_node',
    'percentile',
]

MODES = ('realtime', 'lockstep')

#: Writer history: deep enough that a slow sink (monitor, recorder) loses nothing.
PUBLISHER_DEPTH = 1000
#: Reader history of the estimator and the sinks (every message is processed).
STREAM_DEPTH = 1000
RECORDER_DEPTH = 10000


def _durability(mode: str) -> DurabilityPolicy:
    # lockstep: transient-local, so that a subscription matched a little late still gets the
    # step's message (the pipeline waits for it, so nothing older is ever replayed to it).
    if mode == 'lockstep':
        return DurabilityPolicy.TRANSIENT_LOCAL
    return DurabilityPolicy.VOLATILE


def publisher_qos(mode: str = 'realtime') -> QoSProfile:
    """Return the publishers' QoS: RELIABLE, KEEP_LAST (deep)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PUBLISHER_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=_durability(mode))


def latest_qos(mode: str = 'realtime') -> QoSProfile:
    """Return the controller's subscription QoS: RELIABLE, KEEP_LAST 1 (latest wins)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE, durability=_durability(mode))


def stream_qos(mode: str = 'realtime') -> QoSProfile:
    """Return the QoS of a subscription that must see every message (estimator, monitor)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=_durability(mode))


def recorder_qos() -> QoSProfile:
    """Return the recorder's QoS: RELIABLE, deep, volatile (compatible with any writer)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def clock_qos(mode: str = 'lockstep') -> QoSProfile:
    """Return the QoS of /clock (written by the plant, read by the reference in lockstep)."""
    return stream_qos(mode) if mode == 'lockstep' else publisher_qos(mode)


# --------------------------------------------------------------------------- parameters
_KIND_TYPES = {
    'float': Parameter.Type.DOUBLE, 'int': Parameter.Type.INTEGER, 'bool': Parameter.Type.BOOL,
    'str': Parameter.Type.STRING, 'float[]': Parameter.Type.DOUBLE_ARRAY,
    'str[]': Parameter.Type.STRING_ARRAY,
}
_READ_ONLY = ('joints', 'model', 'rate_hz')  # fixed for a run: one step everywhere


def _descriptor(spec: core_params.ParamSpec) -> ParameterDescriptor:
    rng = spec.range_text()
    text = spec.description + (f' Range: {rng}.' if rng else '')
    if spec.per_joint:
        text += ' One value per joint (a single value applies to every joint).'
    desc = ParameterDescriptor(
        name=spec.name, type=_KIND_TYPES[spec.kind].value, description=text,
        additional_constraints=rng, read_only=spec.name in _READ_ONLY)
    lo = -math.inf if spec.minimum is None else spec.minimum
    hi = math.inf if spec.maximum is None else spec.maximum
    if spec.kind == 'float' and (spec.minimum is not None or spec.maximum is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(max(lo, -1.7e308)), to_value=float(min(hi, 1.7e308)), step=0.0)]
    elif spec.kind == 'int' and (spec.minimum is not None or spec.maximum is not None):
        desc.integer_range = [IntegerRange(
            from_value=int(max(lo, -2**62)), to_value=int(min(hi, 2**62)), step=1)]
    return desc


def _to_param_type(spec: core_params.ParamSpec, value: Any) -> Any:
    """Coerce ints to floats where a float is declared (YAML ``1`` for ``1.0``)."""
    if spec.kind == 'float' and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if spec.kind == 'float[]':
        items = list(value) if isinstance(value, (list, tuple, array.array)) else [value]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            return [float(v) for v in items]
        return items
    if spec.kind == 'str[]':
        return list(value) if isinstance(value, (list, tuple)) else [value]
    if spec.kind == 'int' and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _plain(value: Any) -> Any:
    if isinstance(value, array.array):
        return list(value)
    if isinstance(value, tuple):
        return list(value)
    return value


class SectionParameters:
    """
    The ROS parameters of one core section, validated by :mod:`core.params`.

    ``values`` is the current validated section dict.  A ``ros2 param set`` is checked
    against the whole section; a refused value keeps the old one and the reason is returned
    to the caller.  After an accepted change ``on_change(values)`` runs (the node retunes on
    its next cycle) and one info line is logged.
    """

    def __init__(self, node: Node, section: str, *,
                 on_change: Callable[[dict], None] | None = None) -> None:
        self.node = node
        self.section = section
        self.specs = {s.name: s for s in core_params.SECTIONS[section]}
        self.on_change = on_change
        overrides = getattr(node, '_parameter_overrides', {})
        raw: dict[str, Any] = {}
        for spec in self.specs.values():
            value = spec.default
            if spec.name in overrides:
                value = _plain(overrides[spec.name].value)
            value = _to_param_type(spec, value)
            node.declare_parameter(spec.name, value, _descriptor(spec), ignore_override=True)
            raw[spec.name] = value
        self.values = core_params.validate_section(section, raw)
        self._pending: dict[str, Any] = {}
        node.add_pre_set_parameters_callback(self._coerce)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._applied)

    def _coerce(self, parameters: list[Parameter]) -> list[Parameter]:
        out = []
        for p in parameters:
            spec = self.specs.get(p.name)
            if spec is not None and p.type_ != Parameter.Type.NOT_SET:
                try:
                    p = Parameter(p.name, value=_to_param_type(spec, _plain(p.value)))
                except TypeError:
                    pass  # left to the type check, which gives the reason
            out.append(p)
        return out

    def _candidate(self, parameters: list[Parameter]) -> dict[str, Any]:
        raw = {name: _plain(self.node.get_parameter(name).value) for name in self.specs}
        for p in parameters:
            if p.name in self.specs:
                raw[p.name] = _plain(p.value)
        return core_params.validate_section(self.section, raw,
                                            n_joints=len(self.values['joints']))

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        if not any(p.name in self.specs for p in parameters):
            return SetParametersResult(successful=True)
        try:
            self._pending = self._candidate(parameters)
        except core_params.ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _applied(self, parameters: list[Parameter]) -> None:
        names = [p.name for p in parameters if p.name in self.specs]
        if not names or not self._pending:
            return
        self.values = self._pending
        self._pending = {}
        self.node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{n}={self.values[n]}' for n in names))
        if self.on_change is not None:
            self.on_change(self.values)


def declare_section(node: Node, section: str, *,
                    on_change: Callable[[dict], None] | None = None) -> dict:
    """
    Declare every parameter of ``core.params.SECTIONS[section]``; return the valid dict.

    The :class:`SectionParameters` object is kept on the node as ``node.section_params``.
    Raises :class:`core.params.ParameterError` when the initial values are invalid.
    """
    holder = SectionParameters(node, section, on_change=on_change)
    node.section_params = holder
    return holder.values


def declare_mode(node: Node) -> str:
    """Declare the read-only ``mode`` parameter (realtime | lockstep) and return it."""
    desc = ParameterDescriptor(
        description='Timing mode: realtime (wall-clock timers) or lockstep (one step per '
                    'command, sim time on /clock). Range: one of realtime, lockstep.',
        additional_constraints='one of realtime, lockstep', read_only=True)
    mode = node.declare_parameter('mode', 'realtime', desc).value
    if mode not in MODES:
        raise core_params.ParameterError('mode', f'{mode!r} is not one of realtime, lockstep')
    return mode


# --------------------------------------------------------------------------- diagnostics
def percentile(values: Sequence[float], q: float) -> float:
    """Return a percentile, ``q`` in 0..100 (linear interpolation), of ``values``."""
    data = sorted(values)
    if not data:
        return math.nan
    pos = (len(data) - 1) * q / 100.0
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(data) - 1)
    return data[lo] + (data[hi] - data[lo]) * (pos - lo)


class DiagnosticsReporter:
    """
    Per-cycle statistics, published as diagnostic_msgs/DiagnosticArray on /diagnostics.

    ``tick()`` is called once per cycle (cheap: one monotonic clock read and a store into a
    preallocated ring of periods).  A 1 Hz steady-clock timer publishes: achieved rate (Hz),
    period jitter p99 (|period - nominal|, us), overruns (periods > 1.5 nominal), stale
    inputs, rejected messages, saturated commands, plus ``extra()`` key/values.  Nothing is
    logged per cycle.
    """

    def __init__(self, node: Node, *, nominal_rate_hz: float | None, window: int = 4096,
                 hardware_id: str = 'adaptive_friction_ros',
                 extra: Callable[[], dict] | None = None) -> None:
        self.node = node
        self.nominal_ns = (NS_PER_S / nominal_rate_hz) if nominal_rate_hz else None
        self._ring = array.array('d', bytes(8 * window))
        self._window = window
        self._count = 0          # ticks ever
        self._last_ns: int | None = None
        self._report_ticks = 0
        self._report_ns = time.monotonic_ns()
        self.cycles = 0
        self.overruns = 0
        self.stale_inputs = 0
        self.rejected_messages = 0
        self.saturated = 0
        self.extra = extra
        self.hardware_id = hardware_id
        self.last_values: dict[str, str] = {}
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._timer = node.create_timer(1.0, self.publish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def tick(self) -> None:
        """Record the start of one cycle."""
        now = time.monotonic_ns()
        if self._last_ns is not None:
            period = now - self._last_ns
            self._ring[self._count % self._window] = period
            self._count += 1
            if self.nominal_ns is not None and period > 1.5 * self.nominal_ns:
                self.overruns += 1
        self._last_ns = now
        self.cycles += 1

    def periods_ns(self) -> list[float]:
        """Return the recorded periods (newest ``window`` cycles), ns."""
        n = min(self._count, self._window)
        return list(self._ring[:n])

    def summary(self) -> dict[str, float]:
        """Return the current statistics as numbers (rate over the last report interval)."""
        now = time.monotonic_ns()
        elapsed = max(now - self._report_ns, 1)
        rate = (self.cycles - self._report_ticks) * NS_PER_S / elapsed
        n = min(self._count, self._window)
        jitter = math.nan
        if n and self.nominal_ns is not None:
            periods = np.frombuffer(self._ring, dtype=np.float64, count=n)
            jitter = float(np.percentile(np.abs(periods - self.nominal_ns), 99.0)) / 1e3
        return {'rate_hz': rate, 'period_jitter_p99_us': jitter,
                'overruns': self.overruns, 'cycles': self.cycles,
                'stale_inputs': self.stale_inputs, 'rejected_messages': self.rejected_messages,
                'saturated': self.saturated}

    def publish(self) -> None:
        """Publish one DiagnosticArray (called by the 1 Hz timer)."""
        values = self.summary()
        self._report_ticks = self.cycles
        self._report_ns = time.monotonic_ns()
        if self.extra is not None:
            values.update(self.extra())
        status = DiagnosticStatus()
        status.name = f'{self.node.get_name()}: loop'
        status.hardware_id = self.hardware_id
        problems = values['stale_inputs'] or values['rejected_messages']
        status.level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
        status.message = 'stale or rejected inputs' if problems else 'ok'
        self.last_values = {k: _fmt(v) for k, v in values.items()}
        status.values = [KeyValue(key=k, value=v) for k, v in self.last_values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [status]
        self._pub.publish(msg)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else f'{value:.6g}'
    return str(value)


# --------------------------------------------------------------------------- conversions
def stamp_to_ns(stamp: Time) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Return integer nanoseconds as a builtin_interfaces/Time."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


class JointMatcher:
    """
    Map the joint order of incoming messages onto the ``joints`` parameter, by name.

    The index map is cached for the last name list seen, so matching costs one tuple
    comparison per message.
    """

    def __init__(self, joints: Sequence[str]) -> None:
        self.joints = list(joints)
        self._names: tuple | None = None
        self._index: list[int] | None = None

    def index(self, names: Sequence[str]) -> list[int] | None:
        """Return, per configured joint, its position in ``names``; None if one is missing."""
        key = tuple(names)
        if key != self._names:
            self._names = key
            where = {name: i for i, name in enumerate(key)}
            try:
                self._index = [where[j] for j in self.joints]
            except KeyError:
                self._index = None
        return self._index

    def pick(self, names: Sequence[str], values: Sequence[float]) -> list[float] | None:
        """Return ``values`` reordered to the configured joints (None if incomplete)."""
        idx = self.index(names)
        if idx is None or len(values) < len(names):
            return None
        return [float(values[i]) for i in idx]

    def joint_state(self, msg, *, need_effort: bool = False):
        """
        Return (x, v, effort) lists from a sensor_msgs/JointState, or None to reject.

        ``effort`` is None when the message carries none and ``need_effort`` is false.
        """
        idx = self.index(msg.name)
        n = len(msg.name)
        if idx is None or len(msg.position) != n or len(msg.velocity) != n:
            return None
        x = [float(msg.position[i]) for i in idx]
        v = [float(msg.velocity[i]) for i in idx]
        if len(msg.effort) == n:
            u = [float(msg.effort[i]) for i in idx]
        elif need_effort:
            return None
        else:
            u = None
        return x, v, u

    def trajectory_point(self, msg):
        """
        Return (pos, vel, acc) lists from a trajectory_msgs/JointTrajectory, or None.

        Missing velocities/accelerations are taken as zero.
        """
        if not msg.points:
            return None
        idx = self.index(msg.joint_names)
        point = msg.points[0]
        n = len(msg.joint_names)
        if idx is None or len(point.positions) != n:
            return None
        pos = [float(point.positions[i]) for i in idx]
        vel = ([float(point.velocities[i]) for i in idx] if len(point.velocities) == n
               else [0.0] * len(idx))
        acc = ([float(point.accelerations[i]) for i in idx] if len(point.accelerations) == n
               else [0.0] * len(idx))
        return pos, vel, acc


def array_msg(values: Sequence[float], msg: Float64MultiArray | None = None
              ) -> Float64MultiArray:
    """Return a Float64MultiArray of ``values`` with layout.dim[0].label = "joints"."""
    if msg is None:
        msg = Float64MultiArray()
    n = len(values)
    if len(msg.layout.dim) != 1 or msg.layout.dim[0].size != n:
        msg.layout.dim = [MultiArrayDimension(label='joints', size=n, stride=n)]
    msg.data = [float(v) for v in values]
    return msg


def array_values(msg: Float64MultiArray, n: int) -> list[float] | None:
    """Return the data of a per-joint Float64MultiArray (None if it has not ``n`` values)."""
    if len(msg.data) != n:
        return None
    return [float(v) for v in msg.data]


# --------------------------------------------------------------------------- main loop
def make_executor(context=None):
    """Return the EventsExecutor when available (``AFR_EXECUTOR=single`` opts out)."""
    if os.environ.get('AFR_EXECUTOR', 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except ImportError:  # pragma: no cover - older rclpy
            pass
    return SingleThreadedExecutor(context=context)


def count_sent(node: Node) -> dict[str, int]:
    """
    Count every ``publish()`` of the node's publishers; return the live topic -> count map.

    Used by :func:`run_node` to log what each node sent when it exits (the recorder's
    "nothing lost" check compares these lines with the bag).
    """
    sent: dict[str, int] = {}
    for pub in list(node.publishers):
        topic = pub.topic_name
        sent.setdefault(topic, 0)

        def publish(msg, _publish=pub.publish, _topic=topic) -> None:
            _publish(msg)
            sent[_topic] += 1
        pub.publish = publish
    return sent


def log_sent(node: Node, sent: dict[str, int], *, ack_timeout_s: float = 1.0) -> None:
    """Wait (bounded) until the reliable readers acknowledged, then log the sent counts."""
    from rclpy.duration import Duration
    deadline = time.monotonic() + ack_timeout_s      # one bound for all publishers
    for pub in list(node.publishers):
        left = deadline - time.monotonic()
        if left <= 0:
            break
        try:
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # noqa: B902 - best effort on the way out
            pass
    if sent:
        node.get_logger().info('sent on exit: ' + ', '.join(
            f'{topic} {count}' for topic, count in sorted(sent.items())))


class FixedRate:
    """
    A fixed-rate cycle run by :func:`run_node` on absolute deadlines (steady clock).

    An rclpy timer drops every period it fires late by more than a period, so a busy machine
    loses cycles and the rate sags.  Here the deadline advances by exactly one period per
    cycle, as ros2_control's control loop does: a late cycle runs at once and the next one
    on its own deadline; only after ``resync_periods`` missed periods is the schedule
    restarted from now (each restart counts one overrun in ``resyncs``).
    """

    def __init__(self, period_ns: int, callback: Callable[[], None], *,
                 resync_periods: int = 20) -> None:
        self.period_ns = int(period_ns)
        self.callback = callback
        self.resync_ns = resync_periods * self.period_ns
        self.next_ns = time.monotonic_ns() + self.period_ns
        self.resyncs = 0
        self.cancelled = False

    def cancel(self) -> None:
        """Stop calling the callback (as ``Timer.cancel``)."""
        self.cancelled = True

    def run_due(self, now_ns: int) -> bool:
        """Run the cycle if its deadline has passed; return whether it ran."""
        if self.cancelled or now_ns < self.next_ns:
            return False
        self.next_ns += self.period_ns
        if now_ns - self.next_ns > self.resync_ns:
            self.next_ns = now_ns + self.period_ns
            self.resyncs += 1
        self.callback()
        return True


def _fixed_rates(node: Node) -> list[FixedRate]:
    return node.__dict__.setdefault('fixed_rates', [])


def create_fixed_rate(node: Node, period_ns: int, callback: Callable[[], None]) -> FixedRate:
    """Register a fixed-rate cycle of ``node`` (run by :func:`run_node`); return it."""
    cycle = FixedRate(period_ns, callback)
    _fixed_rates(node).append(cycle)
    return cycle


def _spin(executor, node: Node, stop: list) -> None:
    """Spin until stopped, running the node's fixed-rate cycles on their deadlines."""
    cycles = _fixed_rates(node)   # the live list: a cycle may be created later (plant start)
    while rclpy.ok() and not stop and not getattr(node, 'done', False):
        now = time.monotonic_ns()
        ran, next_ns = False, None
        for cycle in cycles:  # every due cycle runs, not just the first
            if cycle.cancelled:
                continue
            ran = cycle.run_due(now) or ran
            if next_ns is None or cycle.next_ns < next_ns:
                next_ns = cycle.next_ns
        if ran:
            continue
        wait_s = 0.1 if next_ns is None else max(next_ns - now, 0) / 1e9
        executor.spin_once(timeout_sec=wait_s)


def run_node(node_cls: Callable[..., Node], args: list[str] | None = None,
             **kwargs: Any) -> int:
    """
    Init rclpy, build ``node_cls(**kwargs)``, spin it, shut down cleanly; return exit code.

    SIGINT (Ctrl-C) and SIGTERM set a flag that ends the loop (no exception is raised inside
    an executor callback, which the EventsExecutor would turn into an abort).  A node may set
    ``node.done = True`` to end on its own, and ``node.exit_code``.  Invalid initial
    parameters print one line and return 2.
    """
    stop = []

    def on_signal(signum, _frame) -> None:
        stop.append(signum)

    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    sent: dict[str, int] = {}
    code = 0
    try:
        node = node_cls(**kwargs)
        sent = count_sent(node)
        executor = make_executor()
        executor.add_node(node)
        _spin(executor, node, stop)
        code = int(getattr(node, 'exit_code', 0))
    except core_params.ParameterError as exc:
        print(f'error: invalid parameter {exc}', flush=True)
        code = 2
    except ParameterException as exc:  # refused by a descriptor (type, range)
        print(f'error: invalid parameter: {exc}', flush=True)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                log_sent(node, sent)
            except Exception:  # noqa: B902 - shutting down anyway
                pass
            try:
                node.destroy_node()
            except Exception:  # noqa: B902 - shutting down anyway
                pass
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code
