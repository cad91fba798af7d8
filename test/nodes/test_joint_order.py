"""
Joints are matched by name, never by position: reversed names and extra joints.

A two-joint controller and estimator (realtime) get the same physical inputs twice: once
with ``joint_states`` and ``reference`` in the configured order, once with the names
reversed and an extra joint in between.  The controller's command must be the one the law
gives (worked out here: u_i = -g1_i (x_i - xd_i) - g2_i v_i + khat_i s_i), and the
estimator's estimates the same in both orders; a node that took the message order would
swap the joints (the two joints' data differ, so a swap shows).
"""

from __future__ import annotations

import time

from afr_graph import GraphProbe
from afr_testing import executable, node_names
import pytest

PARAMS = """
/**/controller:
  ros__parameters:
    joints: [j1, j2]
    law: feedback_linearization
    g1: [200.0, 100.0]
    g2: [20.0, 10.0]
    sign_mode: intent
    effort_limit: [0.0, 0.0]
    state_timeout: 1.0
/**/estimator:
  ros__parameters:
    joints: [j1, j2]
    law: lyapunov
    model: single_mass
    shape: [exponential, exponential]
    k: [135.0, 60.0]
    mu: [1.0, 2.0]
    khat_initial: [10.0, 20.0]
    khat_max: [10000.0, 10000.0]
    state_timeout: 10.0
"""
ORDERED = ['j1', 'j2']
SHUFFLED = ['j2', 'extra', 'j1']       # reversed, with a joint the nodes do not have


def _pick(names, values):
    """Return ``values`` (given in ORDERED order) laid out for the message names."""
    by_name = dict(zip(ORDERED, values), extra=9.75)
    return [by_name[n] for n in names]


def _start(guard, env, ros_context, tmp_path, node: str, listen):
    params = tmp_path / 'two_joints.yaml'
    params.write_text(PARAMS)
    proc = guard.popen([executable(node), '--ros-args', '--params-file', params], env=env)
    probe = GraphProbe(ros_context, listen=listen)
    probe.wait(lambda: f'/{node}' in node_names(probe.node), 60.0,
               f'{node} did not come up: {guard.output(proc)[-800:]}')
    probe.wait(lambda: probe.state_pub.get_subscription_count() >= 1
               and probe.ref_pub.get_subscription_count() >= 1, 30.0, 'not matched')
    return proc, probe


@pytest.mark.ros
@pytest.mark.parametrize('names', [ORDERED, SHUFFLED], ids=['ordered', 'shuffled'])
def test_controller_matches_state_and_reference_by_name(process_guard, node_env,
                                                        ros_context, tmp_path, names):
    _, probe = _start(process_guard, node_env, ros_context, tmp_path, 'controller',
                      ('effort_commands',))
    try:
        stamp = time.time_ns()
        # reference (1.0, -0.5), state x (0.2, 0.3) at rest, estimate (5, 7)
        probe.publish_reference(stamp, _pick(names, [1.0, -0.5]), _pick(names, [0.0, 0.0]),
                                _pick(names, [0.0, 0.0]), names=names)
        probe.publish_state(stamp, _pick(names, [0.2, 0.3]), _pick(names, [0.0, 0.0]),
                            _pick(names, [0.0, 0.0]), names=names)
        probe.spin(0.02)
        probe.publish_array(probe.khat_pub, [5.0, 7.0])       # in joints order, no names
        probe.wait(lambda: len(probe.commands) >= 1, 10.0, 'no command')
        # j1: -200 (0.2 - 1.0) = 160, pushes +: + 5; j2: -100 (0.3 + 0.5) = -80, -: - 7
        assert probe.commands[0] == pytest.approx([165.0, -87.0], abs=1e-9)
    finally:
        probe.close()


