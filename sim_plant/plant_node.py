"""
The ``plant`` node: the simulated plant of :mod:`sim_plant.models` on ROS topics.

``backend:=mujoco`` steps the MJCF ``model_file`` in MuJoCo instead
(:mod:`sim_plant.mujoco_plant`); ``plant/friction_truth`` is then its ``frictionloss``.

Publishes ``joint_states`` (effort = effort applied over the last step) and
``plant/friction_truth`` (the true kc per joint); subscribes ``effort_commands``
(std_msgs/Float64MultiArray in joint order, as ros2_control's forward_command_controller).

* ``mode:=realtime``: a fixed-rate cycle at ``rate_hz`` integrates the time elapsed since
  the last cycle with the latest command held; stamps are the ROS time of the cycle.  With
  a sensor model on, the plant steps a whole number of periods instead (as a drive samples
  on its own clock), so a finite-difference velocity is never taken over a fraction of one.
* ``mode:=lockstep``: publishes ``/clock`` and advances exactly one step of ``1/rate_hz``
  per received command (sim time, stamps = step time from 0).

The run starts when the ``~/start`` service (std_srvs/Trigger) is called (refused, with
a message saying so, while no ``effort_commands`` publisher is matched), or without it
with ``autostart:=true``: at once (realtime), or once every topic is matched (lockstep).
``max_steps`` (> 0) ends a lockstep run after that many steps.  Realtime watchdog: while
the last command is older than ``command_timeout`` (a dead controller), the plant applies
zero effort, as an actuator drive's command timeout does; realtime commands are read latest
wins (KEEP_LAST 1), so no queue of a dead controller's commands can keep the watchdog fed.
The friction and effort limit parameters can be changed at run time (the state is kept);
``model`` is fixed.
"""

from __future__ import annotations

import time

from adaptive_friction_ros.core.cdr_writer import ClockWriter, JointStateWriter
from adaptive_friction_ros.core.timebase import period_ns
from adaptive_friction_ros.core.topics import (CLOCK, EFFORT_COMMANDS, FRICTION_TRUTH,
                                               JOINT_STATES)
from adaptive_friction_ros.ros.diagnostics import STALE
from adaptive_friction_ros.ros.loop_node import LoopNode
from adaptive_friction_ros.ros.messages import read_array
from adaptive_friction_ros.ros.qos import clock_qos, latest_qos, publisher_qos
from adaptive_friction_ros.ros.runner import run_node
from rclpy.clock import Clock as RosClock, ClockType
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from sim_plant.command_order import CommandOrder
from sim_plant.models import make_plant
from sim_plant.sensor import make_sensor
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger


#: ``~/start``'s answer while no controller publishes effort_commands to the plant.
NOT_MATCHED = 'not started: no effort_commands publisher matched yet'


