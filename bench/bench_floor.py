#!/usr/bin/env python3
"""
Measure the middleware's floor: the graph's topology with callbacks that do nothing.

Four rclpy nodes in one process on the EventsExecutor, as ``container`` composes them, with
the graph's topics, message types and QoS (docs/CONTRACTS.md) and no parsing, no core and
no diagnostics: per period the plant's timer publishes ``joint_states`` and
``plant/friction_truth``; the reference's timer publishes ``reference``; the estimator
answers each state with ``friction_estimate``; the controller answers the estimate of a
state with ``effort_commands`` (latest wins, KEEP_LAST 1, as the realtime controller and
plant read).  What the real graph costs beyond these figures is the package's own Python
work; what these figures cost is rclpy's and Fast DDS's per message and per timer.

``--observer`` adds a second process that reads the five topics raw, polling every 1 ms
(as the launcher's monitor or a recorder does): each of its readers costs the writers a
shared-memory delivery.  ``--lockstep-steps N`` then runs the chain as fast as it closes
(the plant steps on each command, the reference answers each state), as lockstep does.
The nodes' subscriptions take the bytes (raw, as the package's nodes read their inputs);
``--deserialise`` measures rclpy's default instead.

Prints one JSON line: rate, jitter and latency with the definitions of metrics.json
(:func:`adaptive_friction_ros.core.alignment.loop_timing`), the process's CPU (cores, from
/proc) and the lockstep steps per second.  Timing only; no test asserts on it.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from adaptive_friction_ros.core import topics  # noqa: E402
from adaptive_friction_ros.core.alignment import loop_timing  # noqa: E402
from adaptive_friction_ros.ros.qos import latest_qos, publisher_qos, stream_qos  # noqa: E402
from adaptive_friction_ros.ros.runner import fine_timer_slack  # noqa: E402
import numpy as np  # noqa: E402

PERIOD_NS = 1_000_000


def cpu_seconds() -> float:
    """Return this process's user + system CPU time, s."""
    t = os.times()
    return t.user + t.system


ROLES = ('plant', 'reference', 'estimator', 'controller')


