"""
The ``plant`` node: the simulated plant of :mod:`sim_plant.models` on ROS topics.

Publishes ``/joint_states`` (effort = effort applied over the last step) and
``/plant/friction_truth``; subscribes ``/effort_commands`` (std_msgs/Float64MultiArray in
joint order, as ros2_control's forward_command_controller).

* ``mode:=realtime``: a wall timer at ``rate_hz`` integrates the time elapsed since the
  last tick with the latest command held; stamps are the ROS time of the tick.
* ``mode:=lockstep``: publishes ``/clock`` and advances exactly one step of ``1/rate_hz``
  per received command (sim time, stamps = step time from 0).

The run starts when ``plant/start`` (std_srvs/Trigger) is called, or at once with
``autostart:=true`` (realtime) / once every topic is matched (lockstep).  ``max_steps``
(> 0) ends a lockstep run after that many steps.
"""

from __future__ import annotations

from adaptive_friction_ros.core.timebase import period_ns
from adaptive_friction_ros.nodes import common
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from sim_plant.models import make_plant
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger


class PlantNode(Node):
    """Simulated plant: one state per step, command held over the step (zero-order hold)."""

    def __init__(self) -> None:
        super().__init__('plant')
        self.mode = common.declare_mode(self)
        self.params = common.declare_section(self, 'plant', on_change=self._on_params)
        self.max_steps = self.declare_parameter('max_steps', 0, ParameterDescriptor(
            description='lockstep: stop after this many steps (0 = run until stopped). '
                        'Range: [0, 2^62].', read_only=True,
            integer_range=[IntegerRange(from_value=0, to_value=2**62, step=1)])).value
        self.autostart = self.declare_parameter('autostart', True, ParameterDescriptor(
            description='Start without plant/start: at once (realtime) or when /joint_states,'
                        ' /effort_commands and /clock are matched (lockstep).',
            read_only=True)).value
        self.plant = make_plant(self.params)
        self.n = self.plant.n
        self.joints = list(self.params['joints'])
        self.dt_ns = period_ns(self.params['rate_hz'])
        self._retune: dict | None = None
        self.started = False
        self.finished = False
        self.steps = 0
        self.epoch_ns = 0
        self._last_tick_ns = 0
        self._u = [0.0] * self.n
        self._state = JointState(name=self.joints)
        self._truth = Float64MultiArray()
        lockstep = self.mode == 'lockstep'
        pub_qos = common.publisher_qos(self.mode)
        self.state_pub = self.create_publisher(JointState, 'joint_states', pub_qos)
        self.truth_pub = self.create_publisher(Float64MultiArray, 'plant/friction_truth', pub_qos)
        self.clock_pub = (self.create_publisher(Clock, '/clock', common.clock_qos(self.mode))
                          if lockstep else None)
        sub_qos = common.stream_qos(self.mode) if lockstep else common.latest_qos(self.mode)
        self.create_subscription(Float64MultiArray, 'effort_commands', self._on_command, sub_qos)
        self.create_service(Trigger, '~/start', self._on_start)
        self.diag = common.DiagnosticsReporter(
            self, nominal_rate_hz=None if lockstep else self.params['rate_hz'],
            extra=lambda: {'steps': self.steps, 'mode': self.mode})
        self.timer = None
        self._wait_timer = None
        if self.autostart:
            if lockstep:
                self._wait_timer = self.create_timer(
                    0.05, self._start_when_matched,
                    clock=RosClock(clock_type=ClockType.STEADY_TIME))
            else:
                self.start()
        self.get_logger().info(
            f'plant {self.params["model"]} joints={self.joints} mode={self.mode} '
            f'rate={self.params["rate_hz"]:g} Hz')

    # -- run control -------------------------------------------------------------------------
    def _on_start(self, request, response):
        if self.started:
            response.success, response.message = False, 'already running'
            return response
        self.start()
        response.success, response.message = True, f'started ({self.mode})'
        return response

    def _start_when_matched(self) -> None:
        if (self.state_pub.get_subscription_count() >= 2
                and self.clock_pub.get_subscription_count() >= 1
                and self.count_publishers('effort_commands') >= 1 and not self.started):
            self.start()

    def start(self) -> None:
        """Publish the initial state and, in realtime, start the step timer."""
        if self._wait_timer is not None:
            self._wait_timer.cancel()
        self.started = True
        now = self.get_clock().now().nanoseconds
        self.epoch_ns = 0 if self.mode == 'lockstep' else now
        self._last_tick_ns = now
        self._publish()
        if self.mode == 'realtime':
            self.timer = common.create_fixed_rate(self, self.dt_ns, self._on_timer)

    # -- stepping ----------------------------------------------------------------------------
    def _on_params(self, values: dict) -> None:
        self._retune = values

    def _apply_retune(self) -> None:
        old, self._retune = self.plant, None
        self.plant = make_plant(self.section_params.values)
        self.plant.x, self.plant.v = list(old.x), list(old.v)
        self.plant.t_ns, self.plant.u_applied = old.t_ns, list(old.u_applied)
        self.dt_ns = period_ns(self.section_params.values['rate_hz'])

    def _on_command(self, msg: Float64MultiArray) -> None:
        u = common.array_values(msg, self.n)
        if u is None:
            self.diag.rejected_messages += 1
            return
        if self.mode == 'realtime':
            self._u = u
            return
        if not self.started or self.finished:
            self.diag.rejected_messages += 1
            return
        self._step(u, self.dt_ns)
        if self.max_steps and self.steps >= self.max_steps:
            self.finished = True
            self.get_logger().info(f'lockstep run complete: {self.steps} steps')
            return
        self._publish()

    def _on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds
        self._step(self._u, now - self._last_tick_ns)
        self._last_tick_ns = now
        self._publish()

    def _step(self, u: list[float], dt_ns: int) -> None:
        if self._retune is not None:
            self._apply_retune()
        self.diag.tick()
        self.plant.step(u, dt_ns)
        self.steps += 1
        if self.plant.saturated:
            self.diag.saturated += 1

    def _publish(self) -> None:
        plant = self.plant
        stamp = common.ns_to_stamp(self.epoch_ns + plant.t_ns)
        msg = self._state
        msg.header.stamp = stamp
        msg.position, msg.velocity, msg.effort = plant.x, plant.v, plant.u_applied
        self.state_pub.publish(msg)  # first: the estimator -> controller chain is the longest
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        self.truth_pub.publish(common.array_msg(plant.true_kc(), self._truth))


def main(args: list[str] | None = None) -> int:
    """Run the plant node until Ctrl-C (or the end of a lockstep run)."""
    return common.run_node(PlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