class PlantNode(LoopNode):
    """Simulated plant: one state per step, command held over the step (zero-order hold)."""

    section = 'plant'

    def __init__(self) -> None:
        self.started = False
        self.finished = False
        self.steps = 0
        self.epoch_ns = 0
        self._last_tick_ns = 0
        super().__init__('plant')
        values = self.parameters.values
        self.joints = list(values['joints'])
        self.n = len(self.joints)
        # effort_commands and friction_truth in the controller's order, /joint_states in ours
        self.order = CommandOrder(self.joints, values['command_joints'])
        self.max_steps = values['max_steps']
        self._u = [0.0] * self.n
        self._zero = [0.0] * self.n
        self._command_ns: int | None = None
        self.timed_out = False
        self.watchdog_trips = 0
        # laid out once; each state packs its stamp and values into it
        self._state_serializer = JointStateWriter(self.joints)
        self._clock_serializer = ClockWriter()
        lockstep = self.mode == 'lockstep'
        pub_qos = publisher_qos(self.mode)
        self.state_writer = self.create_writer(JointState, JOINT_STATES, pub_qos)
        self.truth_writer = self.create_array_writer(FRICTION_TRUTH, pub_qos, self.n)
        self.clock_writer = (self.create_writer(Clock, CLOCK, clock_qos(self.mode))
                             if lockstep else None)
        self.create_reader(Float64MultiArray, EFFORT_COMMANDS, self._on_command,
                           latest_qos(self.mode))
        self.create_service(Trigger, '~/start', self._on_start)
        self.cycle = None
        self._wait_timer = None
        if values['autostart']:
            if lockstep:
                self._wait_timer = self.create_timer(
                    0.05, self._start_when_matched,
                    clock=RosClock(clock_type=ClockType.STEADY_TIME))
            else:
                self.start()
        physics = (values['model'] if values['backend'] == 'native'
                   else f'mujoco {values["model_file"]}')
        self.get_logger().info(
            f'plant {physics} joints={self.joints} mode={self.mode} '
            f'rate={values["rate_hz"]:g} Hz')

    # -- LoopNode ----------------------------------------------------------------------------
    def build(self, values: dict):  # noqa: D102
        return make_plant(values)

    def configure(self, values: dict) -> None:  # noqa: D102
        self.plant = self.build(values)
        self.sensor = make_sensor(values)    # read-only parameters: kept on reconfigure
        self.dt_ns = period_ns(values['rate_hz'])
        self.timeout_ns = int(values['command_timeout'] * 1e9)

    def reconfigure(self, values: dict, changed: set[str]) -> None:  # noqa: D102
        self.timeout_ns = int(values['command_timeout'] * 1e9)
        old = self.plant
        self.plant = self.build(values)      # the same physics with the new parameters
        self.plant.x, self.plant.v = list(old.x), list(old.v)
        self.plant.t_ns, self.plant.u_applied = old.t_ns, list(old.u_applied)

    def status(self):  # noqa: D102
        level, message, _ = super().status()
        if self.timed_out:
            level, message = STALE, 'zero effort: no fresh effort_commands'
        return level, message, {'steps': self.steps, 'mode': self.mode,
                                'started': self.started, 'watchdog_trips': self.watchdog_trips}

    # -- run control -------------------------------------------------------------------------
    def _on_start(self, request, response):
        if self.started:
            response.success, response.message = False, 'already running'
            return response
        if not self.count_publishers(EFFORT_COMMANDS):
            # across machines the graph can be seen before the plant has matched the
            # controller; a start then would run open-loop until discovery catches up
            response.success, response.message = False, NOT_MATCHED
            return response
        self.start()
        response.success, response.message = True, f'started ({self.mode})'
        return response

    def _start_when_matched(self) -> None:
        if (self.state_writer.subscription_count() >= 2
                and self.clock_writer.subscription_count() >= 1
                and self.count_publishers(EFFORT_COMMANDS) >= 1 and not self.started):
            self.start()

    def start(self) -> None:
        """Publish the initial state and, in realtime, start the step cycle."""
        if self._wait_timer is not None:
            self._wait_timer.cancel()
        self.started = True
        now = self.now_ns()
        self.epoch_ns = 0 if self.mode == 'lockstep' else now
        self._last_tick_ns = now
        self._publish()
        if self.mode == 'realtime':
            self.cycle = self.create_cycle(self.dt_ns, self._on_cycle)

    # -- stepping ----------------------------------------------------------------------------
    def _on_command(self, msg: Float64MultiArray) -> None:
        start = time.perf_counter_ns()
        u = self.parse(EFFORT_COMMANDS, read_array, msg, self.n)
        if u is None:
            return
        u = self.order.plant_values(u)
        if self.mode == 'realtime':
            self._u = u
            self._command_ns = time.monotonic_ns()
            return
        if not self.started or self.finished:
            self.diagnostics.stale_inputs += 1    # a command with no step waiting for it
            return
        self._step(u, self.dt_ns)
        if self.max_steps and self.steps >= self.max_steps:
            self.finished = True
            self.get_logger().info(f'lockstep run complete: {self.steps} steps')
            return
        self._publish()
        self.diagnostics.cost(start)

    def _fresh_command(self) -> list[float]:
        """Return the command to hold over this step: the latest, or zero once it is old."""
        old = self.timeout_ns and (self._command_ns is None or
                                   time.monotonic_ns() - self._command_ns > self.timeout_ns)
        if old and not self.timed_out and self._command_ns is not None:
            self.watchdog_trips += 1
            trips = self.log_due('watchdog', self.watchdog_trips)
            if trips:
                self.get_logger().warning(f'no fresh effort_commands: zero effort until they '
                                          f'return ({self.watchdog_trips} trips so far, '
                                          f'{trips} since the last line)')
        self.timed_out = bool(old) and self._command_ns is not None
        return self._zero if old else self._u

    def _on_cycle(self) -> None:
        start = time.perf_counter_ns()
        now = self.now_ns()
        u = self._fresh_command()
        if self.sensor is None:
            self._step(u, now - self._last_tick_ns)
            self._last_tick_ns = now
            self._publish()
        else:
            # A drive samples its encoder on its own clock.  A finite difference over the
            # timer's uneven steps (30 us after a late cycle) would make the velocity quantum
            # resolution / 30 us: the sensed plant steps a whole number of periods (the
            # nearest, none for a cycle come early), one step and one sample per cycle, so a
            # stall is one long step, not a burst of states.
            due = (now - self._last_tick_ns + self.dt_ns // 2) // self.dt_ns
            if due:
                self._step(u, due * self.dt_ns)
                self._last_tick_ns += due * self.dt_ns
                self._publish()
        self.diagnostics.cost(start)

    def _step(self, u: list[float], dt_ns: int) -> None:
        self.begin_cycle()
        self.diagnostics.tick()
        self.plant.step(u, dt_ns)
        self.steps += 1
        if self.plant.saturated:
            self.diagnostics.saturated += 1

    def _publish(self) -> None:
        plant = self.plant
        stamp_ns = self.epoch_ns + plant.t_ns
        if self.sensor is None:
            sample = plant.x, plant.v, plant.u_applied
        else:   # one sample per state, as SensedPlant takes it offline
            sample = self.sensor.measure(plant.t_ns, plant.x, plant.v, plant.u_applied)
        # first: the estimator -> controller chain is longest
        self.state_writer.publish(self._state_serializer.pack(stamp_ns, *sample))
        if self.clock_writer is not None:
            self.clock_writer.publish(self._clock_serializer.pack(stamp_ns))
        self.truth_writer.publish_values(self.order.graph_values(plant.true_kc()))


def main(args: list[str] | None = None) -> int:
    """Run the plant node until Ctrl-C (or the end of a lockstep run)."""
    return run_node(PlantNode, args, doc=__doc__)


if __name__ == '__main__':
    raise SystemExit(main())
