"""
The container's stream tap: the five streams read in the composed process (lockstep).

A StreamLog written to a streams file comes back with every payload and its message info
(round trip; damaged files refused with StreamsError); ``container --observe`` hands the
streams of a running lockstep graph over on ``observer/dump``, each message once, in
publication order, with the writers' sequence numbers; and ``launcher --compose`` in
lockstep reads them from the tap: the graph shows ``observer`` as the streams' reader and
not the launcher's monitor.
(That the trace built from them equals ``simulate`` to the bit is test_lockstep.py's.)
"""

from __future__ import annotations

import signal
import subprocess

from adaptive_friction_ros.launch.observed import StreamLog, TOPICS
from adaptive_friction_ros.launch.stream_tap import (read_streams, StreamsError,
                                                     write_streams)
from adaptive_friction_ros.ros.messages import read_serialized, stamp_to_ns
from afr_graph import GraphProbe
from afr_testing import executable
import numpy as np
import pytest
from sensor_msgs.msg import JointState


def _streams(rng) -> StreamLog:
    log = StreamLog()
    for i, key in enumerate(TOPICS):
        n = i * 3            # the first stream is empty
        for _ in range(n):
            log.add(key, rng.bytes(int(rng.integers(0, 40))), {
                name: int(rng.integers(-2**62, 2**62)) for name in (
                    'publication_sequence_number', 'received_timestamp', 'source_timestamp')})
    return log


def _columns(log: StreamLog) -> dict:
    return {c: getattr(log, c) for c in ('data', 'seq', 'recv', 'sent')}


def test_streams_file_round_trip(tmp_path):
    log = _streams(np.random.default_rng(3))
    log.data['cmd'][1] = b''                              # an empty payload keeps its place
    path = write_streams(tmp_path / 'streams.npz', log)
    assert path.exists() and not (tmp_path / 'streams.npz.tmp').exists()
    assert _columns(read_streams(path)) == _columns(log)


def test_damaged_streams_files_are_refused(tmp_path):
    path = write_streams(tmp_path / 'streams.npz', _streams(np.random.default_rng(4)))
    with pytest.raises(StreamsError, match='no_such'):
        read_streams(tmp_path / 'no_such.npz')
    truncated = tmp_path / 'truncated.npz'
    truncated.write_bytes(path.read_bytes()[:100])
    with pytest.raises(StreamsError, match='truncated'):
        read_streams(truncated)
    arrays = dict(np.load(path))
    arrays['cmd.seq'] = arrays['cmd.seq'][:-1]            # one info value missing
    np.savez(tmp_path / 'unequal.npz', **arrays)
    with pytest.raises(StreamsError, match='unequal length'):
        read_streams(tmp_path / 'unequal.npz')


LOCKSTEP = ('/**:\n  ros__parameters:\n    mode: lockstep\n    use_sim_time: true\n'
            '/**/plant:\n  ros__parameters:\n    autostart: true\n')


@pytest.mark.ros
@pytest.mark.slow
def test_container_hands_over_every_message_of_a_running_lockstep_graph(
        process_guard, node_env, ros_context, tmp_path):
    from std_msgs.msg import Int64MultiArray
    from std_srvs.srv import Trigger
    params = tmp_path / 'lockstep.yaml'
    params.write_text(LOCKSTEP)
    out = tmp_path / 'streams.npz'
    proc = process_guard.popen([str(executable('container')), '--scenario', 'fig3e',
                                '--observe', str(out), '--ros-args', '--params-file',
                                str(params)], env=node_env)
    probe = GraphProbe(ros_context, listen=())
    progress = []
    probe.node.create_subscription(Int64MultiArray, 'observer/progress',
                                   lambda m: progress.append(list(m.data)), 10)
    try:
        probe.wait(lambda: progress and min(progress[-1]) > 500, 60.0,
                   f'no progress from the tap: {progress[-1:]}')
        seen = progress[-1]
        answer = probe.call(Trigger, 'observer/dump', Trigger.Request())
        assert answer.success and answer.message == str(out), answer
    finally:
        probe.close()
    proc.send_signal(signal.SIGINT)
    try:
        assert proc.wait(timeout=20) == 0, process_guard.output(proc)
    except subprocess.TimeoutExpired:
        pytest.fail('the container did not stop on SIGINT')
    log = read_streams(out)
    data = log.data
    for i, key in enumerate(TOPICS):
        assert len(data[key]) >= seen[i], key             # everything counted is there
        # each message once, in publication order: the writer's numbers 1, 2, 3, ...
        assert log.seq[key] == list(range(1, len(data[key]) + 1)), key
        assert np.all(np.diff(log.recv[key]) >= 0), key
    stamps = [stamp_to_ns(read_serialized(d, JointState).header.stamp) for d in data['state']]
    assert np.array_equal(np.diff(stamps), np.full(len(stamps) - 1, 1_000_000))
    # one command per state, answered before the next step (lockstep)
    assert len(data['state']) - 1 <= len(data['cmd']) <= len(data['state'])


@pytest.mark.ros
@pytest.mark.slow
def test_composed_lockstep_launcher_reads_the_streams_from_the_tap(launcher, ros_context,
                                                                   tmp_path):
    proc = launcher.start('--scenario', 'fig3e', '--mode', 'lockstep', '--compose',
                          '--duration', '600', '--no-plots', '--out', tmp_path / 'out')
    probe = GraphProbe(ros_context, listen=())

    def readers(topic: str) -> set[str]:
        return {i.node_name for i in probe.node.get_subscriptions_info_by_topic(topic)}
    try:
        probe.wait(lambda: all('observer' in readers(TOPICS[k][0]) for k in TOPICS) and
                   'launcher_monitor' in {n for n, _ in
                                          probe.node.get_node_names_and_namespaces()},
                   60.0, f'the tap is not reading: {readers("/joint_states")}')
        for key in TOPICS:
            assert 'launcher_monitor' not in readers(TOPICS[key][0]), key
        assert 'launcher_monitor' in readers('observer/progress')
    finally:
        probe.close()
    proc.send_signal(signal.SIGINT)
    code, output = launcher.finish(proc, timeout_s=60.0)
    assert code == 130 and 'interrupted' in output, output
