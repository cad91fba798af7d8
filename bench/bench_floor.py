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
import numpy as np  # noqa: E402

PERIOD_NS = 1_000_000


def cpu_seconds() -> float:
    """Return this process's user + system CPU time, s."""
    t = os.times()
    return t.user + t.system


def build_graph(rclpy, *, lockstep: bool, raw: bool, log: dict):
    """Return the four skeleton nodes; ``log`` collects the times the figures need."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from rclpy.clock import Clock, ClockType
    steady = Clock(clock_type=ClockType.STEADY_TIME)
    mode = 'lockstep' if lockstep else 'realtime'
    pub_qos, in_qos, latest = publisher_qos(mode), stream_qos(mode), latest_qos(mode)
    plant = rclpy.create_node('plant')
    reference = rclpy.create_node('reference')
    estimator = rclpy.create_node('estimator')
    controller = rclpy.create_node('controller')
    state = JointState(name=['joint1'], position=[0.0], velocity=[0.0], effort=[0.0])
    truth = Float64MultiArray(data=[50.0])
    ref = JointTrajectory(joint_names=['joint1'],
                          points=[JointTrajectoryPoint(positions=[0.0], velocities=[0.0],
                                                       accelerations=[0.0])])
    khat = Float64MultiArray(data=[0.0])
    effort = Float64MultiArray(data=[0.0])
    state_pub = plant.create_publisher(JointState, topics.JOINT_STATES, pub_qos)
    truth_pub = plant.create_publisher(Float64MultiArray, topics.FRICTION_TRUTH, pub_qos)
    ref_pub = reference.create_publisher(JointTrajectory, topics.REFERENCE, pub_qos)
    khat_pub = estimator.create_publisher(Float64MultiArray, topics.FRICTION_ESTIMATE, pub_qos)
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
        node.create_subscription(cls, topic, callback or (lambda _m: None), qos, raw=raw)
    else:
        plant.create_timer(PERIOD_NS / 1e9, plant_step, clock=steady)
        reference.create_timer(PERIOD_NS / 1e9, lambda: ref_pub.publish(ref), clock=steady)
    return [plant, reference, estimator, controller], plant_step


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
    parser.add_argument('--role', default='graph', choices=('graph', 'observer'),
                        help=argparse.SUPPRESS)
    ns = parser.parse_args(argv)
    if ns.role == 'observer':
        observe(ns.duration)
        return 0
    watcher = None
    if ns.observer:
        span = ns.duration + 60.0
        watcher = subprocess.Popen([sys.executable, __file__, '--role', 'observer',
                                    '--duration', str(span)], stdout=subprocess.PIPE, text=True)
    try:
        figures = run_graph(duration=ns.duration, lockstep_steps=ns.lockstep_steps,
                            raw=not ns.deserialise)
    finally:
        if watcher is not None:
            watcher.kill()
            watcher.wait()
    print(json.dumps({'bench': 'floor', 'observer': ns.observer, 'raw': not ns.deserialise,
                      'duration_s': ns.duration,
                      'load_average_1min': os.getloadavg()[0], **figures}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
