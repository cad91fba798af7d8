"""
Run-time parameters, services and diagnostics of the running nodes.

The installed ``estimator`` and ``controller`` run in realtime mode on the fig3e
parameters; this test plays the plant and the reference itself (the controller reads its
estimate from a remapped topic), so every output can be predicted exactly with the core:

* ``k`` (estimator) and ``g1`` (controller) set through rcl_interfaces/SetParameters are
  accepted and used from the next cycle on; a negative value is refused with a reason and
  the old value stays (GetParameters);
* ``estimator/reset`` (std_srvs/Trigger) and ``controller/enable_compensation``
  (std_srvs/SetBool) act;
* every node (also ``plant`` and ``reference``, run in their own namespace) publishes
  ``/diagnostics`` at 1 Hz with rate, jitter, overruns and stale inputs.
"""

from __future__ import annotations

import copy
import time

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.scenarios import load_scenario
from afr_testing import executable, node_names, wait_for
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters

SCENARIO = 'fig3e'
#: (x, v, applied effort) of the states the test publishes, 1 ms apart
STATES = [(0.0, 1.0, 100.0), (0.001, 2.0, 100.0), (0.003, 2.5, 90.0), (0.0055, 2.4, 80.0),
          (0.008, 2.2, 60.0), (0.010, 2.0, 40.0), (0.012, 1.5, 20.0)]
DT_NS = 1_000_000
DIAG_KEYS = ('rate_hz', 'period_jitter_p99_us', 'overruns', 'stale_inputs',
             'rejected_messages')


def _double_array(name: str, values) -> Parameter:
    return Parameter(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=list(values)))


class Graph:
    """The test's rclpy node: publishers, subscriptions, service calls."""

    def __init__(self, context) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        self.node = rclpy.create_node('param_test', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.JointState = JointState
        self.state_pub = self.node.create_publisher(JointState, '/joint_states', 10)
        self.ref_pub = self.node.create_publisher(JointTrajectory, '/reference', 10)
        self.khat_pub = self.node.create_publisher(Float64MultiArray, '/test/khat', 10)
        self.estimates: list[list[float]] = []
        self.commands: list[list[float]] = []
        self.diagnostics: dict[str, list[tuple[float, dict]]] = {}
        self.node.create_subscription(Float64MultiArray, '/friction_estimate',
                                      lambda m: self.estimates.append(list(m.data)), 100)
        self.node.create_subscription(Float64MultiArray, '/effort_commands',
                                      lambda m: self.commands.append(list(m.data)), 10)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            name = status.name.split(':')[0]
            values = {kv.key: kv.value for kv in status.values}
            self.diagnostics.setdefault(name, []).append((time.monotonic(), values))

    def spin(self, timeout: float) -> None:
        self.executor.spin_once(timeout_sec=timeout)

    def wait(self, condition, timeout_s: float = 20.0, what: str = '') -> None:
        assert wait_for(condition, timeout_s=timeout_s, interval_s=0.01, spin=self.spin), what

    def call(self, srv_type, name: str, request):
        client = self.node.create_client(srv_type, name)
        try:
            self.wait(client.service_is_ready, 30.0, f'service {name} not available')
            future = client.call_async(request)
            self.wait(future.done, 10.0, f'{name} did not answer')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def set_param(self, node: str, param: Parameter):
        result = self.call(SetParameters, f'/{node}/set_parameters',
                           SetParameters.Request(parameters=[param]))
        return result.results[0]

    def call_reset(self):
        from std_srvs.srv import Trigger
        return self.call(Trigger, '/estimator/reset', Trigger.Request())

    def get_array(self, node: str, name: str) -> list[float]:
        result = self.call(GetParameters, f'/{node}/get_parameters',
                           GetParameters.Request(names=[name]))
        return list(result.values[0].double_array_value)

    def publish_state(self, k: int) -> None:
        x, v, u = STATES[k]
        msg = self.JointState(name=['joint1'], position=[x], velocity=[v], effort=[u])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * DT_NS, 10**9)
        self.state_pub.publish(msg)

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def graph(ros_context, process_guard, node_env, install_prefix):
    """Start estimator, controller, and plant + reference in /diag; return the Graph."""
    scenario = load_scenario(SCENARIO).path
    procs = {
        'estimator': [executable('estimator'), '--ros-args', '--params-file', scenario],
        'controller': [executable('controller'), '--ros-args', '--params-file', scenario,
                       '-r', 'friction_estimate:=/test/khat'],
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
        graph.publish_state(k)
        graph.wait(lambda: len(graph.estimates) > k, what=f'no estimate for state {k}')
    result = graph.set_param('estimator', _double_array('k', [100.0]))
    assert result.successful, result.reason
    assert graph.get_array('estimator', 'k') == [100.0]
    for k in range(3, 5):
        graph.publish_state(k)
        graph.wait(lambda: len(graph.estimates) > k, what=f'no estimate for state {k}')
    assert graph.call_reset().success
    for k in range(5, 7):
        graph.publish_state(k)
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

    graph.publish_state(0)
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
def test_every_node_publishes_diagnostics_at_1hz(graph):
    nodes = ('estimator', 'controller', 'plant', 'reference')

    def enough() -> bool:
        graph.publish_state(0)  # keeps the estimator's input coming
        return all(len(graph.diagnostics.get(n, [])) >= 3 for n in nodes)
    graph.wait(enough, 30.0, f'diagnostics from {sorted(graph.diagnostics)}')
    for name in nodes:
        reports = graph.diagnostics[name]
        for _, values in reports:
            missing = [k for k in DIAG_KEYS if k not in values]
            assert not missing, (name, missing, values)
        gaps = [b[0] - a[0] for a, b in zip(reports, reports[1:])]
        assert all(0.3 < gap < 3.0 for gap in gaps), (name, gaps)
    # the plant runs at its own 1 kHz timer (a rate, not checked against a tolerance here)
    assert float(graph.diagnostics['plant'][-1][1]['rate_hz']) > 0.0
    assert int(graph.diagnostics['estimator'][-1][1]['processed']) > 0
