"""
Run-time parameters, services and diagnostics of the running nodes.

The installed ``estimator`` and ``controller`` run in realtime mode on the fig3e
parameters; this test plays the plant and the reference itself (the controller reads its
estimate from a remapped topic), so every output can be predicted exactly with the core:

* ``k`` (estimator) and ``g1`` (controller) set through rcl_interfaces/SetParameters are
  accepted and used from the next cycle on; a negative value is refused with a reason and
  the old value stays (GetParameters);
* the plant refuses a friction law whose Coulomb level would go below zero, with a reason;
* ``estimator/reset`` (std_srvs/Trigger) and ``controller/enable_compensation``
  (std_srvs/SetBool) act;
* every node (also ``plant`` and ``reference``, run in their own namespace) publishes
  ``/diagnostics`` at 1 Hz with rate, jitter, overruns and stale inputs.
"""

from __future__ import annotations

import copy
import math

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.scenarios import load_scenario
from afr_graph import double_array as _double_array, GraphProbe, \
    string_value as _string_value
from afr_testing import executable, node_names
import pytest

SCENARIO = 'fig3e'
#: (x, v, applied effort) of the states the test publishes, 1 ms apart
STATES = [(0.0, 1.0, 100.0), (0.001, 2.0, 100.0), (0.003, 2.5, 90.0), (0.0055, 2.4, 80.0),
          (0.008, 2.2, 60.0), (0.010, 2.0, 40.0), (0.012, 1.5, 20.0)]
DT_NS = 1_000_000
DIAG_KEYS = ('rate_hz', 'period_jitter_p99_us', 'overruns', 'stale_inputs',
             'rejected_messages')


class Graph(GraphProbe):
    """The probe, with the states of this test and its node names without a slash."""

    def __init__(self, context) -> None:
        super().__init__(context, khat_topic='/test/khat', name='param_test')

    def publish_step(self, k: int) -> None:
        x, v, u = STATES[k]
        self.publish_state(k * DT_NS, [x], [v], [u])

    def set_param(self, node: str, param):  # noqa: D102
        return super().set_param('/' + node, param)

    def get_array(self, node: str, name: str) -> list[float]:
        return list(self.get_values('/' + node, name)[0])

    def call_reset(self):
        from std_srvs.srv import Trigger
        return self.call(Trigger, '/estimator/reset', Trigger.Request())


@pytest.fixture
def graph(ros_context, process_guard, node_env, install_prefix):
    """Start estimator, controller, and plant + reference in /diag; return the Graph."""
    scenario = load_scenario(SCENARIO).path
    procs = {
        'estimator': [executable('estimator'), '--ros-args', '--params-file', scenario,
                      '-p', 'reset_ramp:=0.0'],   # the reset is compared with the core's
        # the test sends its inputs once, so the controller commands on its own cycle
        'controller': [executable('controller'), '--ros-args', '--params-file', scenario,
                       '-r', 'friction_estimate:=/test/khat',
                       '-p', 'state_timeout:=0.0', '-p', 'trigger:=timer'],
        'plant': [executable('plant'), '--ros-args', '--params-file', scenario,
                  '-r', '__ns:=/diag'],
        'reference': [executable('reference'), '--ros-args', '--params-file', scenario,
                      '-r', '__ns:=/diag'],
    }
    started = {name: process_guard.popen(cmd, env=node_env) for name, cmd in procs.items()}
    g = Graph(ros_context)
    g.procs = started
    g.guard = process_guard

    def up() -> bool:
        for name, proc in started.items():
            assert proc.poll() is None, f'{name} died:\n{process_guard.output(proc)}'
        names = node_names(g.node)
        return {'/estimator', '/controller', '/diag/plant', '/diag/reference'} <= names \
            and g.state_pub.get_subscription_count() >= 2 \
            and g.ref_pub.get_subscription_count() >= 1 \
            and g.khat_pub.get_subscription_count() >= 1
    try:
        g.wait(up, 60.0, 'the nodes did not come up')
        yield g
    finally:
        g.close()
    for name, proc in started.items():
        assert process_guard.stop(proc, timeout_s=15.0) == 0, \
            f'{name} did not exit cleanly:\n{process_guard.output(proc)}'


@pytest.mark.ros
@pytest.mark.slow
def test_estimator_k_change_reset_and_refusal(graph):
    params = load_scenario(SCENARIO).params['estimator']
    model = make_estimator(params)
    untouched = make_estimator(params)
    expected, baseline = [], []
    for k in range(3):  # k = 135 (scenario)
        graph.publish_step(k)
        graph.wait(lambda: len(graph.estimates) > k, what=f'no estimate for state {k}')
    result = graph.set_param('estimator', _double_array('k', [100.0]))
    assert result.successful, result.reason
    assert graph.get_array('estimator', 'k') == [100.0]
    for k in range(3, 5):
        graph.publish_step(k)
        graph.wait(lambda: len(graph.estimates) > k, what=f'no estimate for state {k}')
    assert graph.call_reset().success
    for k in range(5, 7):
        graph.publish_step(k)
        graph.wait(lambda: len(graph.estimates) > k, what=f'no estimate for state {k}')
    # the same sequence through the core: retune before state 3, reset before state 5
    tuned = copy.deepcopy(params)
    tuned['k'] = [100.0]
    last = None
    for k, (x, v, u) in enumerate(STATES):
        t_ns = k * DT_NS
        dt = 0.0 if last is None else (t_ns - last) / 1e9
        last = t_ns
        if k == 3:
            model.retune(tuned)
        if k == 5:
            model.reset()
        kwargs = {'t': t_ns / 1e9, 'dt': dt, 'x': [x], 'v': [v], 'u': [u], 'ref': None}
        expected.append(model.update(**kwargs))
        baseline.append(untouched.update(**kwargs))
    assert graph.estimates[:3] == expected[:3]
    assert graph.estimates == expected
    assert graph.estimates[3:5] != baseline[3:5], 'the new k had no effect'

    refused = graph.set_param('estimator', _double_array('k', [-1.0]))
    assert not refused.successful
    assert 'k' in refused.reason and refused.reason.strip(), refused.reason
    assert graph.get_array('estimator', 'k') == [100.0]
    log = graph.guard.output(graph.procs['estimator'])
    assert log.count('parameters changed: k=[100.0]') == 1, log


