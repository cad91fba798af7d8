"""Node parameters (timing, start-up, watchdogs, recording) and the topic contract."""

from __future__ import annotations

import re

from adaptive_friction_ros.core import topics
from adaptive_friction_ros.core.node_params import (CONTROLLER_NODE, ESTIMATOR_NODE, EXECUTORS,
                                                    PLANT_NODE, RECORDER, REFERENCE_NODE)
from adaptive_friction_ros.core.params import (ParameterError, SECTIONS, spec_for,
                                               validate_section)
import pytest

# docs/CONTRACTS.md, table "Topics"
CONTRACT_TOPICS = {
    'joint_states': 'sensor_msgs/msg/JointState',
    'reference': 'trajectory_msgs/msg/JointTrajectory',
    'friction_estimate': 'std_msgs/msg/Float64MultiArray',
    'effort_commands': 'std_msgs/msg/Float64MultiArray',
    'plant/friction_truth': 'std_msgs/msg/Float64MultiArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}


def test_topic_names_and_types_are_the_contract():
    assert topics.TOPIC_TYPES == CONTRACT_TOPICS
    assert (topics.JOINT_STATES, topics.REFERENCE, topics.FRICTION_ESTIMATE,
            topics.EFFORT_COMMANDS, topics.FRICTION_TRUTH, topics.CLOCK, topics.DIAGNOSTICS) == (
        'joint_states', 'reference', 'friction_estimate', 'effort_commands',
        'plant/friction_truth', '/clock', '/diagnostics')
    # relative names, except the two ROS conventions
    assert [t for t in topics.TOPIC_TYPES if t.startswith('/')] == ['/clock', '/diagnostics']


def test_the_recorder_records_every_contract_topic_by_default():
    assert spec_for('recorder', 'topics').default == list(topics.TOPIC_TYPES)
    assert sorted(spec_for('recorder', 'topics').default) == sorted(CONTRACT_TOPICS)


def test_every_node_has_a_fixed_timing_mode_and_executor():
    assert EXECUTORS == ('events', 'single')
    for table in (PLANT_NODE, REFERENCE_NODE, ESTIMATOR_NODE, CONTROLLER_NODE):
        assert [s.name for s in table[:2]] == ['mode', 'executor']
        assert table[0].choices == ('realtime', 'lockstep') and table[0].default == 'realtime'
    for section in SECTIONS:
        executor = spec_for(section, 'executor')
        assert executor.read_only and executor.default == 'events'
        assert executor.choices == EXECUTORS
        assert spec_for(section, 'mode').read_only
    assert spec_for('recorder', 'mode').choices == ('auto', 'realtime', 'lockstep')
    assert spec_for('recorder', 'mode').default == 'auto'
    assert [s.name for s in RECORDER][-1] == 'executor'
    with pytest.raises(ParameterError, match=re.escape(
            "controller.executor: 'multi' is not one of events, single")):
        validate_section('controller', {'executor': 'multi'})


def test_node_parameter_defaults():
    plant = validate_section('plant', {})
    assert (plant['autostart'], plant['max_steps'], plant['command_timeout']) == (True, 0, 0.05)
    estimator = validate_section('estimator', {})
    assert (estimator['state_timeout'], estimator['pinned_timeout'],
            estimator['reset_ramp']) == (0.05, 1.0, 0.05)
    controller = validate_section('controller', {})
    assert (controller['trigger'], controller['state_timeout'],
            controller['compensation_ramp']) == ('state', 0.05, 0.05)


@pytest.mark.parametrize('section,name,high', [
    ('plant', 'command_timeout', 10.0), ('estimator', 'state_timeout', 100.0),
    ('estimator', 'pinned_timeout', 1e6), ('estimator', 'reset_ramp', 10.0),
    ('controller', 'state_timeout', 10.0), ('controller', 'compensation_ramp', 10.0),
])
def test_timeouts_and_ramps_of_zero_switch_them_off(section, name, high):
    spec = spec_for(section, name)
    assert not spec.read_only, 'a watchdog can be tuned at run time'
    assert validate_section(section, {name: 0.0})[name] == 0.0
    assert validate_section(section, {name: high})[name] == high
    with pytest.raises(ParameterError, match=re.escape(
            f'{section}.{name}: -0.001 is below the range [0, {high:g}]')):
        validate_section(section, {name: -0.001})
    with pytest.raises(ParameterError, match=re.escape(
            f'{section}.{name}: {2 * high:g} is above the range [0, {high:g}]')):
        validate_section(section, {name: 2 * high})


def test_start_up_and_recording_parameters():
    assert validate_section('plant', {'max_steps': 2**62})['max_steps'] == 2**62
    with pytest.raises(ParameterError, match=re.escape(
            'plant.max_steps: -1 is below the range [0, 4.61169e+18]')):
        validate_section('plant', {'max_steps': -1})
    assert spec_for('plant', 'autostart').read_only and spec_for('plant', 'max_steps').read_only
    assert spec_for('controller', 'trigger').choices == ('state', 'timer')
    assert all(s.read_only for s in RECORDER)
    with pytest.raises(ParameterError, match=re.escape(
            'recorder.flush_interval: must be > 0 (range (0, 60])')):
        validate_section('recorder', {'flush_interval': 0.0})