def _estimates(probe, names) -> list[list[float]]:
    """Feed 40 states of two joints that move differently; return the estimates."""
    t0 = time.time_ns()
    probe.publish_reference(t0, _pick(names, [1.0, -1.0]), _pick(names, [0.0, 0.0]),
                            _pick(names, [0.0, 0.0]), names=names)
    for k in range(40):
        stamp = t0 + k * 1_000_000
        x = [0.001 * k, -0.0005 * k * k]
        v = [0.1 + 0.01 * k, -0.001 * k]
        u = [60.0 + k, -30.0 - 0.5 * k]
        probe.publish_state(stamp, _pick(names, x), _pick(names, v), _pick(names, u),
                            names=names)
        probe.spin(0.002)
    probe.wait(lambda: len(probe.estimates) >= 40, 20.0, f'{len(probe.estimates)} estimates')
    return probe.estimates[:40]


@pytest.mark.ros
def test_estimator_gives_the_same_estimates_in_any_joint_order(process_guard, node_env,
                                                               ros_context, tmp_path):
    runs = []
    for names in (ORDERED, SHUFFLED):      # a fresh estimator for each order
        proc, probe = _start(process_guard, node_env, ros_context, tmp_path, 'estimator',
                             ('friction_estimate',))
        try:
            runs.append(_estimates(probe, names))
        finally:
            probe.close()
            process_guard.stop(proc)
    # the estimates moved, and differently for the two joints (a swap would show) ...
    assert runs[0][-1][0] != pytest.approx(10.0) and runs[0][-1][1] != pytest.approx(20.0)
    assert abs(runs[0][-1][0] - runs[0][-1][1]) > 1.0
    # ... and are the same whatever the order of the names in the messages
    assert len(runs[0]) == len(runs[1])
    for a, b in zip(*runs):
        assert a == pytest.approx(b, abs=1e-12), (a, b)


PLANT_PARAMS = """
/**/plant:
  ros__parameters:
    joints: [elbow, wrist]
    command_joints: [wrist, elbow]
    model: single_mass
    kc: [20.0, 50.0]
    effort_limit: [0.0, 0.0]
    command_timeout: 5.0
"""


@pytest.mark.ros
def test_plant_takes_commands_in_the_controllers_order(process_guard, node_env,
                                                       ros_context, tmp_path):
    """The plant lists [elbow, wrist]; effort_commands come as [wrist, elbow]."""
    from std_msgs.msg import Float64MultiArray

    params = tmp_path / 'plant.yaml'
    params.write_text(PLANT_PARAMS)
    proc = process_guard.popen([executable('plant'), '--ros-args', '--params-file', params],
                               env=node_env)
    probe = GraphProbe(ros_context, listen=('joint_states',))
    try:
        truth: list[list[float]] = []
        probe.node.create_subscription(Float64MultiArray, 'plant/friction_truth',
                                       lambda m: truth.append(list(m.data)), 100)
        cmd_pub = probe.node.create_publisher(Float64MultiArray, 'effort_commands', 10)
        probe.wait(lambda: cmd_pub.get_subscription_count() >= 1 and probe.states and truth,
                   60.0, f'plant not up: {process_guard.output(proc)[-800:]}')
        # wrist 60 N against kc 50: a = 10 m/s^2; elbow 25 N against kc 20: a = 5 m/s^2.
        # Taken by position, the elbow would get 60 N (a = 40) and the wrist stick at 25 N.
        probe.wait(lambda: probe.publish_array(cmd_pub, [60.0, 25.0])
                   or (probe.states and probe.states[-1].velocity[1] > 0.2), 20.0, 'no motion')
        last = probe.states[-1]
        assert list(last.name) == ['elbow', 'wrist']
        assert list(last.effort) == [25.0, 60.0]
        elbow_v, wrist_v = last.velocity
        assert elbow_v / wrist_v == pytest.approx(0.5, rel=1e-6)
        assert truth[-1] == [50.0, 20.0]        # in the controller's order: wrist, elbow
    finally:
        probe.close()