def build_graph(rclpy, *, lockstep: bool, raw: bool, log: dict, roles=ROLES):
    """Return the skeleton's nodes of ``roles``; ``log`` collects the times the figures need."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from rclpy.clock import Clock, ClockType
    steady = Clock(clock_type=ClockType.STEADY_TIME)
    mode = 'lockstep' if lockstep else 'realtime'
    pub_qos, in_qos, latest = publisher_qos(mode), stream_qos(mode), latest_qos(mode)
    nodes = {role: rclpy.create_node(role) for role in roles}
    plant, reference = nodes.get('plant'), nodes.get('reference')
    estimator, controller = nodes.get('estimator'), nodes.get('controller')
    state = JointState(name=['joint1'], position=[0.0], velocity=[0.0], effort=[0.0])
    truth = Float64MultiArray(data=[50.0])
    ref = JointTrajectory(joint_names=['joint1'],
                          points=[JointTrajectoryPoint(positions=[0.0], velocities=[0.0],
                                                       accelerations=[0.0])])
    khat = Float64MultiArray(data=[0.0])
    effort = Float64MultiArray(data=[0.0])
    if plant:
        state_pub = plant.create_publisher(JointState, topics.JOINT_STATES, pub_qos)
        truth_pub = plant.create_publisher(Float64MultiArray, topics.FRICTION_TRUTH, pub_qos)
    if reference:
        ref_pub = reference.create_publisher(JointTrajectory, topics.REFERENCE, pub_qos)
    if estimator:
        khat_pub = estimator.create_publisher(Float64MultiArray, topics.FRICTION_ESTIMATE,
                                              pub_qos)
    if controller:
        effort_pub = controller.create_publisher(Float64MultiArray, topics.EFFORT_COMMANDS,
                                                 pub_qos)

    def plant_step() -> None:
        now = time.time_ns()
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(now, 1_000_000_000)
        log['arrivals'].append(now)
        log['stamps'].append(now)
        state_pub.publish(state)
        truth_pub.publish(truth)

    def on_effort(_msg) -> None:
        log['command_arrivals'].append(time.time_ns())
        if lockstep and len(log['stamps']) < log['steps']:
            plant_step()

    def on_state_estimator(_msg) -> None:
        khat_pub.publish(khat)

    def on_khat(_msg) -> None:
        log['command_times'].append(time.time_ns())
        effort_pub.publish(effort)

    def on_state_reference(_msg) -> None:
        ref_pub.publish(ref)

    subscriptions = [
        (plant, Float64MultiArray, topics.EFFORT_COMMANDS, on_effort, latest),
        (estimator, JointState, topics.JOINT_STATES, on_state_estimator, in_qos),
        (estimator, JointTrajectory, topics.REFERENCE, None, in_qos),
        (controller, JointState, topics.JOINT_STATES, None, latest),
        (controller, JointTrajectory, topics.REFERENCE, None, latest),
        (controller, Float64MultiArray, topics.FRICTION_ESTIMATE, on_khat, latest)]
    if lockstep:
        subscriptions.append((reference, JointState, topics.JOINT_STATES, on_state_reference,
                              in_qos))
    for node, cls, topic, callback, qos in subscriptions:
        if node is not None:
            node.create_subscription(cls, topic, callback or (lambda _m: None), qos, raw=raw)
    if not lockstep and plant:
        plant.create_timer(PERIOD_NS / 1e9, plant_step, clock=steady)
    if not lockstep and reference:
        reference.create_timer(PERIOD_NS / 1e9, lambda: ref_pub.publish(ref), clock=steady)
    return list(nodes.values()), plant_step


def spin_for(executor, seconds: float, until=None) -> None:
    """Spin ``executor`` for ``seconds`` (or until ``until()`` is true)."""
    from rclpy.task import Future
    never = Future()
    end = time.monotonic() + seconds
    while time.monotonic() < end and not (until and until()):
        executor.spin_until_future_complete(never, timeout_sec=0.1)


def run_graph(*, duration: float, lockstep_steps: int, raw: bool) -> dict:
    """Run the skeleton in realtime for ``duration`` s, then lockstep; return the figures."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    fine_timer_slack()                              # as the package's processes ask
    out: dict = {}
    for lockstep in (False, True):
        if lockstep and not lockstep_steps:
            break
        rclpy.init()
        log = {'arrivals': [], 'stamps': [], 'command_times': [], 'command_arrivals': [],
               'steps': lockstep_steps}
        nodes, plant_step = build_graph(rclpy, lockstep=lockstep, raw=raw, log=log)
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        spin_for(executor, 1.0)                    # discovery, and the timers settle
        for key in ('arrivals', 'stamps', 'command_times', 'command_arrivals'):
            log[key].clear()
        cpu0, wall0 = cpu_seconds(), time.monotonic()
        if lockstep:
            plant_step()
            spin_for(executor, 120.0, until=lambda: len(log['command_arrivals']) >= lockstep_steps)
        else:
            spin_for(executor, duration)
        cpu, wall = cpu_seconds() - cpu0, time.monotonic() - wall0
        if lockstep:
            out['lockstep'] = {'steps': len(log['command_arrivals']),
                               'steps_per_s': round(len(log['command_arrivals']) / wall, 1),
                               'cpu_cores': round(cpu / wall, 3)}
        else:
            timing = loop_timing(np.array(log['command_times']), np.array(log['arrivals']),
                                 np.array(log['stamps']), nominal_ns=PERIOD_NS,
                                 command_arrivals=None)
            out['realtime'] = {**{k: (round(v, 1) if isinstance(v, float) else v)
                                  for k, v in (timing or {}).items()},
                               'cpu_cores': round(cpu / wall, 3)}
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown()
    return out


