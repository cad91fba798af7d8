"""
The ``controller`` node: every control law of the core, publishing effort commands.

Subscribes ``joint_states``, ``reference`` and ``friction_estimate`` (realtime: KEEP_LAST 1, the
latest wins); publishes ``effort_commands`` (std_msgs/Float64MultiArray efforts in ``joints``
order: the convention of ros2_control's forward_command_controller, so it can be remapped
onto real hardware).  Every command is finite and within ``effort_limit``.

* ``mode:=realtime``: one command per joint state, from the latest inputs (the reference
  sample carried to the state's stamp by its derivatives).  ``trigger:=state`` (default)
  computes it as soon as the estimate built from that state arrives, so the plant's period
  is the loop's clock and the command waits for nothing (a state whose estimate never came
  is commanded with the last estimate when the next state arrives); each plant period
  without a state counts as a stale input (a missed cycle), and the input watchdog runs
  every 10 ms.  ``trigger:=timer`` computes on the controller's own ``rate_hz`` cycle with
  the newest inputs (up to a period of phase delay); a cycle without a new state counts
  as a stale input.
  Latency = command publish time minus the stamp of the state it was built from (the
  plant stamps states when it samples them).
  Watchdog: once the loop has run, while the joint state, the estimate or the reference is
  older than ``state_timeout``, the command is exactly zero effort and /diagnostics reports
  STALE; control resumes when fresh inputs return (before its first inputs the controller
  publishes nothing).
* ``mode:=lockstep``: exactly one command per step, once the node holds that step's state,
  the reference sample of the same stamp and the estimate computed from that state.

Service ``~/enable_compensation`` (std_srvs/SetBool) switches the khat feed-forward; it is
blended in or out over ``compensation_ramp`` seconds, so the switch is no effort step.
``law``, gains, ``model`` and ``sign_mode`` can be changed at run time; the change takes
effect at the next command.
"""

from __future__ import annotations

import time

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.references import sample_at
from adaptive_friction_ros.core.timebase import period_ns, seconds
from adaptive_friction_ros.core.topics import (EFFORT_COMMANDS, FRICTION_ESTIMATE,
                                               JOINT_STATES, REFERENCE)
from adaptive_friction_ros.ros.diagnostics import STALE
from adaptive_friction_ros.ros.histogram import WindowedHistogram
from adaptive_friction_ros.ros.loop_node import LoopNode
from adaptive_friction_ros.ros.messages import JointOrder, read_array, stamp_to_ns
from adaptive_friction_ros.ros.qos import latest_qos, publisher_qos
from adaptive_friction_ros.ros.runner import run_node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

_LATENCY_WINDOW = 16384
#: trigger state: period of the input watchdog (the commands follow the states), ns.
_WATCHDOG_PERIOD_NS = 10_000_000
#: trigger state: at most this many states wait for their command (a longer backlog is old).
_MAX_OWED = 3


