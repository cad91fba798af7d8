"""BagWriter -> read_trace round trips, an independent mcap reader check, and bad input."""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import warnings

from adaptive_friction_ros.bag import (BagError, BagWarning, BagWriter, DEFAULT_TOPICS,
                                       make_qos, read_trace, typestore)
import numpy as np
import pytest
import yaml

HERE = Path(__file__).resolve().parent


def _metadata(bag: Path) -> dict:
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def _installed_hash(msgtype: str) -> str | None:
    """RIHS01 hash of a type from the installed interface JSON (independent of rosbags)."""
    roots = [Path(sys.prefix)] + [Path(p) for p in
                                  os.environ.get('AMENT_PREFIX_PATH', '').split(':') if p]
    pkg, _, name = msgtype.split('/')
    for root in roots:
        f = root / 'share' / pkg / 'msg' / f'{name}.json'
        if f.exists():
            data = json.loads(f.read_text())
            for item in data.get('type_hashes', []):
                if item.get('type_name') == msgtype:
                    return item['hash_string']
    return None


def test_round_trip_metadata(synth_bag):
    steps = 300
    bag, rows = synth_bag(steps, joints=('shoulder', 'elbow'))
    meta = _metadata(bag)
    assert meta['version'] == 9
    assert meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == [f'{bag.name}.mcap']
    assert (bag / f'{bag.name}.mcap').stat().st_size > 0
    per_step = [t for t in DEFAULT_TOPICS if t != '/diagnostics']
    assert meta['message_count'] == steps * len(per_step)
    assert meta['duration']['nanoseconds'] == (steps - 1) * 1_000_000
    assert meta['starting_time']['nanoseconds_since_epoch'] == 0
    assert meta['custom_data']['scenario'] == 'synthetic'
    assert json.loads(meta['custom_data']['joints']) == ['shoulder', 'elbow']
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert set(topics) == set(per_step)
    ts = typestore()
    for name, entry in topics.items():
        tm = entry['topic_metadata']
        assert entry['message_count'] == steps
        assert tm['type'] == DEFAULT_TOPICS[name]
        assert tm['serialization_format'] == 'cdr'
        assert tm['type_description_hash'] == ts.hash_rihs01(tm['type'])
        expected = _installed_hash(tm['type'])
        if expected is not None:   # the Jazzy interface packages' own hash
            assert tm['type_description_hash'] == expected
        (qos,) = tm['offered_qos_profiles']
        assert qos['reliability'] == 'reliable'
        assert qos['durability'] == 'transient_local'
        assert qos['history'] == 'keep_last' and qos['depth'] == 1000


def test_round_trip_trace_values(synth_bag):
    bag, rows = synth_bag(250, joints=('a', 'b'))
    trace, info = read_trace(bag)
    assert info['mode'] == 'lockstep' and not info['truncated']
    assert info['rows'] == 250 and trace.n_steps == 250
    assert trace.joints == ['a', 'b'] and trace.scenario == 'synthetic'
    assert trace.dt == pytest.approx(1e-3, abs=0)
    assert trace.meta['source'] == 'bag'
    for f in ('x', 'v', 'xd', 'khat', 'kc', 'u'):
        expected = np.array([r[f] for r in rows])
        np.testing.assert_array_equal(getattr(trace, f), expected, err_msg=f)
    np.testing.assert_array_equal(trace.t, np.arange(250) * 1_000_000 / 1e9)


@pytest.mark.parametrize('state_order, ref_order', [((2, 0, 1), None), (None, (1, 2, 0)),
                                                    ((2, 0, 1), (2, 1, 0))])
def test_joints_matched_by_name(synth_bag, state_order, ref_order):
    bag, rows = synth_bag(50, joints=('a', 'b', 'c'), state_order=state_order,
                          ref_order=ref_order)
    trace, _ = read_trace(bag)
    assert trace.joints == ['a', 'b', 'c']
    for field in ('x', 'v', 'xd'):
        np.testing.assert_array_equal(getattr(trace, field),
                                      np.array([r[field] for r in rows]), err_msg=field)


