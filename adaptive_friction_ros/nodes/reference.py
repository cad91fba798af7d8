"""
The ``reference`` node: per-joint square / sine / constant references on ``/reference``.

Publishes trajectory_msgs/JointTrajectory with ``joint_names`` and one point (positions,
velocities, accelerations); ``header.stamp`` is the time the sample belongs to.

* ``mode:=realtime``: a timer at ``rate_hz``; reference time 0 is the stamp of the first
  ``/joint_states`` message (the start of the plant), samples are stamped with ROS time.
* ``mode:=lockstep``: one sample per ``/clock`` tick, at and stamped with that sim time.
"""

from __future__ import annotations

from adaptive_friction_ros.core.references import make_reference
from adaptive_friction_ros.core.timebase import period_ns, seconds
from adaptive_friction_ros.nodes import common
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint


class ReferenceNode(Node):
    """Reference generator: the core :class:`Reference` sampled once per step."""

    def __init__(self) -> None:
        super().__init__('reference')
        self.mode = common.declare_mode(self)
        values = common.declare_section(self, 'reference', on_change=self._on_params)
        self.reference = make_reference(values)
        self.joints = list(values['joints'])
        self.pub = self.create_publisher(JointTrajectory, 'reference',
                                         common.publisher_qos(self.mode))
        self._msg = JointTrajectory(joint_names=self.joints, points=[JointTrajectoryPoint()])
        self.epoch_ns: int | None = None
        self._last_ns: int | None = None
        self.diag = common.DiagnosticsReporter(
            self, nominal_rate_hz=values['rate_hz'] if self.mode == 'realtime' else None)
        if self.mode == 'lockstep':
            self.create_subscription(Clock, '/clock', self._on_clock, common.clock_qos())
            self._state_sub = None
        else:
            self._state_sub = self.create_subscription(
                JointState, 'joint_states', self._on_first_state, common.latest_qos())
            self.timer = common.create_fixed_rate(self, period_ns(values['rate_hz']),
                                                  self._on_timer)

    def _on_params(self, values: dict) -> None:
        self.reference = make_reference(values)

    def _on_first_state(self, msg: JointState) -> None:
        if self.epoch_ns is None:
            self.epoch_ns = common.stamp_to_ns(msg.header.stamp)
            self.get_logger().info('first joint state: reference time starts')

    def _on_timer(self) -> None:
        if self.epoch_ns is None:
            return
        if self._state_sub is not None:  # only its first message was needed
            self.destroy_subscription(self._state_sub)
            self._state_sub = None
        self.diag.tick()
        now = self.get_clock().now().nanoseconds
        self._publish(now, seconds(now - self.epoch_ns))

    def _on_clock(self, msg: Clock) -> None:
        t_ns = common.stamp_to_ns(msg.clock)
        if self._last_ns is not None and t_ns <= self._last_ns:
            self.diag.rejected_messages += 1
            return
        self._last_ns = t_ns
        self.diag.tick()
        self._publish(t_ns, seconds(t_ns))

    def _publish(self, stamp_ns: int, t: float) -> None:
        pos, vel, acc = self.reference.sample(t)
        msg = self._msg
        msg.header.stamp = common.ns_to_stamp(stamp_ns)
        point = msg.points[0]
        point.positions, point.velocities, point.accelerations = pos, vel, acc
        self.pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Run the reference node until Ctrl-C."""
    return common.run_node(ReferenceNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
