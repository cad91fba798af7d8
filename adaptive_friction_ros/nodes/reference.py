"""
The ``reference`` node: per-joint square / sine / constant references on ``reference``.

Publishes trajectory_msgs/JointTrajectory with ``joint_names`` and one point (positions,
velocities, accelerations); ``header.stamp`` is the time the sample belongs to.

* ``mode:=realtime``: a fixed-rate cycle at ``rate_hz``, samples stamped with ROS time.
  The reference holds its t = 0 sample until the loop is closed
  (:mod:`adaptive_friction_ros.ros.loop_start`: the first ``joint_states`` that reports an
  applied effort); reference time 0 is that state's stamp.  Otherwise a reference that runs
  while the graph is still starting up (tens of ms) opens a large error that the periodic
  laws memorise.
* ``mode:=lockstep``: one sample per ``/clock`` tick, at and stamped with that sim time.
"""

from __future__ import annotations

import time

from adaptive_friction_ros.core.cdr_writer import JointTrajectoryWriter
from adaptive_friction_ros.core.references import make_reference
from adaptive_friction_ros.core.timebase import period_ns, seconds
from adaptive_friction_ros.core.topics import CLOCK, JOINT_STATES, REFERENCE
from adaptive_friction_ros.ros.loop_node import LoopNode
from adaptive_friction_ros.ros.loop_start import LoopStart
from adaptive_friction_ros.ros.messages import JointOrder, stamp_to_ns
from adaptive_friction_ros.ros.qos import clock_qos, publisher_qos, stream_qos
from adaptive_friction_ros.ros.runner import run_node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory


class ReferenceNode(LoopNode):
    """Reference generator: the core :class:`Reference` sampled once per step."""

    section = 'reference'

    def __init__(self) -> None:
        self.start = LoopStart()
        super().__init__('reference')
        values = self.parameters.values
        self.writer = self.create_writer(JointTrajectory, REFERENCE, publisher_qos(self.mode))
        # laid out once; each sample packs its stamp and values into it
        self._serializer = JointTrajectoryWriter(values['joints'])
        self.joints = JointOrder(values['joints'])
        if self.mode == 'lockstep':
            # every tick, reliably; through the process's clock feed, which then needs no
            # reader of its own (one /clock delivery a step fewer in the container)
            source = self._time_source
            source.feed.serve(self, clock_qos(), self._on_clock, on_error=source.on_error)
            self._state_sub = None
        else:
            self._state_sub = self.create_reader(JointState, JOINT_STATES,
                                                 self._on_start_state, stream_qos())
            self.create_cycle(period_ns(values['rate_hz']), self._on_timer)

    def build(self, values: dict):  # noqa: D102
        return make_reference(values)

    def configure(self, values: dict) -> None:  # noqa: D102
        self.reference = self.build(values)

    def _on_start_state(self, msg: JointState) -> None:
        if self.start.closed:
            return
        state = self.parse(JOINT_STATES, self.joints.joint_state, msg)
        stamp = stamp_to_ns(msg.header.stamp)
        if state is None or not self.newer(JOINT_STATES, stamp):
            return
        why = self.start.see(stamp, state[2])
        if why:
            self.get_logger().info(f'{why}: reference time starts')

    def _on_timer(self) -> None:
        if self.start.first_ns is None:
            return
        now = self.now_ns()
        self.diagnostics.tick()
        if not self.start.closed:   # hold t = 0 until the loop is closed
            self._publish(now, 0.0)
            return
        if self._state_sub is not None:  # no longer needed
            self.destroy_subscription(self._state_sub)
            self._state_sub = None
        self._publish(now, seconds(now - self.start.closed_ns))

    def _on_clock(self, t_ns: int) -> None:
        if not self.newer(CLOCK, t_ns):
            return
        self.diagnostics.tick()
        self._publish(t_ns, seconds(t_ns))

    def _publish(self, stamp_ns: int, t: float) -> None:
        start = time.perf_counter_ns()
        self.begin_cycle()
        pos, vel, acc = self.reference.sample(t)
        self.writer.publish(self._serializer.pack(stamp_ns, pos, vel, acc))
        self.diagnostics.cost(start)


def main(args: list[str] | None = None) -> int:
    """Run the reference node until Ctrl-C."""
    return run_node(ReferenceNode, args, doc=__doc__)


if __name__ == '__main__':
    raise SystemExit(main())