def run_role(role: str, *, start_ns: int, end_ns: int, raw: bool) -> None:
    """
    Run one skeleton node in realtime from ``start_ns`` to ``end_ns`` (wall clock, ns).

    Prints its log as one JSON line (a process of ``--processes``).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor
    fine_timer_slack()
    rclpy.init()
    log = {'arrivals': [], 'stamps': [], 'command_times': [], 'command_arrivals': []}
    nodes, _ = build_graph(rclpy, lockstep=False, raw=raw, log=log, roles=(role,))
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    spin_for(executor, max(0.0, (start_ns - time.time_ns()) / 1e9))
    for values in log.values():
        values.clear()
    cpu0, wall0 = cpu_seconds(), time.monotonic()
    spin_for(executor, max(0.0, (end_ns - time.time_ns()) / 1e9))
    cpu, wall = cpu_seconds() - cpu0, time.monotonic() - wall0
    print(json.dumps({'role': role, 'cpu_cores': cpu / wall, **log}), flush=True)
    executor.shutdown()
    rclpy.shutdown()


def run_processes(*, duration: float, raw: bool) -> dict:
    """Run the skeleton's four nodes as four processes for ``duration`` s; the figures."""
    start_ns = time.time_ns() + 3_000_000_000      # discovery before the measured span
    end_ns = start_ns + int(duration * 1e9)
    extra = [] if raw else ['--deserialise']
    children = [subprocess.Popen([sys.executable, __file__, '--role', role,
                                  '--start-ns', str(start_ns), '--end-ns', str(end_ns), *extra],
                                 stdout=subprocess.PIPE, text=True) for role in ROLES]
    logs = {}
    try:
        for child in children:
            out, _ = child.communicate(timeout=duration + 60.0)
            line = json.loads(out.strip().splitlines()[-1])
            logs[line['role']] = line
    finally:
        for child in children:
            if child.poll() is None:
                child.kill()
                child.wait()
    plant, controller = logs['plant'], logs['controller']
    timing = loop_timing(np.array(controller['command_times']), np.array(plant['arrivals']),
                         np.array(plant['stamps']), nominal_ns=PERIOD_NS)
    return {'realtime': {**{k: (round(v, 1) if isinstance(v, float) else v)
                            for k, v in (timing or {}).items()},
                         'cpu_cores': round(sum(log['cpu_cores'] for log in logs.values()), 3),
                         'cpu_cores_by_node': {role: round(log['cpu_cores'], 3)
                                               for role, log in logs.items()}}}


def run_bare(duration: float) -> dict:
    """
    Time a 1 kHz loop of absolute-deadline sleeps, no ROS: the machine's wake-up floor.

    ``period_jitter_p99_us`` is defined as in metrics.json (|period - nominal|, p99), on
    the times the loop woke; ``late_p99_us`` is the p99 of how late each wake-up came.
    """
    fine_timer_slack()
    wakes, late = [], []
    deadline = time.monotonic_ns() + PERIOD_NS
    end = deadline + int(duration * 1e9)
    cpu0, wall0 = cpu_seconds(), time.monotonic()
    while deadline < end:
        time.sleep(max(0.0, (deadline - time.monotonic_ns()) / 1e9))
        now = time.monotonic_ns()
        wakes.append(now)
        late.append(now - deadline)
        deadline += PERIOD_NS
        if now > deadline:                          # a missed period: keep the grid
            deadline += (now - deadline) // PERIOD_NS * PERIOD_NS + PERIOD_NS
    cpu, wall = cpu_seconds() - cpu0, time.monotonic() - wall0
    periods = np.diff(np.array(wakes, dtype=np.int64)).astype(float)
    return {'bare': {
        'period_jitter_p99_us': round(float(np.percentile(np.abs(periods - PERIOD_NS),
                                                          99.0)) / 1e3, 1),
        'late_p50_us': round(float(np.percentile(late, 50.0)) / 1e3, 1),
        'late_p99_us': round(float(np.percentile(late, 99.0)) / 1e3, 1),
        'late_max_us': round(max(late) / 1e3, 1),
        'timer_slack_ns': _timer_slack_ns(),
        'cpu_cores': round(cpu / wall, 3)}}


