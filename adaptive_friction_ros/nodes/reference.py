"""
The ``reference`` node: per-joint square / sine / constant references on ``/reference``.

Publishes trajectory_msgs/JointTrajectory with ``joint_names`` and one point (positions,
velocities, accelerations); ``header.stamp`` is the time the sample belongs to.

* ``mode:=realtime``: a fixed-rate cycle at ``rate_hz``, samples stamped with ROS time.
  The reference holds its t = 0 sample until the loop is closed: reference time 0 is the
  stamp of the first ``/joint_states`` that reports an applied effort (the first command
  has reached the plant), or of the state ``START_TIMEOUT_NS`` after the first one when
  no effort is reported.  Otherwise a reference that runs while the graph is still
  starting up (tens of ms) opens a large error that the periodic laws memorise.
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

#: Start the reference this long after the first state even if no effort is reported, ns.
START_TIMEOUT_NS = 500_000_000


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
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self.diag = common.DiagnosticsReporter(
            self, nominal_rate_hz=values['rate_hz'] if self.mode == 'realtime' else None)
        if self.mode == 'lockstep':
            self.create_subscription(Clock, '/clock', self._on_clock, common.clock_qos())
            self._state_sub = None
        else:
            self._state_sub = self.create_subscription(
                JointState, 'joint_states', self._on_start_state, common.latest_qos())
            self.timer = common.create_fixed_rate(self, period_ns(values['rate_hz']),
                                                  self._on_timer)

    def _on_params(self, values: dict) -> None:
        self.reference = make_reference(values)

    def _on_start_state(self, msg: JointState) -> None:
        if self.epoch_ns is not None:
            return
        stamp = common.stamp_to_ns(msg.header.stamp)
        if self._first_ns is None:
            self._first_ns = stamp
        if any(e != 0.0 for e in msg.effort):
            why = 'loop closed (first applied effort)'
        elif stamp - self._first_ns >= START_TIMEOUT_NS:
            why = f'no effort reported {START_TIMEOUT_NS / 1e9:g} s after the first state'
        else:
            return
        self.epoch_ns = stamp
        self.get_logger().info(f'{why}: reference time starts')

    def _on_timer(self) -> None:
        if self._first_ns is None:
            return
        now = self.get_clock().now().nanoseconds
        self.diag.tick()
        if self.epoch_ns is None:   # hold t = 0 until the loop is closed
            self._publish(now, 0.0)
            return
        if self._state_sub is not None:  # no longer needed
            self.destroy_subscription(self._state_sub)
            self._state_sub = None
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
