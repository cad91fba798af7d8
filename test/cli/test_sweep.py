"""
``sweep`` as users run it: results.csv, summary.json, figures, --random, --jobs, errors.

Every row's metrics are checked against ``simulate`` of the same settings run alone (the
independent scalar path) and ``compute_metrics`` on its trace.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
import subprocess
import sys

from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
from afr_testing import source_tree_env
import pytest


def sweep(*args: str, cwd: Path):
    """Run ``sweep`` with ``python -m`` and return the completed process."""
    cmd = [sys.executable, '-m', 'adaptive_friction_ros.cli.sweep'] + list(args)
    return subprocess.run(cmd, cwd=cwd, env=source_tree_env(), capture_output=True, text=True,
                          timeout=600)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def _close(got: str, expected) -> bool:
    if expected is None:
        return got == ''
    if isinstance(expected, bool):
        return got == str(expected)
    return math.isclose(float(got), float(expected), rel_tol=1e-9, abs_tol=1e-12)


def test_grid_with_batched_and_fallback_runs(tmp_path):
    out = tmp_path / 'out'
    proc = sweep('--scenario', 'fig3c', '--grid', 'estimator.k=50:150:100', '--grid',
                 'plant.sensor_resolution=0,0.00001', '--duration', '1', '--out', str(out),
                 cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert 'sweep 4 runs' in proc.stderr         # the progress
    rows = _rows(out / 'results.csv')
    assert [(r['estimator.k'], r['plant.sensor_resolution']) for r in rows] == \
        [('50.0', '0.0'), ('50.0', '1e-05'), ('150.0', '0.0'), ('150.0', '1e-05')]
    assert [r['engine'] for r in rows] == ['batch', 'simulate', 'batch', 'simulate']
    for row in rows:
        scn = load_scenario('fig3c', [f'estimator.k={row["estimator.k"]}',
                                      f'plant.sensor_resolution={row["plant.sensor_resolution"]}'],
                            duration=1.0)
        metrics = compute_metrics(simulate(scn), source='offline', mode='offline')
        for key, value in metrics.items():
            if key in ('scenario', 'source', 'mode', 'joints'):
                continue
            expected = value[0] if isinstance(value, list) else value
            assert _close(row[key], expected), (key, row[key], expected)
        assert row['converged'] == str(metrics['khat_settling_time_s'][0] is not None)
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['runs'] == 4 and summary['batched'] == 2 and summary['simulated'] == 2
    assert summary['fallback_reasons'] == {'sensor model': 2}
    assert summary['axes'] == {'estimator.k': [50.0, 150.0],
                               'plant.sensor_resolution': [0.0, 1e-05]}
    for name in summary['figures']:
        assert (out / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'settling_time.png' in summary['figures']


def test_random_draws_are_seeded_and_in_range_and_jobs_agree(tmp_path):
    args = ['--scenario', 'fig3a', '--grid', 'estimator.k=20:200:1', '--grid',
            'estimator.shape=exponential,power', '--random', '6', '--seed', '7',
            '--duration', '0.5', '--no-plots']
    first = sweep(*args, '--out', str(tmp_path / 'a'), cwd=tmp_path)
    second = sweep(*args, '--jobs', '2', '--out', str(tmp_path / 'b'), cwd=tmp_path)
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    rows_a = _rows(tmp_path / 'a' / 'results.csv')
    rows_b = _rows(tmp_path / 'b' / 'results.csv')
    assert rows_a == rows_b
    assert len(rows_a) == 6
    assert all(20.0 <= float(r['estimator.k']) <= 200.0 for r in rows_a)
    assert len({r['estimator.k'] for r in rows_a}) == 6        # drawn, not the grid's steps
    assert {r['estimator.shape'] for r in rows_a} <= {'exponential', 'power'}
    other = sweep(*args[:-5], '--seed', '8', '--duration', '0.5', '--no-plots', '--out',
                  str(tmp_path / 'c'), cwd=tmp_path)
    assert other.returncode == 0, other.stderr
    assert [r['estimator.k'] for r in _rows(tmp_path / 'c' / 'results.csv')] != \
        [r['estimator.k'] for r in rows_a]


@pytest.mark.parametrize('grid, words', [
    ('estimator.nope=1,2', 'unknown parameter'),
    ('estimator.k=', 'empty grid'),
    ('estimator.k=300:10:30', 'empty grid'),
    ('estimator.k=-10:100:10', 'estimator.k'),
    ('estimator.k=10:100:0', 'step must be > 0'),
    ('estimator.k=10:100', 'a:b:step'),
    ('estimator.shape=exponential,,power', 'empty value'),
])
def test_bad_grid_is_one_line_and_exit_2(tmp_path, grid, words):
    proc = sweep('--scenario', 'fig3a', '--grid', grid, '--out', str(tmp_path / 'o'),
                 cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('sweep: error: '), proc.stderr
    assert words in lines[0]
    assert not (tmp_path / 'o').exists()


def test_negative_gain_names_the_value(tmp_path):
    proc = sweep('--scenario', 'fig3a', '--grid', 'controller.g1=-100:100:100', '--out',
                 str(tmp_path / 'o'), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1
    assert 'controller.g1' in proc.stderr and '-100' in proc.stderr