def _timer_slack_ns() -> int | None:
    """Return this thread's timer slack, ns (Linux), else None."""
    try:
        return int(Path('/proc/self/timerslack_ns').read_text())
    except (OSError, ValueError):
        return None


def observe(seconds: float) -> None:
    """Read the five topics raw, polling every 1 ms, for ``seconds`` (the observer process)."""
    import rclpy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory
    rclpy.init()
    node = rclpy.create_node('observer')
    kinds = {topics.JOINT_STATES: JointState, topics.REFERENCE: JointTrajectory,
             topics.FRICTION_ESTIMATE: Float64MultiArray,
             topics.EFFORT_COMMANDS: Float64MultiArray,
             topics.FRICTION_TRUTH: Float64MultiArray}
    subs = [node.create_subscription(cls, name, lambda _m: None, stream_qos(), raw=True)
            for name, cls in kinds.items()]
    end = time.monotonic() + seconds
    taken = 0
    while time.monotonic() < end:
        for sub in subs:
            with sub.handle:
                while sub.handle.take_message(sub.msg_type, True) is not None:
                    taken += 1
        time.sleep(0.001)
    print(json.dumps({'taken': taken}), flush=True)
    rclpy.shutdown()


def main(argv: list[str] | None = None) -> int:
    """Run the measurement and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='realtime run, s')
    parser.add_argument('--lockstep-steps', type=int, default=3000,
                        help='lockstep steps to time (0: skip)')
    parser.add_argument('--observer', action='store_true',
                        help='add a process reading the five topics raw (as the monitor)')
    parser.add_argument('--deserialise', action='store_true',
                        help="the nodes' subscriptions deserialise (rclpy's default) instead "
                        'of taking the bytes (raw, as the nodes read)')
    parser.add_argument('--processes', action='store_true',
                        help='the four nodes in four processes (realtime only), as the '
                        'default graph runs them')
    parser.add_argument('--bare', action='store_true',
                        help='a 1 kHz loop of sleeps, no ROS: the wake-up floor of the machine')
    parser.add_argument('--role', default='graph', choices=('graph', 'observer', *ROLES),
                        help=argparse.SUPPRESS)
    parser.add_argument('--start-ns', type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument('--end-ns', type=int, default=0, help=argparse.SUPPRESS)
    ns = parser.parse_args(argv)
    if ns.role == 'observer':
        observe(ns.duration)
        return 0
    if ns.role in ROLES:
        run_role(ns.role, start_ns=ns.start_ns, end_ns=ns.end_ns, raw=not ns.deserialise)
        return 0
    if ns.bare:
        print(json.dumps({'bench': 'floor', 'duration_s': ns.duration,
                          'load_average_1min': os.getloadavg()[0], **run_bare(ns.duration)}))
        return 0
    watcher = None
    if ns.observer:
        span = ns.duration + 60.0
        watcher = subprocess.Popen([sys.executable, __file__, '--role', 'observer',
                                    '--duration', str(span)], stdout=subprocess.PIPE, text=True)
    try:
        if ns.processes:
            figures = run_processes(duration=ns.duration, raw=not ns.deserialise)
        else:
            figures = run_graph(duration=ns.duration, lockstep_steps=ns.lockstep_steps,
                                raw=not ns.deserialise)
    finally:
        if watcher is not None:
            watcher.kill()
            watcher.wait()
    print(json.dumps({'bench': 'floor', 'observer': ns.observer, 'raw': not ns.deserialise,
                      'processes': ns.processes,
                      'duration_s': ns.duration,
                      'load_average_1min': os.getloadavg()[0], **figures}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