@pytest.mark.ros
@pytest.mark.slow
def test_controller_g1_and_enable_compensation(graph):
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import SetBool
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    graph.publish_step(0)
    ref_sample = ([-0.1], [0.0], [0.0])
    ref = JointTrajectory(joint_names=['joint1'], points=[JointTrajectoryPoint(
        positions=ref_sample[0], velocities=ref_sample[1], accelerations=ref_sample[2])])
    graph.ref_pub.publish(ref)
    graph.khat_pub.publish(Float64MultiArray(data=[10.0]))
    params = copy.deepcopy(load_scenario(SCENARIO).params['controller'])
    x, v, _ = STATES[0]

    def expected(g1: float, compensate: bool) -> float:
        params['g1'] = [g1]
        controller = make_controller(params)
        controller.compensate = compensate
        return controller.compute(x=[x], v=[v], ref=ref_sample, khat=[10.0])[0]

    def command_is(value: float):
        def check() -> bool:
            return bool(graph.commands) and abs(graph.commands[-1][0] - value) < 1e-12
        return check
    before, after = expected(200.0, True), expected(300.0, True)
    assert before != after
    graph.wait(command_is(before), what=f'commands {graph.commands[-3:]}, want {before}')
    result = graph.set_param('controller', _double_array('g1', [300.0]))
    assert result.successful, result.reason
    graph.wait(command_is(after), what=f'g1 had no effect: {graph.commands[-3:]}')
    refused = graph.set_param('controller', _double_array('g1', [-5.0]))
    assert not refused.successful and 'g1' in refused.reason, refused.reason
    assert graph.get_array('controller', 'g1') == [300.0]
    answer = graph.call(SetBool, '/controller/enable_compensation', SetBool.Request(data=False))
    assert answer.success
    off = expected(300.0, False)
    graph.wait(command_is(off), what=f'compensation still on: {graph.commands[-3:]}')
    answer = graph.call(SetBool, '/controller/enable_compensation', SetBool.Request(data=True))
    assert answer.success
    graph.wait(command_is(after), what=f'compensation still off: {graph.commands[-3:]}')
    log = graph.guard.output(graph.procs['controller'])
    assert log.count('parameters changed: g1=[300.0]') == 1, log


@pytest.mark.ros
@pytest.mark.slow
def test_the_plant_refuses_a_friction_law_that_would_go_below_zero(graph):
    """At kc 500 N, kc(t) = 500 + a sin(w t) takes a up to 500 N, not 600 (friction_params)."""
    plant = 'diag/plant'
    assert graph.set_param(plant, _string_value('friction_law', 'time_periodic')).successful
    assert graph.set_param(plant, _double_array('kc_time_amplitudes', [5.0, 500.0])).successful
    refused = graph.set_param(plant, _double_array('kc_time_amplitudes', [5.0, 600.0]))
    assert not refused.successful, 'a negative Coulomb level was accepted'
    assert 'kc_time_amplitudes' in refused.reason and 'below 0' in refused.reason, \
        refused.reason
    assert graph.get_array(plant, 'kc_time_amplitudes') == [5.0, 500.0]
    assert graph.procs['plant'].poll() is None


@pytest.mark.ros
@pytest.mark.slow
def test_every_node_publishes_diagnostics_at_1hz(graph):
    nodes = ('/estimator', '/controller', '/diag/plant', '/diag/reference')

    fresh = iter(range(10**6))

    def enough() -> bool:
        # the estimator's input (an applied effort: the loop counts as closed at once)
        graph.publish_state(next(fresh) * DT_NS, [0.0], [0.0], [1.0])
        return all(len(graph.diagnostics.get(n, [])) >= 3 for n in nodes)
    graph.wait(enough, 30.0, f'diagnostics from {sorted(graph.diagnostics)}')
    for name in nodes:
        reports = graph.diagnostics[name]
        for _, values, _ in reports:
            # the jitter is defined once the node has run two cycles; the rest always
            wanted = DIAG_KEYS if int(values['cycles']) >= 2 else DIAG_KEYS[:1] + DIAG_KEYS[2:]
            missing = [k for k in wanted if k not in values]
            assert not missing, (name, missing, values)
            for key, text in values.items():   # a finite number or a word, never nan/inf
                try:
                    number = float(text)
                except ValueError:
                    continue
                assert math.isfinite(number), (name, key, text)
        assert any(int(v['cycles']) >= 2 for _, v, _ in reports), (name, reports)
        gaps = [b[0] - a[0] for a, b in zip(reports, reports[1:])]
        assert all(0.3 < gap < 3.0 for gap in gaps), (name, gaps)
    # the plant runs at its own 1 kHz timer (a rate, not checked against a tolerance here)
    assert float(graph.diagnostics['/diag/plant'][-1][1]['rate_hz']) > 0.0
    assert int(graph.diagnostics['/estimator'][-1][1]['processed']) > 0
