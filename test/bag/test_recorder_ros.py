"""The recorder in a live graph: nothing lost, clean close on SIGINT/SIGTERM, analyze."""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess

from adaptive_friction_ros.bag import read_trace
import numpy as np
import pytest
import yaml

STEPS = 5000          # lockstep: 5 s at 1 kHz
PER_STEP = ('/joint_states', '/reference', '/friction_estimate', '/effort_commands',
            '/plant/friction_truth', '/clock')


def _metadata(bag) -> dict:
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def _bag_counts(bag) -> dict[str, int]:
    return {t['topic_metadata']['name']: t['message_count']
            for t in _metadata(bag)['topics_with_message_count']}


def _record_lockstep(graph, bag, steps, *, stop_signal=signal.SIGINT, scenario='fig3a'):
    graph.mode = 'lockstep'
    graph.start_recorder(bag)
    graph.start_nodes(scenario, steps=steps)
    graph.wait(graph.connected, 60.0, 'the graph and the recorder to connect')
    graph.start_plant()
    graph.wait(lambda: all(graph.count(t) >= steps for t in
                           ('/joint_states', '/friction_estimate', '/effort_commands')),
               120.0, f'{steps} steps in the recorder')
    for name in ('plant', 'reference', 'estimator', 'controller'):
        assert graph.stop(name) == 0, name
    code = graph.stop('recorder', stop_signal)
    return code, graph.guard.output(graph.procs['recorder'])


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('stop_signal', [signal.SIGINT, signal.SIGTERM],
                         ids=['sigint', 'sigterm'])