def test_independent_mcap_reader_decodes_everything(synth_bag):
    """The mcap + mcap-ros2-support libraries decode every message rosbags wrote."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    steps = 120
    bag, rows = synth_bag(steps, joints=('j1', 'j2'))
    counts: dict[str, int] = {}
    with open(bag / f'{bag.name}.mcap', 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == steps * 6
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == 'ros2msg'
            assert schema.name == DEFAULT_TOPICS[channel.topic]
            assert channel.message_encoding == 'cdr'
            assert 'offered_qos_profiles' in channel.metadata
            k = counts.get(channel.topic, 0)
            counts[channel.topic] = k + 1
            if channel.topic == '/joint_states':
                assert list(decoded.name) == ['j1', 'j2']
                assert list(decoded.position) == rows[k]['x']
                assert decoded.header.stamp.nanosec == k * 1_000_000
            elif channel.topic == '/effort_commands':
                assert list(decoded.data) == rows[k]['u']
                assert decoded.layout.dim[0].label == 'joints'
    assert counts == {t: steps for t in DEFAULT_TOPICS if t != '/diagnostics'}


def test_not_a_bag(tmp_path):
    with pytest.raises(BagError, match='no such file'):
        read_trace(tmp_path / 'missing')
    (tmp_path / 'empty_dir').mkdir()
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        read_trace(tmp_path / 'empty_dir')
    f = tmp_path / 'notes.txt'
    f.write_text('hello\n')
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        read_trace(f)
    junk = tmp_path / 'junk'
    junk.mkdir()
    (junk / 'junk.mcap').write_bytes(b'this is not mcap at all' * 10)
    with pytest.raises(BagError) as exc:
        read_trace(junk)
    assert '\n' not in str(exc.value)


def test_empty_bag(tmp_path):
    with BagWriter(tmp_path / 'empty', custom_data={'scenario': 'x'}) as w:
        w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    with pytest.raises(BagError, match='no messages'):
        read_trace(tmp_path / 'empty')


def test_no_joint_states(synth_bag):
    bag, _ = synth_bag(20, topics=['/friction_estimate', '/effort_commands', '/clock'])
    with pytest.raises(BagError, match='no /joint_states'):
        read_trace(bag)


def test_missing_optional_topics_are_nan(synth_bag):
    bag, rows = synth_bag(30, topics=['/joint_states', '/clock', '/friction_estimate',
                                      '/effort_commands'])
    trace, info = read_trace(bag)
    assert trace.n_steps == 30
    assert np.isnan(trace.kc).all() and np.isnan(trace.xd).all()
    assert any('/reference' in w for w in info['warnings'])


def test_writer_refuses_non_empty_dir(tmp_path):
    out = tmp_path / 'busy'
    out.mkdir()
    (out / 'file').write_text('x')
    with pytest.raises(BagError, match='not empty'):
        BagWriter(out).open()
    (tmp_path / 'free').mkdir()
    with BagWriter(tmp_path / 'free') as w:     # an empty directory is accepted
        w.add_topic('/clock', 'rosgraph_msgs/msg/Clock')


@pytest.mark.parametrize('fraction', [0.5, 0.9])
def test_cut_file_is_salvaged(synth_bag, fraction):
    bag, _ = synth_bag(3000, chunk_bytes=32 * 1024)
    mcap = bag / f'{bag.name}.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(len(data) * fraction)])
    with pytest.warns(BagWarning, match='truncated'):
        trace, info = read_trace(bag)
    assert info['truncated']
    assert 0 < info['rows'] < 3000
    assert info['rows'] > 0.6 * fraction * 3000      # lost at most about one 32 KiB chunk
    np.testing.assert_array_equal(trace.t, np.arange(info['rows']) * 1_000_000 / 1e9)


def test_cut_before_first_chunk(synth_bag):
    bag, _ = synth_bag(300)
    mcap = bag / f'{bag.name}.mcap'
    mcap.write_bytes(mcap.read_bytes()[:200])
    with pytest.raises(BagError, match='no messages'):
        read_trace(bag)


def test_sigkilled_writer_is_salvaged(tmp_path):
    """A writer process SIGKILLed mid-run leaves no metadata.yaml; complete chunks survive."""
    bag = tmp_path / 'killed'
    code = (
        'import sys, time\n'
        f'sys.path[:0] = [{str(HERE)!r}, {str(HERE.parent)!r}]\n'
        'from conftest import synth_messages\n'
        'from adaptive_friction_ros.bag import BagWriter, DEFAULT_TOPICS\n'
        f'w = BagWriter({str(bag)!r}, custom_data={{"scenario": "killed"}},\n'
        '              chunk_bytes=16 * 1024, flush_interval_s=0.05).open()\n'
        'for i, (topic, data, log, _) in enumerate(synth_messages(10**7)):\n'
        '    if not w.has_topic(topic):\n'
        '        w.add_topic(topic, DEFAULT_TOPICS[topic])\n'
        '    w.write(topic, data, log)\n'
        '    if i == 20000:\n'
        '        print("ready", flush=True)\n'
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(HERE.parent.parent)] + [p for p in [os.environ.get('PYTHONPATH')] if p]))
    proc = subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE, env=env,
                            start_new_session=True)
    try:
        assert proc.stdout.readline().strip() == b'ready'
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    assert not (bag / 'metadata.yaml').exists()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        trace, info = read_trace(bag)
    assert info['truncated']
    assert any(issubclass(w.category, BagWarning) for w in caught)
    assert info['custom_data'].get('scenario') == 'killed'   # the early metadata record
    assert info['rows'] >= 20000 // 6 - 200
    np.testing.assert_array_equal(trace.t, np.arange(info['rows']) * 1_000_000 / 1e9)


def test_realtime_alignment(tmp_path):
    """Without /clock each row takes the last message logged before the next state."""
    ts = typestore()
    F64 = ts.types['std_msgs/msg/Float64MultiArray']
    Layout = ts.types['std_msgs/msg/MultiArrayLayout']
    JointState = ts.types['sensor_msgs/msg/JointState']
    Header = ts.types['std_msgs/msg/Header']
    Time = ts.types['builtin_interfaces/msg/Time']
    base = 1_700_000_000_000_000_000
    with BagWriter(tmp_path / 'rt', custom_data={'scenario': 'rt'}) as w:
        for topic in ('/joint_states', '/friction_estimate', '/effort_commands'):
            w.add_topic(topic, DEFAULT_TOPICS[topic], qos=[make_qos()])
        for k in range(10):
            t = base + k * 1_000_000
            js = JointState(header=Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9),
                                          frame_id=''), name=['j'],
                            position=np.array([float(k)]), velocity=np.array([1.0]),
                            effort=np.array([0.0]))
            w.write('/joint_states', ts.serialize_cdr(js, 'sensor_msgs/msg/JointState'), t)
            for topic, val, lag in (('/friction_estimate', 10.0 * k, 200_000),
                                    ('/effort_commands', 100.0 * k, 400_000)):
                if k == 5 and topic == '/effort_commands':
                    continue        # a lost command: the previous one is still in force
                msg = F64(layout=Layout(dim=[], data_offset=0), data=np.array([val]))
                w.write(topic, ts.serialize_cdr(msg, 'std_msgs/msg/Float64MultiArray'),
                        t + lag)
    trace, info = read_trace(tmp_path / 'rt')
    assert info['mode'] == 'realtime' and info['rows'] == 10
    np.testing.assert_array_equal(trace.t, np.arange(10) * 1_000_000 / 1e9)
    np.testing.assert_array_equal(trace.khat[:, 0], 10.0 * np.arange(10))
    np.testing.assert_array_equal(trace.u[:, 0], [0, 100, 200, 300, 400, 400, 600, 700,
                                                  800, 900])


def test_fast_array_decoder_equals_rosbags():
    """The Float64MultiArray fast path decodes exactly what rosbags decodes."""
    from adaptive_friction_ros.bag.decode import f64_array_data as _f64_array_data
    ts = typestore()
    T = ts.types
    for labels in ([], ['joints'], ['a', 'bbbbb'], ['xyz', '', 'joints']):
        for n in range(4):
            dims = [T['std_msgs/msg/MultiArrayDimension'](label=label, size=n, stride=n)
                    for label in labels]
            msg = T['std_msgs/msg/Float64MultiArray'](
                layout=T['std_msgs/msg/MultiArrayLayout'](dim=dims, data_offset=0),
                data=np.arange(n, dtype=float) - 0.25)
            raw = bytes(ts.serialize_cdr(msg, 'std_msgs/msg/Float64MultiArray'))
            np.testing.assert_array_equal(_f64_array_data(raw), msg.data)
            assert _f64_array_data(raw[:-1] if n else raw[:10]) is None
    assert _f64_array_data(b'\x01\x00' + bytes(30)) is None      # big-endian: fall back


def test_wrong_type_on_a_known_topic(tmp_path):
    """A /joint_states of another type is an error; another array type is ignored."""
    ts = typestore()
    with BagWriter(tmp_path / 'wrong') as w:
        w.add_topic('/joint_states', 'rosgraph_msgs/msg/Clock')
        msg = ts.types['rosgraph_msgs/msg/Clock'](
            clock=ts.types['builtin_interfaces/msg/Time'](sec=0, nanosec=0))
        w.write('/joint_states', ts.serialize_cdr(msg, 'rosgraph_msgs/msg/Clock'), 0)
    with pytest.raises(BagError, match='has type rosgraph_msgs/msg/Clock'):
        read_trace(tmp_path / 'wrong')
