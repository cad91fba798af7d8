"""
The ``estimator`` node: every friction estimator of the core, publishing khat.

Subscribes ``joint_states`` (every state is processed, with the stamped dt between states)
and ``reference`` (used by the laws that need it: periodic, state_periodic, gradient).
Publishes ``friction_estimate`` (std_msgs/Float64MultiArray, khat per joint in ``joints``
order) once per processed state.  Service ``~/reset`` (std_srvs/Trigger) returns to the
initial estimate.

In lockstep a state is processed only with the reference sample of the same stamp (when the
law needs one); in realtime the newest reference, carried to the state's stamp by its
derivatives (as the controller does, so both compute the same s and E).  The estimator's time is
``stamp - first stamp``; in realtime it starts, and learning with it, at the state the
loop closes at (:mod:`adaptive_friction_ros.ros.loop_start`: the reference's time 0), so
the graph's start-up is not learnt.  In realtime a gap between states longer than
``state_timeout`` (the plant restarted, the graph stalled) is not integrated as one step:
the estimator starts again from the current estimate.  ``~/reset`` moves the published estimate to
``khat_initial`` over ``reset_ramp`` seconds (no effort step).  An estimate that stays at
``khat_max`` longer than ``pinned_timeout`` is an ERROR on /diagnostics.

``law``, ``shape``, ``model``, gains and every other parameter can be changed at run time
(``ros2 param set``); the change takes effect before the next state, and a new law starts
from the current estimate.
"""

from __future__ import annotations

from collections import deque
import time
from typing import Sequence

from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.references import sample_at
from adaptive_friction_ros.core.timebase import seconds
from adaptive_friction_ros.core.topics import FRICTION_ESTIMATE, JOINT_STATES, REFERENCE
from adaptive_friction_ros.ros.diagnostics import ERROR
from adaptive_friction_ros.ros.loop_node import LoopNode
from adaptive_friction_ros.ros.loop_start import LoopStart
from adaptive_friction_ros.ros.messages import JointOrder, stamp_to_ns
from adaptive_friction_ros.ros.qos import publisher_qos, stream_qos
from adaptive_friction_ros.ros.runner import run_node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory


