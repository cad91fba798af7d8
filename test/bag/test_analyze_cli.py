"""``analyze`` on good and bad bags: metrics, figures, CSV, one-line errors, exit codes."""

from __future__ import annotations

import csv
import json
from pathlib import Path
import subprocess
import sys

from adaptive_friction_ros.bag import BagWriter
from afr_testing import source_tree_env
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


def run_analyze(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run ``python -m adaptive_friction_ros.cli.analyze ARGS`` from the source tree."""
    env = source_tree_env()
    return subprocess.run([sys.executable, '-m', 'adaptive_friction_ros.cli.analyze',
                           *map(str, args)], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=REPO)


def assert_one_line_error(proc: subprocess.CompletedProcess, *needles: str) -> None:
    """Exit code 2, one ``analyze: error:`` line on stderr, no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert 'Traceback' not in proc.stderr + proc.stdout
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith('analyze: error:')]
    assert len(errors) == 1, proc.stderr
    for needle in needles:
        assert needle in errors[0], (needle, errors[0])


def test_analyze_writes_metrics_figures_csv(synth_bag, tmp_path):
    bag, rows = synth_bag(400, joints=('shoulder', 'elbow'))
    out = tmp_path / 'out'
    proc = run_analyze(bag, '--out', out, '--csv')
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['source'] == 'bag' and metrics['mode'] == 'lockstep'
    assert metrics['joints'] == ['shoulder', 'elbow']
    assert metrics['duration_s'] == pytest.approx(0.4)
    assert metrics['khat_final'] == pytest.approx(rows[-1]['khat'])
    for name in ('tracking.png', 'khat.png', 'effort.png', 'error.png'):
        assert (out / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n', name
    with open(out / 'trace.csv') as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 400
    assert list(table[0])[:4] == ['t', 'x_shoulder', 'v_shoulder', 'xd_shoulder']
    np.testing.assert_array_equal([float(r['u_elbow']) for r in table],
                                  [r['u'][1] for r in rows])
    assert 'reading' in proc.stderr          # progress is shown


def test_not_a_bag_paths(tmp_path):
    assert_one_line_error(run_analyze(tmp_path / 'missing'), 'no such file')
    (tmp_path / 'notes.txt').write_text('hello\n')
    assert_one_line_error(run_analyze(tmp_path / 'notes.txt'), 'not a rosbag2 bag')
    (tmp_path / 'plain_dir').mkdir()
    assert_one_line_error(run_analyze(tmp_path / 'plain_dir'), 'not a rosbag2 bag')
    junk = tmp_path / 'junk'
    junk.mkdir()
    (junk / 'junk.mcap').write_bytes(b'not an mcap file ' * 50)
    assert_one_line_error(run_analyze(junk), 'junk')
    broken = tmp_path / 'broken'
    broken.mkdir()
    (broken / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2\n')
    assert_one_line_error(run_analyze(broken), 'broken')


def test_empty_bag(tmp_path):
    with BagWriter(tmp_path / 'empty') as w:
        w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    assert_one_line_error(run_analyze(tmp_path / 'empty'), 'no messages')


def test_bag_without_joint_states(synth_bag):
    bag, _ = synth_bag(30, topics=['/clock', '/friction_estimate', '/effort_commands'])
    assert_one_line_error(run_analyze(bag), 'no /joint_states')


def test_truncated_mcap_is_salvaged_with_a_warning(synth_bag, tmp_path):
    bag, _ = synth_bag(3000, chunk_bytes=32 * 1024)
    mcap = bag / f'{bag.name}.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    (bag / 'metadata.yaml').unlink()        # as a killed writer leaves it
    proc = run_analyze(bag, '--out', tmp_path / 'out')
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if 'analyze: warning:' in line]
    assert len(warnings) == 1 and 'truncated' in warnings[0] and 'salvaged' in warnings[0]
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert 1000 < round(metrics['duration_s'] * 1000) < 3000


def test_truncated_before_first_chunk_is_an_error(synth_bag):
    bag, _ = synth_bag(300)
    mcap = bag / f'{bag.name}.mcap'
    mcap.write_bytes(mcap.read_bytes()[:300])
    assert_one_line_error(run_analyze(bag), 'no messages')


def test_unwritable_output_is_an_error(synth_bag, tmp_path):
    bag, _ = synth_bag(50)
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    assert_one_line_error(run_analyze(bag, '--out', blocker / 'sub'))


def test_mcap_file_alone_gives_the_same_metrics(synth_bag, tmp_path):
    """``analyze BAG/BAG.mcap`` (no metadata.yaml) equals ``analyze BAG``."""
    bag, _ = synth_bag(500)
    a = run_analyze(bag, '--out', tmp_path / 'dir', '--no-plots', '-q')
    b = run_analyze(bag / f'{bag.name}.mcap', '--out', tmp_path / 'file', '--no-plots', '-q')
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    assert 'warning' not in b.stderr
    ma = json.loads((tmp_path / 'dir' / 'metrics.json').read_text())
    mb = json.loads((tmp_path / 'file' / 'metrics.json').read_text())
    assert ma == mb
