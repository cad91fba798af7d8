"""
The ``controller`` node: every control law of the core, publishing ``/effort_commands``.

Subscribes ``/joint_states``, ``/reference`` and ``/friction_estimate`` (KEEP_LAST 1:
latest wins); publishes std_msgs/Float64MultiArray efforts in ``joints`` order (the
forward_command_controller convention, so it can be remapped onto real hardware).

* ``mode:=realtime``: a fixed-rate timer at ``rate_hz`` uses the latest inputs; a cycle
  without a new state counts as a stale input.  Latency = command publish time minus the
  stamp of the state it was built from (the plant stamps states when it samples them).
* ``mode:=lockstep``: exactly one command per step, once the node holds that step's state,
  the reference sample of the same stamp and the estimate computed from that state.

``controller/enable_compensation`` (std_srvs/SetBool) switches the khat feed-forward.
"""

from __future__ import annotations

import array

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.timebase import period_ns
from adaptive_friction_ros.nodes import common
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

_LATENCY_WINDOW = 16384


class ControllerNode(Node):
    """Runs ``Controller.compute`` once per control period (realtime) or step (lockstep)."""

    def __init__(self) -> None:
        super().__init__('controller')
        self.mode = common.declare_mode(self)
        values = common.declare_section(self, 'controller', on_change=self._on_params)
        self.controller = make_controller(values)
        self.law = values['law']
        self._values = values
        self.n = self.controller.n
        self.matcher = common.JointMatcher(values['joints'])
        self._retune: dict | None = None
        self._state = None          # (stamp_ns, x, v)
        self._ref = None            # (stamp_ns, (pos, vel, acc))
        self._khat: list[float] | None = None
        self._n_states = 0
        self._n_estimates = 0
        self._used_state: int | None = None
        self._last_cmd_stamp: int | None = None
        self._latency = array.array('d', bytes(8 * _LATENCY_WINDOW))
        self._n_latency = 0
        self.commands = 0
        self._out = Float64MultiArray()
        qos = common.latest_qos(self.mode)
        self.pub = self.create_publisher(Float64MultiArray, 'effort_commands',
                                         common.publisher_qos(self.mode))
        self.create_subscription(JointState, 'joint_states', self._on_state, qos)
        self.create_subscription(JointTrajectory, 'reference', self._on_reference, qos)
        self.create_subscription(Float64MultiArray, 'friction_estimate', self._on_estimate, qos)
        self.create_service(SetBool, '~/enable_compensation', self._on_enable)
        realtime = self.mode == 'realtime'
        self.diag = common.DiagnosticsReporter(
            self, nominal_rate_hz=values['rate_hz'] if realtime else None, extra=self._extra)
        if realtime:
            self.timer = common.create_fixed_rate(self, period_ns(values['rate_hz']),
                                                  self._on_timer)
        self.get_logger().info(f'controller {self.controller.label} joints={values["joints"]}')

    # -- parameters and services --------------------------------------------------------
    def _on_params(self, values: dict) -> None:
        self._retune = values

    def _apply_retune(self) -> None:
        values, self._retune = self._retune, None
        compensate_changed = values['compensate'] != self._values['compensate']
        self._values = values
        if values['law'] != self.law:
            compensate = self.controller.compensate
            self.controller = make_controller(values)
            self.controller.compensate = compensate
            self.law = values['law']
        else:
            self.controller.retune(values)
        if compensate_changed:  # else keep what enable_compensation set
            self.controller.compensate = values['compensate']

    def _on_enable(self, request, response):
        self.controller.compensate = bool(request.data)
        response.success = True
        response.message = 'compensation ' + ('enabled' if request.data else 'disabled')
        self.get_logger().info(response.message)
        return response

    # -- inputs ------------------------------------------------------------------------------
    def _on_state(self, msg: JointState) -> None:
        state = self.matcher.joint_state(msg)
        if state is None:
            self.diag.rejected_messages += 1
            return
        self._state = (common.stamp_to_ns(msg.header.stamp), state[0], state[1])
        self._n_states += 1
        if self.mode == 'lockstep':
            self._lockstep()

    def _on_reference(self, msg: JointTrajectory) -> None:
        sample = self.matcher.trajectory_point(msg)
        if sample is None:
            self.diag.rejected_messages += 1
            return
        self._ref = (common.stamp_to_ns(msg.header.stamp), sample)
        if self.mode == 'lockstep':
            self._lockstep()

    def _on_estimate(self, msg: Float64MultiArray) -> None:
        khat = common.array_values(msg, self.n)
        if khat is None:
            self.diag.rejected_messages += 1
            return
        self._khat = khat
        self._n_estimates += 1
        if self.mode == 'lockstep':
            self._lockstep()

    # -- control -----------------------------------------------------------------------------
    def _lockstep(self) -> None:
        state, ref = self._state, self._ref
        if (state is None or ref is None or self._khat is None
                or ref[0] != state[0] or self._n_estimates != self._n_states
                or self._last_cmd_stamp == state[0]):
            return
        self._last_cmd_stamp = state[0]
        self._command(state, ref[1])

    def _on_timer(self) -> None:
        self.diag.tick()
        state, ref = self._state, self._ref
        if state is None or ref is None or self._khat is None:
            return
        if self._used_state == self._n_states:
            self.diag.stale_inputs += 1
        self._used_state = self._n_states
        self._command(state, ref[1])
        latency = self.get_clock().now().nanoseconds - state[0]
        self._latency[self._n_latency % _LATENCY_WINDOW] = latency / 1e3
        self._n_latency += 1

    def _command(self, state, ref) -> None:
        if self._retune is not None:
            self._apply_retune()
        if self.mode == 'lockstep':
            self.diag.tick()
        u = self.controller.compute(x=state[1], v=state[2], ref=ref, khat=self._khat)
        if self.controller.saturated:
            self.diag.saturated += 1
        self.pub.publish(common.array_msg(u, self._out))
        self.commands += 1

    def _extra(self) -> dict:
        n = min(self._n_latency, _LATENCY_WINDOW)
        lat = list(self._latency[:n])
        return {'commands': self.commands, 'compensation': self.controller.compensate,
                'latency_p50_us': common.percentile(lat, 50.0),
                'latency_p99_us': common.percentile(lat, 99.0), 'latency_samples': n}


def main(args: list[str] | None = None) -> int:
    """Run the controller node until Ctrl-C."""
    return common.run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