class EstimatorNode(LoopNode):
    """Runs ``Estimator.update`` once per received joint state."""

    section = 'estimator'

    def __init__(self) -> None:
        self._states: deque = deque()
        self._refs: dict[int, tuple] = {}
        self._latest_ref: tuple | None = None
        self._epoch_ns: int | None = None
        self._last_ns: int | None = None
        self.processed = 0
        self.gaps = 0
        self._ramp: tuple[list[float], int, int] | None = None   # (from, start ns, length ns)
        self._pinned_since: list[int | None] = []
        self._now_ns = 0
        super().__init__('estimator')
        self.start = LoopStart() if self.mode == 'realtime' else None
        self.joints = JointOrder(self.parameters.values['joints'])
        self.writer = self.create_array_writer(FRICTION_ESTIMATE, publisher_qos(self.mode),
                                               len(self.joints.joints))
        self.create_reader(JointState, JOINT_STATES, self._on_state, stream_qos(self.mode))
        self.create_reader(JointTrajectory, REFERENCE, self._on_reference,
                           stream_qos(self.mode))
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.get_logger().info(f'estimator {self.estimator.label} joints={self.joints.joints} '
                               f'mode={self.mode}')
        self._warn_unprojected(self.parameters.values)

    # -- LoopNode ----------------------------------------------------------------------------
    def build(self, values: dict):  # noqa: D102
        return make_estimator(values)

    def configure(self, values: dict) -> None:  # noqa: D102
        self.estimator = self.build(values)
        self._limits(values)

    def _limits(self, values: dict) -> None:
        self.gap_ns = int(values['state_timeout'] * 1e9) if self.mode == 'realtime' else 0
        self.pinned_ns = int(values['pinned_timeout'] * 1e9)
        self.reset_ramp_ns = int(values['reset_ramp'] * 1e9)
        self.khat_max = list(values['khat_max'])
        self._pinned_since = [None] * len(values['joints'])

    def _warn_unprojected(self, values: dict) -> None:
        if self.mode == 'realtime' and values['law'] in ('periodic', 'state_periodic') \
                and not values['memory_projection']:
            self.get_logger().warning(
                f'{values["law"]} law without memory_projection in realtime: the exact law '
                'replays every delay and stall of the loop and can diverge; see '
                'config/realtime.yaml')

    def reconfigure(self, values: dict, changed: set[str]) -> None:  # noqa: D102
        self._limits(values)
        self._warn_unprojected(values)
        if 'law' in changed and values['law'] != self.estimator.law:
            old = self.estimator.label
            self.estimator = make_estimator(values, initial=self.estimator.khat)
            self.get_logger().info(f'law switched from {old} to {self.estimator.label}, '
                                   f'starting from khat {self.estimator.khat}')
        else:
            self.estimator.retune(values)

    def status(self):  # noqa: D102
        level, message, _ = super().status()
        pinned = self._pinned_joints()
        if pinned:
            level, message = ERROR, f'khat pinned at khat_max on {", ".join(pinned)}'
        return level, message, {'processed': self.processed, 'law': self.estimator.law,
                                'gaps': self.gaps,
                                'khat': ' '.join(f'{k:.6g}' for k in self.estimator.khat)}

    def _pinned_joints(self) -> list[str]:
        if not self.pinned_ns:
            return []
        return [self.joints.joints[i] for i, since in enumerate(self._pinned_since)
                if since is not None and self._now_ns - since >= self.pinned_ns]

    # -- inputs -------------------------------------------------------------------------------
    def _on_reset(self, request, response):
        held = list(self._published())
        self.estimator.reset()
        if self.reset_ramp_ns and self._last_ns is not None:
            self._ramp = (held, self._last_ns, self.reset_ramp_ns)
        response.success, response.message = True, 'estimate reset to khat_initial'
        self.get_logger().info('estimate reset' + (
            f' (published estimate ramps over {self.reset_ramp_ns / 1e9:g} s)'
            if self._ramp else ''))
        return response

    def _published(self, stamp: int | None = None) -> list[float]:
        """Return the estimate to publish: the estimator's, blended in after a reset."""
        khat = self.estimator.khat
        if self._ramp is None:
            return khat
        held, start, length = self._ramp
        w = 1.0 if stamp is None else (stamp - start) / length
        if w >= 1.0:
            self._ramp = None
            return khat
        w = max(w, 0.0)
        return [(1.0 - w) * h + w * k for h, k in zip(held, khat)]

    def _on_reference(self, msg: JointTrajectory) -> None:
        sample = self.parse(REFERENCE, self.joints.trajectory_point, msg)
        if sample is None:
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if not self.newer(REFERENCE, stamp):
            return
        if self.mode == 'lockstep':
            if self._last_ns is None or stamp > self._last_ns:  # older steps are done
                self._refs[stamp] = sample
            self._process()
        else:
            self._latest_ref = (stamp, sample)

    def _on_state(self, msg: JointState) -> None:
        state = self.parse(JOINT_STATES, self.joints.joint_state, msg, need_effort=True)
        if state is None:
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if not self.newer(JOINT_STATES, stamp):
            return   # out of order or repeated: not a step
        self._states.append((stamp, state))
        self._process()

    # -- estimation ---------------------------------------------------------------------------
    def _reference_for(self, stamp: int) -> tuple | None:
        if self.mode == 'lockstep':
            return self._refs.get(stamp)
        if self._latest_ref is None:
            return None
        # the newest sample carried to the state's stamp, as the controller does
        ref_ns, sample = self._latest_ref
        return sample_at(sample, seconds(stamp - ref_ns))

    def _process(self) -> None:
        while self._states:
            stamp, (x, v, u) = self._states[0]
            self.begin_cycle()                   # a law switch decides what the step needs
            ref = self._reference_for(stamp)
            if self.estimator.needs_reference and ref is None:
                if self.mode == 'lockstep':
                    return                       # wait for this step's reference sample
                self._states.popleft()           # realtime: no reference yet, hold khat
                self.diagnostics.stale_inputs += 1
                self.writer.publish_values(self._published(stamp))
                continue
            self._states.popleft()
            self._refs.pop(stamp, None)
            self._step(stamp, x, v, u, ref)

    def _step(self, stamp: int, x: Sequence[float], v: Sequence[float], u: Sequence[float],
              ref: tuple | None) -> None:
        start = time.perf_counter_ns()
        self.diagnostics.tick()
        if self.start is not None and not self.start.closed:
            # realtime: learn from the state the loop closes at (the reference's time 0)
            why = self.start.see(stamp, u)
            if not why:
                self._last_ns = stamp
                self.writer.publish_values(self._published(stamp))
                return
            self.get_logger().info(f'{why}: estimation starts')
            self._epoch_ns, self._last_ns = stamp, None
        if self._epoch_ns is None:
            self._epoch_ns = stamp
        dt = 0.0 if self._last_ns is None else seconds(stamp - self._last_ns)
        if self.gap_ns and self._last_ns is not None and stamp - self._last_ns > self.gap_ns:
            # not one step: the estimator starts again from the current estimate
            self.estimator.restart()
            dt = 0.0
            self.gaps += 1
            self.get_logger().warning(f'{(stamp - self._last_ns) / 1e9:.3g} s without a '
                                      'state: estimation starts again from the current '
                                      'estimate')
        self._last_ns = stamp
        self.estimator.update(t=seconds(stamp - self._epoch_ns), dt=dt, x=x, v=v, u=u, ref=ref)
        self.processed += 1
        self._now_ns = stamp
        khat = self._published(stamp)
        for i, k in enumerate(khat):
            at_max = k >= self.khat_max[i]
            if not at_max:
                self._pinned_since[i] = None
            elif self._pinned_since[i] is None:
                self._pinned_since[i] = stamp
        self.writer.publish_values(khat)
        self.diagnostics.cost(start)


def main(args: list[str] | None = None) -> int:
    """Run the estimator node until Ctrl-C."""
    return run_node(EstimatorNode, args, doc=__doc__)


if __name__ == '__main__':
    raise SystemExit(main())
