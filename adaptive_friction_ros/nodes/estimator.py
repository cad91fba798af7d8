"""
The ``estimator`` node: every friction estimator of the core on ``/friction_estimate``.

Subscribes ``/joint_states`` (every state is processed, with the stamped dt between
states) and, for the laws that need it (periodic, state_periodic, gradient), ``/reference``.
Publishes khat per joint (std_msgs/Float64MultiArray, ``joints`` order) once per processed
state.  ``estimator/reset`` (std_srvs/Trigger) returns to the initial estimate.

In lockstep a state is processed only with the reference sample of the same stamp; in
realtime the latest reference is used.  The estimator time is ``stamp - first stamp``.
"""

from __future__ import annotations

from collections import deque

from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.nodes import common
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory


class EstimatorNode(Node):
    """Runs ``Estimator.update`` once per received joint state."""

    def __init__(self) -> None:
        super().__init__('estimator')
        self.mode = common.declare_mode(self)
        values = common.declare_section(self, 'estimator', on_change=self._on_params)
        self.estimator = make_estimator(values)
        self.law = values['law']
        self.n = self.estimator.n
        self.matcher = common.JointMatcher(values['joints'])
        self._retune: dict | None = None
        self._states: deque = deque()
        self._refs: dict[int, tuple] = {}
        self._latest_ref: tuple | None = None
        self._epoch_ns: int | None = None
        self._last_ns: int | None = None
        self.processed = 0
        self._out = Float64MultiArray()
        self.pub = self.create_publisher(Float64MultiArray, 'friction_estimate',
                                         common.publisher_qos(self.mode))
        self.create_subscription(JointState, 'joint_states', self._on_state,
                                 common.stream_qos(self.mode))
        self._ref_sub = None
        self._ensure_reference_sub()
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.diag = common.DiagnosticsReporter(self, nominal_rate_hz=None, extra=lambda: {
            'processed': self.processed,
            'khat': ' '.join(f'{k:.6g}' for k in self.estimator.khat)})
        self.get_logger().info(f'estimator {self.estimator.label} joints={values["joints"]}')

    def _ensure_reference_sub(self) -> None:
        if self.estimator.needs_reference and self._ref_sub is None:
            self._ref_sub = self.create_subscription(
                JointTrajectory, 'reference', self._on_reference, common.stream_qos(self.mode))

    def _on_params(self, values: dict) -> None:
        self._retune = values

    def _apply_retune(self) -> None:
        values, self._retune = self._retune, None
        if values['law'] != self.law:
            self.estimator = make_estimator(values, initial=self.estimator.khat)
            self.law = values['law']
            self._ensure_reference_sub()
        else:
            self.estimator.retune(values)

    def _on_reset(self, request, response):
        self.estimator.reset()
        response.success, response.message = True, 'estimate reset to khat_initial'
        self.get_logger().info('estimate reset')
        return response

    def _on_reference(self, msg: JointTrajectory) -> None:
        sample = self.matcher.trajectory_point(msg)
        if sample is None:
            self.diag.rejected_messages += 1
            return
        if self.mode == 'lockstep':
            self._refs[common.stamp_to_ns(msg.header.stamp)] = sample
            self._process()
        else:
            self._latest_ref = sample

    def _on_state(self, msg: JointState) -> None:
        state = self.matcher.joint_state(msg, need_effort=True)
        if state is None:
            self.diag.rejected_messages += 1
            return
        self._states.append((common.stamp_to_ns(msg.header.stamp), state))
        self._process()

    def _process(self) -> None:
        while self._states:
            stamp, (x, v, u) = self._states[0]
            ref = None
            if self.estimator.needs_reference:
                if self.mode == 'lockstep':
                    ref = self._refs.pop(stamp, None)
                else:
                    ref = self._latest_ref
                if ref is None:
                    return  # wait for this step's reference sample
            self._states.popleft()
            if self._retune is not None:
                self._apply_retune()
            if self._epoch_ns is None:
                self._epoch_ns = stamp
            if self._last_ns is not None and stamp <= self._last_ns:
                self.diag.rejected_messages += 1  # out of order / duplicate: not a step
                continue
            dt = 0.0 if self._last_ns is None else seconds(stamp - self._last_ns)
            self._last_ns = stamp
            self.diag.tick()
            khat = self.estimator.update(t=seconds(stamp - self._epoch_ns), dt=dt, x=x, v=v,
                                         u=u, ref=ref)
            self.processed += 1
            self.pub.publish(common.array_msg(khat, self._out))


def main(args: list[str] | None = None) -> int:
    """Run the estimator node until Ctrl-C."""
    return common.run_node(EstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
