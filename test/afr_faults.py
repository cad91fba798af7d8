"""
A fault injector: a separate node that publishes malformed messages on a live graph.

``FaultInjector(context, qos_mode=..., namespace=...)`` watches the graph's
``joint_states`` and, once the run is going, publishes rounds of bad messages mixed into
it: one message of every kind (:data:`KINDS`) per round, on the topics that kind applies to
in turn, so that N rounds give N messages of each kind and every (topic, kind) pair about
equally often.  Each message fails for exactly one reason (a NaN message carries a fresh
stamp and the right names; an old-stamp one is well formed; a malformed one is published
raw, bytes cut short), so the node-side counts per topic and reason can be checked exactly
against :attr:`FaultInjector.sent`.
"""

from __future__ import annotations

import math
import time

#: kind of bad message (a reason of ros.messages.REASONS) -> the topics it is injected on
KINDS = {
    'non_finite': ('joint_states', 'reference', 'friction_estimate', 'effort_commands'),
    'length': ('joint_states', 'reference', 'friction_estimate', 'effort_commands'),
    'joint_names': ('joint_states', 'reference'),
    'old_stamp': ('joint_states', 'reference'),
    'layout': ('friction_estimate', 'effort_commands'),
    'empty': ('reference',),
    'malformed': ('joint_states', 'reference', 'friction_estimate', 'effort_commands'),
}
#: a payload cut short inside its first field (published raw, as bytes)
MALFORMED = b'\x00\x01\x00\x00' + b'\xff' * 7
#: an old stamp is this much older than the newest state the injector saw: older than any
#: stamp the nodes accepted, even after a stall of the reference node on a loaded machine
OLD_NS = 500_000_000


class FaultInjector:
    """Publish rounds of malformed messages (see the module docstring)."""

    def __init__(self, context, *, qos_mode: str, namespace: str = '/',
                 joints=('joint1',)) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        self.node = rclpy.create_node('fault_injector', namespace=namespace, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        durability = (DurabilityPolicy.TRANSIENT_LOCAL if qos_mode == 'lockstep'
                      else DurabilityPolicy.VOLATILE)
        # deep: a writer history of 1 drops a burst's messages before a slow reader has them
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=durability)
        self.joints = list(joints)
        self.pubs = {'joint_states': self.node.create_publisher(JointState, 'joint_states', qos),
                     'reference': self.node.create_publisher(JointTrajectory, 'reference', qos),
                     'friction_estimate': self.node.create_publisher(
                         Float64MultiArray, 'friction_estimate', qos),
                     'effort_commands': self.node.create_publisher(
                         Float64MultiArray, 'effort_commands', qos)}
        watch = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                           durability=durability)
        self.newest = 0
        self.states_seen = 0
        self.node.create_subscription(JointState, 'joint_states', self._on_state, watch)
        self.sent = {(topic, kind): 0 for kind, topics in KINDS.items() for topic in topics}
        self.rounds = 0

    def _on_state(self, msg) -> None:
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if msg.name == self.joints and all(map(math.isfinite, msg.position)) \
                and len(msg.position) == len(self.joints):
            self.newest = max(self.newest, stamp)
            self.states_seen += 1

    def spin(self, timeout_s: float) -> None:
        """Process the injector's callbacks for up to ``timeout_s``."""
        self.executor.spin_once(timeout_sec=timeout_s)

    def wait_for_run(self, states: int = 100, timeout_s: float = 60.0) -> None:
        """Wait for ``states`` good states, and stamps old enough for an older one."""
        deadline = time.monotonic() + timeout_s
        while self.states_seen < states or self.newest < 2 * OLD_NS:
            assert time.monotonic() < deadline, 'the graph did not start'
            self.spin(0.01)

    def _stamp(self, msg, ns: int) -> None:
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(max(ns, 0), 10**9)

    def _state(self, kind: str):
        from sensor_msgs.msg import JointState
        n = len(self.joints)
        msg = JointState(name=list(self.joints), position=[0.0] * n, velocity=[0.0] * n,
                         effort=[0.0] * n)
        self._stamp(msg, self.newest + 1)
        if kind == 'non_finite':
            msg.position = [math.nan] * n
            msg.velocity = [math.inf] * n
        elif kind == 'length':
            msg.position = [0.0] * (n + 1)
        elif kind == 'joint_names':
            msg.name = ['not_a_joint'] * 1
            msg.position, msg.velocity, msg.effort = [0.0], [0.0], [0.0]
        elif kind == 'old_stamp':
            self._stamp(msg, self.newest - OLD_NS)
        return msg

    def _reference(self, kind: str):
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
        n = len(self.joints)
        point = JointTrajectoryPoint(positions=[0.0] * n, velocities=[0.0] * n,
                                     accelerations=[0.0] * n)
        msg = JointTrajectory(joint_names=list(self.joints), points=[point])
        self._stamp(msg, self.newest + 1)
        if kind == 'non_finite':
            point.positions = [math.nan] * n
        elif kind == 'length':
            point.positions = [0.0] * (n + 2)
        elif kind == 'joint_names':
            msg.joint_names = ['not_a_joint'] * n
        elif kind == 'old_stamp':
            self._stamp(msg, self.newest - OLD_NS)
        elif kind == 'empty':
            msg.points = []
        return msg

    def _array(self, kind: str):
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension
        n = len(self.joints)
        msg = Float64MultiArray(data=[1.0] * n)
        msg.layout.dim = [MultiArrayDimension(label='joints', size=n, stride=n)]
        if kind == 'non_finite':
            msg.data = [math.nan] * n
        elif kind == 'length':
            msg.layout.dim = []
            msg.data = [1.0] * (n + 1)
        elif kind == 'layout':
            msg.layout.dim = [MultiArrayDimension(label='rows', size=n + 3, stride=n + 3)]
        return msg

    def publish_round(self) -> None:
        """Publish one message of every kind, each on the next of its topics."""
        for kind, topics in KINDS.items():
            topic = topics[self.rounds % len(topics)]
            make = {'joint_states': self._state, 'reference': self._reference}.get(
                topic, self._array)
            self.pubs[topic].publish(MALFORMED if kind == 'malformed' else make(kind))
            self.sent[(topic, kind)] += 1
        self.rounds += 1

    def inject(self, rounds: int, *, period_s: float = 0.002) -> None:
        """Publish ``rounds`` rounds, one every ``period_s`` (spinning meanwhile)."""
        done = 0
        next_t = time.monotonic()
        while done < rounds:
            now = time.monotonic()
            if now >= next_t:
                self.publish_round()
                done += 1
                next_t += period_s
            else:
                self.spin(min(next_t - now, 0.002))

    def expected(self, topics) -> dict[tuple[str, str], int]:
        """Return {(topic, reason): count} injected on ``topics`` (relative names)."""
        return {key: n for key, n in self.sent.items() if key[0] in topics and n}

    def close(self) -> None:
        """Destroy the injector's node."""
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()


def rejected_on_exit(log: str, namespace: str = '') -> dict[tuple[str, str], int]:
    """Parse a node's ``rejected on exit: /topic reason N, ...`` line into counts."""
    lines = [ln for ln in log.splitlines() if 'rejected on exit:' in ln]
    assert lines, 'no "rejected on exit" line:\n' + log[-2000:]
    out = {}
    text = lines[-1].split('rejected on exit:', 1)[1].strip()
    if text == 'none':
        return out
    for item in text.split(', '):
        topic, reason, count = item.rsplit(' ', 2)
        out[(topic[len(namespace) + 1:], reason)] = int(count)
    return out
