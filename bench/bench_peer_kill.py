#!/usr/bin/env python3
"""
Measure how long a publisher is held up when a peer that reads it is killed (SIGKILL).

The plant's cycle publishes ``joint_states`` and ``plant/friction_truth`` at 1 kHz and reads
``effort_commands``; its watchdog zeroes the effort once the commands are older than
``command_timeout``.  When the controller dies with SIGKILL its middleware state is left
behind (shared-memory ports, unacknowledged samples), and Fast DDS has been seen to block
the plant's ``publish()`` for whole seconds (1.0, 2.0, 3.0 s) before going on.  This script
measures that on a bare rclpy pair with the graph's QoS (docs/CONTRACTS.md): a publisher
process (the plant's side) and, per round, a new subscriber process (the controller's side)
that answers each state with a command; once the two are matched and the answers flow, the
subscriber is killed and the publisher's ``publish()`` calls are timed for ``--after`` s.

Each ``--transports`` entry is a value of ``FASTDDS_BUILTIN_TRANSPORTS`` (``DEFAULT`` is
shared memory and UDPv4, the rmw's default; ``UDPv4`` is UDP only).  Prints one JSON line:
per entry the rounds, the longest ``publish()`` after each kill (s) and how many rounds held
a publish longer than 100 ms, and how many new subscribers never heard the publisher (the
peer before them killed).  Timing only; no test asserts on it.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from bench_realtime import bench_ros_env, busy_processes  # noqa: E402

HELD_S = 0.1   # a publish longer than this is a hold-up, not scheduling noise
ANSWERS = 500  # commands a new subscriber sends before it is killed: matched, flowing


def subscriber() -> None:
    """Answer each state with a command until killed (the controller's side)."""
    import rclpy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from adaptive_friction_ros.ros.qos import latest_qos, publisher_qos, stream_qos
    rclpy.init()
    node = rclpy.create_node('peer_kill_subscriber')
    command = Float64MultiArray(data=[0.0])
    pub = node.create_publisher(Float64MultiArray, 'effort_commands', publisher_qos())
    seen = [0]

    def answer(_) -> None:
        seen[0] += 1
        pub.publish(command)

    node.create_subscription(JointState, 'joint_states', answer, latest_qos())
    node.create_subscription(Float64MultiArray, 'plant/friction_truth', lambda _: None,
                             stream_qos())
    # what the publisher reads back when this one never answers: did the states come?
    node.create_timer(0.5, lambda: print(json.dumps({
        'states_seen': seen[0], 'command_readers': pub.get_subscription_count(),
        'state_writers': node.count_publishers('joint_states')}), flush=True))
    rclpy.spin(node)


def publisher(rounds: int, after: float, answer_timeout: float) -> dict:
    """Publish at 1 kHz, kill a new subscriber per round, time publish() (the plant's side)."""
    import rclpy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from adaptive_friction_ros.ros.qos import latest_qos, publisher_qos
    rclpy.init()
    node = rclpy.create_node('peer_kill_publisher')
    states = node.create_publisher(JointState, 'joint_states', publisher_qos())
    truth = node.create_publisher(Float64MultiArray, 'plant/friction_truth', publisher_qos())
    answers = []
    node.create_subscription(Float64MultiArray, 'effort_commands',
                             lambda _: answers.append(time.monotonic()), latest_qos())
    state = JointState(name=['joint'], position=[0.0], velocity=[0.0], effort=[0.0])
    kc = Float64MultiArray(data=[0.5])
    held: list[float] = []

    def cycle() -> None:
        start = time.monotonic()
        states.publish(state)
        truth.publish(kc)
        held.append(time.monotonic() - start)

    node.create_timer(0.001, cycle)

    def spin_for(seconds: float, until=lambda: False) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end and not until():
            rclpy.spin_once(node, timeout_sec=0.01)

    longest: list[float] = []
    unanswered: list[dict] = []
    for k in range(rounds):
        log = tempfile.TemporaryFile()
        peer = subprocess.Popen([sys.executable, __file__, '--role', 'subscriber'],
                                stdout=log, stderr=subprocess.STDOUT)
        answers.clear()
        try:
            spin_for(answer_timeout, lambda: len(answers) >= ANSWERS)
        finally:
            exited = peer.poll()
            seen_here = {'state_readers': states.get_subscription_count(),
                         'command_writers': node.count_publishers('effort_commands')}
            peer.send_signal(signal.SIGKILL)
            peer.wait()
        log.seek(0)
        lines = log.read().decode(errors='replace').splitlines()
        log.close()
        if exited is not None:
            raise RuntimeError(f'the subscriber exited by itself ({exited}): {lines[-20:]}')
        if len(answers) < ANSWERS:
            # a live new reader that never answered: the peer before it was killed
            there = json.loads(lines[-1]) if lines and lines[-1].startswith('{') else {}
            unanswered.append({'round': k + 1, 'commands': len(answers), **seen_here,
                               **there})
            print(f'[peer_kill] round {k + 1}/{rounds}: the new subscriber, alive, never '
                  f'answered: {unanswered[-1]}', file=sys.stderr, flush=True)
        held.clear()
        spin_for(after)
        longest.append(round(max(held), 4))
        print(f'[peer_kill] round {k + 1}/{rounds}: longest publish {max(held):.4f} s',
              file=sys.stderr, flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return {'rounds': rounds, 'longest_publish_s': longest,
            'rounds_held_over_0.1s': sum(t > HELD_S for t in longest),
            'max_s': max(longest), 'subscribers_never_answered': len(unanswered),
            'never_answered': unanswered}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rounds', type=int, default=10, help='kills per entry (10)')
    parser.add_argument('--after', type=float, default=3.5,
                        help='s of publishing timed after each kill (3.5)')
    parser.add_argument('--answer-timeout', type=float, default=20.0,
                        help=f's a new subscriber has to answer {ANSWERS} states (20)')
    parser.add_argument('--transports', default='DEFAULT,UDPv4',
                        help='FASTDDS_BUILTIN_TRANSPORTS values, comma-separated')
    parser.add_argument('--load', type=int, default=0, metavar='N',
                        help='N busy processes beside the runs (0)')
    parser.add_argument('--role', choices=('bench', 'publisher', 'subscriber'),
                        default='bench', help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.role == 'subscriber':
        subscriber()
        return 0
    if args.role == 'publisher':
        print(json.dumps(publisher(args.rounds, args.after, args.answer_timeout)))
        return 0
    result = {'load_average_1min': os.getloadavg()[0], 'load': args.load}
    with busy_processes(args.load):
        for transports in args.transports.split(','):
            result[transports] = _entry(transports, args)
    print(json.dumps(result))
    return 0


def _entry(transports: str, args: argparse.Namespace) -> dict:
    """Run the publisher process of one transports entry on a free domain id."""
    with bench_ros_env() as env:
        out = subprocess.run([sys.executable, __file__, '--role', 'publisher',
                              '--rounds', str(args.rounds), '--after', str(args.after),
                              '--answer-timeout', str(args.answer_timeout)],
                             env={**env, 'FASTDDS_BUILTIN_TRANSPORTS': transports},
                             stdout=subprocess.PIPE, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


if __name__ == '__main__':
    sys.exit(main())