class ControllerNode(LoopNode):
    """Runs ``Controller.compute`` once per control period (realtime) or step (lockstep)."""

    section = 'controller'

    def __init__(self) -> None:
        self._state = None          # (stamp_ns, x, v)
        self._ref = None            # (stamp_ns, (pos, vel, acc))
        self._khat: list[float] | None = None
        self._n_states = 0
        self._n_estimates = 0
        self._used_state: int | None = None
        self._last_cmd_stamp: int | None = None
        self._latency = WindowedHistogram(window=_LATENCY_WINDOW, bin_width=1.0,
                                          limit=100000.0)
        self.commands = 0
        self.compensate: bool | None = None
        self._weight = 1.0          # share of the feed-forward applied (ramps on a switch)
        self._arrived = {JOINT_STATES: None, REFERENCE: None, FRICTION_ESTIMATE: None}
        self.stale: list[str] = []
        self.watchdog_trips = 0
        self._running = False       # all inputs have been fresh once
        self._owed = 0              # trigger state: states not yet commanded
        self._owed_since = 0        # arrival of the oldest of them, ns
        super().__init__('controller')
        values = self.parameters.values
        self.joints = JointOrder(values['joints'])
        # realtime acts on the newest input (latest wins, KEEP_LAST 1), lockstep on each
        qos = latest_qos(self.mode)
        self.writer = self.create_array_writer(EFFORT_COMMANDS, publisher_qos(self.mode),
                                               len(values['joints']), closes_cycle=True)
        self._zero = [0.0] * len(values['joints'])
        self.create_reader(JointState, JOINT_STATES, self._on_state, qos)
        self.create_reader(JointTrajectory, REFERENCE, self._on_reference, qos)
        self.create_reader(Float64MultiArray, FRICTION_ESTIMATE, self._on_estimate, qos)
        self.create_service(SetBool, '~/enable_compensation', self._on_enable)
        self.on_state_trigger = self.mode == 'realtime' and values['trigger'] == 'state'
        if self.mode == 'realtime':
            self.period_ns = period_ns(values['rate_hz'])
            # trigger state: the cycle is only the watchdog, which needs no kHz wake-ups
            cycle_ns = max(self.period_ns, _WATCHDOG_PERIOD_NS) if self.on_state_trigger \
                else self.period_ns
            self.timer = self.create_cycle(cycle_ns, self._on_timer)
        self.get_logger().info(f'controller {self.controller.label} joints={values["joints"]} '
                               f'mode={self.mode}')

    # -- LoopNode ----------------------------------------------------------------------------
    def build(self, values: dict):  # noqa: D102
        return make_controller(values)

    def configure(self, values: dict) -> None:  # noqa: D102
        self.controller = self.build(values)
        self.compensate = bool(values['compensate'])
        self._weight = 1.0 if self.compensate else 0.0
        self._setup(values)

    def _setup(self, values: dict) -> None:
        # the feed-forward is applied as khat scaled by the ramp weight, so the core law
        # always compensates (weight 1 gives exactly the core's command)
        self.controller.compensate = True
        self.timeout_ns = int(values['state_timeout'] * 1e9)
        period = 1.0 / values['rate_hz']
        ramp = values['compensation_ramp']
        self._ramp_step = 1.0 if ramp <= period else period / ramp

    def reconfigure(self, values: dict, changed: set[str]) -> None:  # noqa: D102
        if 'law' in changed and values['law'] != self.controller.law:
            self.controller = self.build(values)
        else:
            self.controller.retune(values)
        if 'compensate' in changed:      # else keep what enable_compensation set
            self.compensate = bool(values['compensate'])
        self._setup(values)

    def status(self):  # noqa: D102
        level, message, _ = super().status()
        if self.stale:
            level, message = STALE, 'zero effort: no fresh ' + ', '.join(self.stale)
        n = len(self._latency)
        extra = {'commands': self.commands, 'compensation': self.compensate,
                 'compensation_weight': self._weight, 'law': self.controller.law,
                 'latency_samples': n, 'watchdog_trips': self.watchdog_trips}
        if n:
            p50, p99 = self._latency.percentiles(50.0, 99.0)
            extra['latency_p50_us'], extra['latency_p99_us'] = p50, p99
        return level, message, extra

    # -- services and inputs -------------------------------------------------------------------
    def _on_enable(self, request, response):
        self.compensate = bool(request.data)
        response.success = True
        response.message = 'compensation ' + ('enabled' if request.data else 'disabled')
        self.get_logger().info(response.message)
        return response

    def _on_state(self, msg: JointState) -> None:
        state = self.parse(JOINT_STATES, self.joints.joint_state, msg)
        if state is None:
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if not self.newer(JOINT_STATES, stamp):
            return
        last = self._state
        self._state = (stamp, state[0], state[1])
        self._arrived[JOINT_STATES] = now = time.monotonic_ns()
        self._n_states += 1
        if self.mode == 'lockstep':
            self._lockstep()
        elif self.on_state_trigger:
            if last is not None and stamp - last[0] > 3 * self.period_ns // 2:
                # plant periods without a state: missed cycles
                self.diagnostics.stale_inputs += round((stamp - last[0]) / self.period_ns) - 1
            # every state owes one command; a command pays the oldest debt (a burst of
            # states after a late cycle is commanded state by state as estimates come)
            self._owed = min(self._owed + 1, _MAX_OWED)
            if self._owed == 1:
                self._owed_since = now
            elif now - self._owed_since >= self.period_ns // 2:
                # an older state waited half a period for its estimate: it is lost, so
                # command with the last estimate now rather than wait for another
                self._pay_command(now)

    def _on_reference(self, msg: JointTrajectory) -> None:
        sample = self.parse(REFERENCE, self.joints.trajectory_point, msg)
        if sample is None:
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if not self.newer(REFERENCE, stamp):
            return
        self._ref = (stamp, sample)
        self._arrived[REFERENCE] = time.monotonic_ns()
        if self.mode == 'lockstep':
            self._lockstep()

    def _on_estimate(self, msg: Float64MultiArray) -> None:
        khat = self.parse(FRICTION_ESTIMATE, read_array, msg, len(self.joints.joints))
        if khat is None:
            return
        self._khat = khat
        self._arrived[FRICTION_ESTIMATE] = time.monotonic_ns()
        self._n_estimates += 1
        if self.mode == 'lockstep':
            self._lockstep()
        elif self.on_state_trigger and self._owed:
            self._pay_command(time.monotonic_ns())

    # -- control -------------------------------------------------------------------------------
    def _lockstep(self) -> None:
        state, ref = self._state, self._ref
        if (state is None or ref is None or self._khat is None
                or ref[0] != state[0] or self._n_estimates != self._n_states
                or self._last_cmd_stamp == state[0]):
            return
        self._last_cmd_stamp = state[0]
        self.diagnostics.tick()
        self._command(state, ref[1])

    def _watchdog(self) -> bool:
        """Return whether every input is fresh; else record which are stale."""
        now = time.monotonic_ns()
        stale = [topic for topic, t in self._arrived.items()
                 if t is None or (self.timeout_ns and now - t > self.timeout_ns)]
        if stale and not self.stale and self._running:
            self.watchdog_trips += 1
            trips = self.log_due('watchdog', self.watchdog_trips)
            if trips:
                self.get_logger().warning(f'no fresh {", ".join(stale)}: zero effort until '
                                          f'fresh inputs return ({self.watchdog_trips} trips '
                                          f'so far, {trips} since the last line)')
        self.stale = stale
        if not stale:
            self._running = True
        return not stale

    def _on_timer(self) -> None:
        """Run the cycle: the command (trigger timer), else the watchdog of the inputs."""
        if not self.on_state_trigger:
            self._realtime_command()
            return
        if not self._watchdog() and self._running and self.writer.publish_values(self._zero):
            self.commands += 1

    def _pay_command(self, now: int) -> None:
        self._owed -= 1
        self._owed_since = now
        self._realtime_command()

    def _realtime_command(self) -> None:
        self.diagnostics.tick()
        state, ref = self._state, self._ref
        if not self._watchdog():
            # zero effort once the loop has run; before its first inputs nothing to command
            if self._running and self.writer.publish_values(self._zero):
                self.commands += 1
            return
        if self._used_state == self._n_states:
            self.diagnostics.stale_inputs += 1
        self._used_state = self._n_states
        # the newest reference, carried to the state's stamp (the estimator does the same)
        self._command(state, sample_at(ref[1], seconds(state[0] - ref[0])))
        self._latency.add((self.now_ns() - state[0]) / 1e3)

    def _command(self, state, ref) -> None:
        start = time.perf_counter_ns()
        self.begin_cycle()
        target = 1.0 if self.compensate else 0.0
        if self._weight != target:
            step = self._ramp_step
            self._weight = min(target, self._weight + step) if target > self._weight \
                else max(target, self._weight - step)
        khat = self._khat if self._weight == 1.0 else [self._weight * k for k in self._khat]
        u = self.controller.compute(x=state[1], v=state[2], ref=ref, khat=khat)
        if self.controller.saturated:
            self.diagnostics.saturated += 1
        if self.writer.publish_values(u):
            self.commands += 1
        self.diagnostics.cost(start)


def main(args: list[str] | None = None) -> int:
    """Run the controller node until Ctrl-C."""
    return run_node(ControllerNode, args, doc=__doc__)


if __name__ == '__main__':
    raise SystemExit(main())
