"""
Switching laws, shapes, models and sign modes on running nodes (what ``ros2 param set`` does).

The installed estimator runs in lockstep (so every state is paired with the reference of its
stamp, deterministically) while the test plays plant and reference; after each accepted
switch the published estimates must equal the core replayed with the same switch at the same
state, and the node must stay alive.  Every law is switched to and back from the Lyapunov
estimator.  A switch that cannot be made (``two_link`` on one joint) is refused with its
reason and changes nothing.  The controller switches its law the same way.
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.control import make_controller
from adaptive_friction_ros.core.estimators import make_estimator
from adaptive_friction_ros.core.params import validate_section
from adaptive_friction_ros.core.timebase import seconds
from afr_graph import double_array, GraphProbe, string_value
from afr_testing import executable, node_names
import pytest

DT_NS = 1_000_000
#: estimator start-up values of the test (also the replay's)
START = {'law': 'lyapunov', 'k': [135.0], 'mu': [1.0], 'alpha': 10.0, 'mode': 'lockstep'}


def _sample(k: int):
    """Return state (x, v, applied u) and reference of step k: motion, rests, reversals."""
    t = k * 1e-3
    v = 0.0 if (k // 7) % 3 == 0 else 0.8 * math.sin(9.0 * t + 0.3)   # rest every third block
    x = 0.05 * math.cos(9.0 * t)
    u = 60.0 * math.sin(5.0 * t + 1.0) + (5.0 if k % 2 else -3.0)
    ref = ([0.2 * math.sin(math.pi * t)], [0.2 * math.pi * math.cos(math.pi * t)],
           [-0.2 * math.pi ** 2 * math.sin(math.pi * t)])
    return [x], [v], [u], ref


def _args(values: dict) -> list[str]:
    out = []
    for key, value in values.items():
        if isinstance(value, list):
            value = '[' + ', '.join(str(v) for v in value) + ']'
        out += ['-p', f'{key}:={value}']
    return out


@pytest.fixture
def estimator(ros_context, process_guard, node_env):
    """Run the installed estimator node in lockstep, and a probe playing plant and reference."""
    proc = process_guard.popen([executable('estimator'), '--ros-args', *_args(START)],
                               env=node_env)
    probe = GraphProbe(ros_context, qos_mode='lockstep')
    probe.proc, probe.guard = proc, process_guard

    def up() -> bool:
        assert proc.poll() is None, process_guard.output(proc)
        return '/estimator' in node_names(probe.node) \
            and probe.state_pub.get_subscription_count() >= 1 \
            and probe.ref_pub.get_subscription_count() >= 1
    try:
        probe.wait(up, 60.0, 'the estimator did not come up')
        yield probe
    finally:
        probe.close()
    assert process_guard.stop(proc, timeout_s=15.0) == 0, process_guard.output(proc)


def _feed(probe, first: int, count: int) -> None:
    for k in range(first, first + count):
        x, v, u, ref = _sample(k)
        probe.publish_reference(k * DT_NS, *ref)
        probe.publish_state(k * DT_NS, x, v, u)
        probe.wait(lambda: len(probe.estimates) > k, what=f'no estimate for state {k}:\n'
                   + probe.guard.output(probe.proc))


def _replay(switches: dict[int, dict], steps: int) -> list[list[float]]:
    """Return what the core estimator gives on the same states and switches."""
    values = validate_section('estimator', START)
    est = make_estimator(values)
    out, last = [], None
    for k in range(steps):
        if k in switches:
            values = validate_section('estimator', {**values, **switches[k]})
            if values['law'] != est.law:
                est = make_estimator(values, initial=est.khat)
            else:
                est.retune(values)
        x, v, u, ref = _sample(k)
        dt = 0.0 if last is None else seconds((k - last) * DT_NS)
        last = k
        out.append(est.update(t=seconds(k * DT_NS), dt=dt, x=x, v=v, u=u, ref=ref))
    return out


BLOCK = 12


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('law', ['periodic', 'state_periodic', 'gradient', 'fixed'])
def test_estimator_law_switches_both_ways(estimator, law):
    switches = {BLOCK: {'law': law}, 2 * BLOCK: {'law': 'lyapunov'}, 3 * BLOCK: {'law': law}}
    _feed(estimator, 0, BLOCK)
    for k in sorted(switches):
        result = estimator.set_param('/estimator', string_value('law', switches[k]['law']))
        assert result.successful, result.reason
        _feed(estimator, k, BLOCK)
    want = _replay(switches, 4 * BLOCK)
    assert estimator.estimates == want
    # the switch changed something: a run without it differs
    assert want != _replay({}, 4 * BLOCK)
    log = estimator.guard.output(estimator.proc)
    assert log.count('law switched') == 3, log
    assert estimator.get_values('/estimator', 'law') == [law]


@pytest.mark.ros
@pytest.mark.slow
def test_estimator_shape_and_sign_mode_switch(estimator):
    switches = {BLOCK: {'shape': ['power'], 'k': [10.0], 'mu': [2.0]},
                2 * BLOCK: {'sign_mode': 'velocity'}}
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    _feed(estimator, 0, BLOCK)
    atomic = [Parameter(name='shape', value=ParameterValue(   # one request, as a YAML load
        type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=['power'])),
        double_array('k', [10.0]), double_array('mu', [2.0])]
    answer = estimator.call(SetParameters, '/estimator/set_parameters',
                            SetParameters.Request(parameters=atomic))
    assert all(r.successful for r in answer.results), [r.reason for r in answer.results]
    _feed(estimator, BLOCK, BLOCK)
    result = estimator.set_param('/estimator', string_value('sign_mode', 'velocity'))
    assert result.successful, result.reason
    _feed(estimator, 2 * BLOCK, BLOCK)
    assert estimator.estimates == _replay(switches, 3 * BLOCK)


@pytest.mark.ros
@pytest.mark.slow
def test_a_switch_that_cannot_be_made_is_refused(estimator):
    _feed(estimator, 0, 3)
    result = estimator.set_param('/estimator', string_value('model', 'two_link'))
    assert not result.successful
    assert 'two_link needs exactly 2 joints' in result.reason, result.reason
    assert estimator.get_values('/estimator', 'model') == ['single_mass']
    result = estimator.set_param('/estimator', string_value('law', 'kalman'))
    assert not result.successful and 'kalman' in result.reason
    _feed(estimator, 3, 3)
    assert estimator.estimates == _replay({}, 6)


@pytest.mark.ros
@pytest.mark.slow
def test_controller_law_switches(ros_context, process_guard, node_env):
    proc = process_guard.popen([executable('controller'), '--ros-args', '-p',
                                'law:=feedback_linearization', '-p', 'state_timeout:=0.0',
                                '-r', 'friction_estimate:=/test/khat'], env=node_env)
    probe = GraphProbe(ros_context, khat_topic='/test/khat')
    try:
        probe.wait(lambda: probe.state_pub.get_subscription_count() >= 1
                   and probe.ref_pub.get_subscription_count() >= 1
                   and probe.khat_pub.get_subscription_count() >= 1, 60.0,
                   'controller did not come up:\n' + process_guard.output(proc))
        x, v, _, ref = _sample(20)
        stamp = [5 * DT_NS]

        def next_step() -> None:
            # one step's inputs in the loop's order: reference and state, then the estimate
            # of that state, which is when the controller commands it (trigger: state)
            stamp[0] += DT_NS
            probe.publish_reference(stamp[0], *ref)
            probe.publish_state(stamp[0], x, v, [0.0])
            probe.spin(0.005)
            probe.publish_array(probe.khat_pub, [12.0])
        values = validate_section('controller', {})
        for law in ('feedback_linearization', 'sliding_surface', 'computed_torque',
                    'feedback_linearization'):
            if law != values['law']:
                result = probe.set_param('/controller', string_value('law', law))
                assert result.successful, result.reason
            values = validate_section('controller', {**values, 'law': law})
            want = make_controller(values).compute(x=x, v=v, ref=ref, khat=[12.0])[0]

            def is_want(want=want) -> bool:
                next_step()     # a step lost while the graph matches is sent again
                return bool(probe.commands) and probe.commands[-1][0] == want
            probe.wait(is_want, what=f'{law}: commands {probe.commands[-2:]}, want {want}')
            assert proc.poll() is None
        assert len({probe.commands[0][0], *[c[0] for c in probe.commands]}) >= 3
    finally:
        probe.close()
    assert process_guard.stop(proc, timeout_s=15.0) == 0, process_guard.output(proc)