def test_lockstep_nothing_lost(graph, tmp_path, stop_signal):
    """One state, reference, estimate, command, truth and clock per step; clean close."""
    bag = tmp_path / 'bag'
    code, log = _record_lockstep(graph, bag, STEPS, stop_signal=stop_signal)
    assert code == 0, log
    assert 'closed bag' in log
    counts = _bag_counts(bag)
    # the plant publishes the initial state (step 0) and one state after each command but
    # the last (max_steps ends the run): STEPS states, each answered by one estimate and
    # one command
    for topic in PER_STEP:
        assert counts[topic] == STEPS, (topic, counts)
    meta = _metadata(bag)
    assert meta['message_count'] == sum(counts.values())
    # log times are the recorder's sim time: the run spans (STEPS - 1) steps of 1 ms
    assert meta['starting_time']['nanoseconds_since_epoch'] == 0
    # (the recorder's sim clock may trail the last messages by a few steps)
    assert (STEPS - 50) * 1_000_000 <= meta['duration']['nanoseconds'] < STEPS * 1_000_000
    assert meta['custom_data']['mode'] == 'lockstep'
    logged = dict(re.findall(r'(/[\w/]+) (\d+)', log.split('closed bag', 1)[1]))
    assert {t: int(c) for t, c in logged.items()} == counts
    trace, info = read_trace(bag)
    assert info['rows'] == STEPS and not info['truncated']
    np.testing.assert_array_equal(trace.t, np.arange(STEPS) * 1_000_000 / 1e9)
    # analyze == the offline simulator of the same scenario and duration, to 1e-9
    out = tmp_path / 'analysis'
    proc = subprocess.run(['analyze', str(bag), '--out', str(out), '--quiet', '--csv'],
                          env=graph.env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr
    got = json.loads((out / 'metrics.json').read_text())
    want = _offline_metrics('fig3a', STEPS / 1000.0)
    assert got['source'] == 'bag' and got['mode'] == 'lockstep'
    assert max_metric_diff(got, want) <= 1e-9
    for name in ('tracking.png', 'khat.png', 'effort.png', 'error.png', 'trace.csv'):
        assert (out / name).stat().st_size > 0, name
    print(json.dumps({'signal': signal.Signals(stop_signal).name, 'bag_counts': counts,
                      'max_metric_diff_vs_offline': max_metric_diff(got, want)}))
    # a second, independent reader decodes every message the recorder wrote
    assert mcap_decode_all(bag) == counts
    check_rosbag2_jazzy_metadata(bag)


#: Fields rosbag2 Jazzy (metadata version 9) reads from metadata.yaml.
_JAZZY_KEYS = {'version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
               'topics_with_message_count', 'compression_format', 'compression_mode',
               'relative_file_paths', 'files', 'custom_data', 'ros_distro'}
_QOS_KEYS = {'history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
             'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions'}
_POLICIES = {'history': {'system_default', 'keep_last', 'keep_all', 'unknown'},
             'reliability': {'system_default', 'reliable', 'best_effort', 'unknown',
                             'best_available'},
             'durability': {'system_default', 'transient_local', 'volatile', 'unknown',
                            'best_available'},
             'liveliness': {'system_default', 'automatic', 'manual_by_topic', 'unknown',
                            'best_available'}}


def _installed_hash(msgtype: str) -> str:
    """Return the RIHS01 hash the installed Jazzy interface package ships for a type."""
    import os
    from pathlib import Path
    import sys
    pkg, _, name = msgtype.split('/')
    roots = [Path(sys.prefix)] + [Path(p) for p in
                                  os.environ.get('AMENT_PREFIX_PATH', '').split(':') if p]
    for root in roots:
        f = root / 'share' / pkg / 'msg' / f'{name}.json'
        if f.exists():
            for item in json.loads(f.read_text()).get('type_hashes', []):
                if item.get('type_name') == msgtype:
                    return item['hash_string']
    pytest.fail(f'no installed type description of {msgtype}')


def check_rosbag2_jazzy_metadata(bag) -> None:
    """Check metadata.yaml against what rosbag2 Jazzy's metadata_io reads (version 9)."""
    meta = _metadata(bag)
    assert _JAZZY_KEYS <= set(meta), _JAZZY_KEYS - set(meta)
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert isinstance(meta['custom_data'], dict) and meta['custom_data']   # never null
    assert all(isinstance(v, str) for v in meta['custom_data'].values())
    (f,) = meta['files']
    assert f['path'] == meta['relative_file_paths'][0] and (bag / f['path']).exists()
    assert f['message_count'] == meta['message_count']
    assert f['duration'] == meta['duration'] and f['starting_time'] == meta['starting_time']
    assert meta['message_count'] == sum(t['message_count']
                                        for t in meta['topics_with_message_count'])
    for entry in meta['topics_with_message_count']:
        tm = entry['topic_metadata']
        assert tm['type'].count('/msg/') == 1 and tm['serialization_format'] == 'cdr'
        assert tm['type_description_hash'] == _installed_hash(tm['type']), tm['name']
        assert tm['offered_qos_profiles'], tm['name']
        for qos in tm['offered_qos_profiles']:
            assert set(qos) == _QOS_KEYS
            for key, allowed in _POLICIES.items():
                assert qos[key] in allowed, (tm['name'], key, qos[key])
            for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
                assert set(qos[key]) == {'sec', 'nsec'}
        if tm['name'] != '/diagnostics':     # the run's publishers: reliable, latched
            assert {q['reliability'] for q in tm['offered_qos_profiles']} == {'reliable'}
            assert {q['durability'] for q in tm['offered_qos_profiles']} == {'transient_local'}


def mcap_decode_all(bag) -> dict[str, int]:
    """Decode every message of the bag's mcap file with mcap + mcap-ros2-support."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    decoded: dict[str, int] = {}
    (path,) = bag.glob('*.mcap')
    with open(path, 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, _message, msg in reader.iter_decoded_messages():
            assert channel.message_encoding == 'cdr' and schema.encoding == 'ros2msg'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
            if channel.topic == '/joint_states':
                assert list(msg.name) == ['joint1'] and len(msg.position) == 1
            elif channel.topic in ('/friction_estimate', '/effort_commands'):
                assert len(msg.data) == 1 and msg.layout.dim[0].label == 'joints'
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
    return decoded


def _offline_metrics(scenario: str, duration: float) -> dict:
    from adaptive_friction_ros.core.metrics import compute_metrics
    from adaptive_friction_ros.core.scenarios import load_scenario
    from adaptive_friction_ros.simulator import simulate
    trace = simulate(load_scenario(scenario, duration=duration))
    return json.loads(json.dumps(compute_metrics(trace, source='offline', mode='lockstep')))


def max_metric_diff(got: dict, want: dict) -> float:
    """Largest |difference| over the numeric per-joint metrics (null must match null)."""
    worst = 0.0
    for key in ('duration_s', 'dt_s'):
        worst = max(worst, abs(got[key] - want[key]))
    assert got['joints'] == want['joints']
    for key, values in want.items():
        if not isinstance(values, list) or key == 'joints':
            continue
        assert len(got[key]) == len(values), key
        for a, b in zip(got[key], values):
            if b is None or a is None:
                assert a is None and b is None, (key, a, b)
            else:
                assert math.isfinite(a), (key, a)
                worst = max(worst, abs(a - b))
    return worst


def _sent_counts(log: str) -> dict[str, int]:
    """Parse the ``sent on exit: /topic N, ...`` line every node logs when it exits."""
    lines = [line for line in log.splitlines() if 'sent on exit:' in line]
    assert len(lines) == 1, log[-2000:]
    return {t: int(c) for t, c in re.findall(r'(/[\w/]+) (\d+)', lines[0].split(':', 1)[1])}


@pytest.mark.ros
@pytest.mark.slow
def test_realtime_counts_match_publishers(graph, tmp_path):
    """Realtime, 10 s: the bag holds exactly what the publishers say they sent."""
    import time
    graph.mode = 'realtime'
    bag = tmp_path / 'rt'
    graph.start_recorder(bag)
    graph.start_nodes('fig3a')
    graph.wait(graph.connected, 60.0, 'the graph and the recorder to connect')
    graph.start_plant()
    end = time.monotonic() + 10.0
    graph.wait(lambda: time.monotonic() >= end, 20.0, 'the 10 s run')
    sent: dict[str, int] = {}
    for name in ('plant', 'reference', 'estimator', 'controller'):
        assert graph.stop(name) == 0, name
        for topic, count in _sent_counts(graph.guard.output(graph.procs[name])).items():
            sent[topic] = sent.get(topic, 0) + count
    assert graph.stop('recorder') == 0
    counts = _bag_counts(bag)
    for topic in DATA_TOPICS_RT:
        assert sent[topic] > 2000, (topic, sent)      # ~1 kHz for 10 s on a busy machine
        assert counts[topic] == sent[topic], (topic, counts[topic], sent[topic])
    assert _metadata(bag)['custom_data']['mode'] == 'realtime'
    print(json.dumps({'realtime_sent': sent, 'bag_counts': counts}))
    trace, info = read_trace(bag)
    print(json.dumps({'rows': info['rows'], 'warnings': info['warnings']}))
    assert info['mode'] == 'realtime' and info['rows'] >= sent['/joint_states'] - 100
    assert not np.isnan(trace.xd).any() and not np.isnan(trace.u).any()
    out = tmp_path / 'analysis'
    proc = subprocess.run(['analyze', str(bag), '--out', str(out), '--no-plots', '-q'],
                          env=graph.env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['mode'] == 'realtime' and metrics['source'] == 'bag'
    for key in ('rms_error', 'khat_final', 'kc_final', 'effort_rms'):
        assert metrics[key][0] is not None and math.isfinite(metrics[key][0]), key
    assert metrics['kc_final'] == [50.0]
    assert set(metrics['timing']) >= {'control_rate_hz', 'period_jitter_p99_us',
                                      'latency_p50_us', 'latency_p99_us', 'overruns'}
    print(json.dumps({'realtime_bag_metrics': {k: metrics[k] for k in (
        'rms_error', 'khat_final', 'khat_settling_time_s')}, 'timing': metrics['timing']}))


DATA_TOPICS_RT = ('/joint_states', '/reference', '/friction_estimate', '/effort_commands',
                  '/plant/friction_truth')


@pytest.mark.ros
@pytest.mark.slow
def test_sigkilled_recorder_bag_is_salvaged(graph, tmp_path):
    """A recorder killed with SIGKILL leaves a bag analyze reads up to the last flush."""
    graph.mode = 'lockstep'
    bag = tmp_path / 'killed'
    graph.start_recorder(bag, '-p', 'flush_interval:=0.1')
    graph.start_nodes('fig3a')                 # no max_steps: runs until stopped
    graph.wait(graph.connected, 60.0, 'the graph and the recorder to connect')
    graph.start_plant()
    graph.wait(lambda: graph.count('/effort_commands') >= 3000, 120.0, '3000 steps')
    graph.stop('recorder', signal.SIGKILL)
    assert graph.procs['recorder'].returncode == -signal.SIGKILL
    for name in ('plant', 'reference', 'estimator', 'controller'):
        assert graph.stop(name) == 0, name
    assert not (bag / 'metadata.yaml').exists()
    out = tmp_path / 'analysis'
    proc = subprocess.run(['analyze', str(bag), '--out', str(out), '--no-plots'],
                          env=graph.env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr
    warning = [line for line in proc.stderr.splitlines() if 'analyze: warning:' in line]
    assert len(warning) == 1 and 'truncated' in warning[0], proc.stderr
    metrics = json.loads((out / 'metrics.json').read_text())
    # salvaged: every step up to (about) the last 0.1 s flush, with the run's metadata
    assert metrics['duration_s'] >= 2.0, metrics
    assert metrics['mode'] == 'lockstep'
    assert metrics['steady_state_error'][0] is not None     # square-wave reference known
    want = _offline_metrics('fig3a', metrics['duration_s'])
    assert metrics['khat_final'][0] == pytest.approx(want['khat_final'][0], abs=1e-9)
    print(json.dumps({'salvaged_s': metrics['duration_s'], 'warning': warning[0][:200]}))


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('scenario,duration', [('fig3a', 5.0), ('fig5', 2.0)])
def test_launcher_record_then_analyze_matches(node_env, process_guard, tmp_path, scenario,
                                              duration):
    """``launcher --record``: the bag's analyze metrics equal the launcher's to 1e-9."""
    bag, out = tmp_path / 'bag', tmp_path / 'launcher'
    proc = process_guard.popen(['launcher', '--scenario', scenario, '--mode', 'lockstep',
                                '--duration', f'{duration:g}', '--record', bag, '--out', out,
                                '--no-plots'], env=node_env)
    assert proc.wait(timeout=300) == 0, process_guard.output(proc)[-3000:]
    counts = _bag_counts(bag)
    steps = round(duration * 1000)
    for topic in PER_STEP:
        assert counts[topic] == steps, (topic, counts)
    analysis = tmp_path / 'analysis'
    res = subprocess.run(['analyze', str(bag), '--out', str(analysis), '--no-plots', '-q'],
                         env=node_env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    got = json.loads((analysis / 'metrics.json').read_text())
    want = json.loads((out / 'metrics.json').read_text())
    assert got['scenario'] == want['scenario'] == scenario
    assert got['source'] == 'bag' and want['source'] == 'launcher'
    diff = max_metric_diff(got, want)
    print(json.dumps({'scenario': scenario, 'launcher_vs_analyze_max_diff': diff,
                      'joints': got['joints'], 'bag_counts': counts}))
    assert diff <= 1e-9


@pytest.mark.ros
def test_configured_topics_of_any_type(graph, tmp_path):
    """``topics`` selects what is recorded; a topic of an unknown type is found on the graph."""
    from std_msgs.msg import String
    graph.mode = 'realtime'
    bag = tmp_path / 'chatter'
    graph.start_recorder(bag, '-p', 'topics:=[/joint_states, chatter]')
    pub = graph.node.create_publisher(String, '/chatter', 10)
    graph.wait(lambda: graph._recorder_subscribed('/chatter'), 30.0,
               'the recorder to subscribe /chatter')
    for i in range(25):
        pub.publish(String(data=f'hello {i}'))
    graph.wait(lambda: graph.count('/chatter') == 25, 30.0, '25 /chatter messages')
    assert graph.stop('recorder', signal.SIGTERM) == 0
    meta = _metadata(bag)
    (topic,) = meta['topics_with_message_count']
    assert topic['topic_metadata']['name'] == '/chatter'
    assert topic['topic_metadata']['type'] == 'std_msgs/msg/String'
    assert topic['message_count'] == 25
    assert mcap_decode_all(bag) == {'/chatter': 25}
    from adaptive_friction_ros.bag import iter_decoded
    texts = [m.data for _, m in iter_decoded(bag, '/chatter')]
    assert texts == [f'hello {i}' for i in range(25)]


@pytest.mark.ros
def test_recorder_refuses_a_used_output(graph, tmp_path):
    """An output directory that holds files is refused: one line, exit code 2."""
    busy = tmp_path / 'busy'
    busy.mkdir()
    (busy / 'keep.txt').write_text('do not overwrite\n')
    proc = graph.start_recorder(busy)
    assert proc.wait(timeout=60) == 2
    log = graph.guard.output(proc)
    assert 'Traceback' not in log
    (line,) = [ln for ln in log.splitlines() if 'invalid parameter' in ln]
    assert 'output' in line and 'not empty' in line
    assert sorted(p.name for p in busy.iterdir()) == ['keep.txt']


@pytest.mark.ros
def test_a_parameter_request_left_unanswered_is_sent_again(graph, tmp_path):
    """
    A get_parameters reply that never comes (the service dropped it) is asked for again.

    rmw drops a service's reply when the reply writer has not matched the client's reader
    in time ("failed to send response (timeout)"); the recorder then waited forever and the
    bag never got that node's parameters.  Here a stand-in ``controller`` leaves the first
    request unanswered and answers the second.
    """
    import rclpy
    from rcl_interfaces.srv import GetParameters
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.task import Future
    requests = []
    never = Future()

    async def answer(request, response):
        requests.append(list(request.names))
        if len(requests) == 1:
            await never                     # the first reply is lost
        return response                     # no values: the recorder keeps what it can
    stand_in = rclpy.create_node('controller', context=graph.node.context,
                                 start_parameter_services=False)
    # reentrant: the second request is served while the first one still waits
    stand_in.create_service(GetParameters, '/controller/get_parameters', answer,
                            callback_group=ReentrantCallbackGroup())
    graph.executor.add_node(stand_in)
    try:
        proc = graph.start_recorder(tmp_path / 'bag')
        graph.wait(lambda: len(requests) >= 1, 30.0, 'the first parameter request')
        assert graph.recorder_status.get('metadata_pending') in (None, '4')
        graph.wait(lambda: graph.recorder_status.get('metadata_pending') == '3', 30.0,
                   'the controller section after a second request')
        assert len(requests) == 2 and requests[0] == requests[1]
        assert 'no reply from controller/get_parameters in 2 s; asking again' in \
            graph.guard.output(proc)
        assert graph.stop('recorder') == 0
    finally:
        never.cancel()
        graph.executor.remove_node(stand_in)
        stand_in.destroy_node()
