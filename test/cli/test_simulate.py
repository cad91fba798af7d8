"""``simulate`` as users run it: outputs, --no-plots, and one-line errors with exit code 2."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess
import sys

from afr_testing import executable, REPO_ROOT, ros_env, source_tree_env
import numpy as np
import pytest
import yaml

KEYS = {'scenario', 'source', 'mode', 'duration_s', 'dt_s', 'joints', 'rms_error',
        'rms_error_second_half', 'max_abs_error_last_period', 'steady_state_error',
        'khat_final', 'kc_final', 'khat_settling_time_s', 'effort_rms', 'reversals_per_s',
        'friction_reversals_per_s', 'effort_hf_rms'}
DESIGN_NAMES = ['fig2_nocomp', 'fig2_nofriction', 'fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c',
                'fig4e', 'fig5', 'fig5_nocomp', 'fig5_fast', 'fig6', 'fig6_gradient', 'fig8',
                'fig8_gradient', 'fig3a_encoder', 'fig3a_noisy', 'fig3e_noisy',
                'fig5_encoder']


def simulate(*args: str, cwd: Path, exe: list[str] | None = None):
    """Run ``simulate`` (``python -m`` unless ``exe``) and return the completed process."""
    cmd = (exe or [sys.executable, '-m', 'adaptive_friction_ros.cli.simulate']) + list(args)
    return subprocess.run(cmd, cwd=cwd, env=source_tree_env(), capture_output=True, text=True,
                          timeout=300)


def test_writes_metrics_trace_and_figures(tmp_path):
    out = tmp_path / 'run'
    proc = simulate('--scenario', 'fig3a', '--duration', '2', '--out', str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert 'fig3a' in proc.stdout and 'settled' in proc.stdout
    metrics = json.loads((out / 'metrics.json').read_text())
    assert set(metrics) == KEYS
    assert metrics['scenario'] == 'fig3a' and metrics['source'] == 'offline'
    assert metrics['duration_s'] == pytest.approx(2.0) and metrics['dt_s'] == 0.001
    assert metrics['joints'] == ['joint1']
    assert metrics['khat_settling_time_s'][0] < 0.4
    assert metrics['steady_state_error'][0] < 5e-4
    with np.load(out / 'trace.npz') as data:
        for name in ('t', 'x', 'v', 'xd', 'khat', 'kc', 'u'):
            assert data[name].shape[0] == 2000, name
        assert data['khat'][-1, 0] == pytest.approx(50.0, rel=1e-3)
    figures = sorted(out.glob('*.png'))
    assert figures, 'no PNG figures written'
    for fig in figures:
        assert fig.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and fig.stat().st_size > 2000


def test_no_plots_skips_the_figures_and_options_apply(tmp_path):
    out = tmp_path / 'run'
    proc = simulate('--scenario', 'fig3c', '--duration', '0.5', '--dt', '1e-4', '--no-plots',
                    '--set', 'estimator.k=100', '--set', 'estimator.shape=log_sigmoid',
                    '--out', str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ['metrics.json', 'trace.npz']
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['dt_s'] == pytest.approx(1e-4)
    assert metrics['duration_s'] == pytest.approx(0.5)
    with np.load(out / 'trace.npz') as data:
        assert data['t'].shape == (5000,)
        header = json.loads(str(data['header']))
    assert 'log_sigmoid k=100' in header['meta']['estimator']


def test_trace_file_equals_the_in_process_run(tmp_path):
    """The CLI runs the same core closed loop: its trace equals simulate() bit for bit."""
    from adaptive_friction_ros.core.scenarios import load_scenario
    from adaptive_friction_ros.simulator import simulate as run_offline
    from adaptive_friction_ros.core.trace import Trace

    out = tmp_path / 'run'
    proc = simulate('--scenario', 'fig6', '--duration', '0.7', '--no-plots', '--quiet',
                    '--set', 'estimator.memory_filter=true', '--out', str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    saved = Trace.load(out / 'trace.npz')
    here = run_offline(load_scenario('fig6', ['estimator.memory_filter=true'], duration=0.7))
    for name in ('t', 'x', 'v', 'xd', 'khat', 'kc', 'u'):
        assert np.array_equal(getattr(saved, name), getattr(here, name)), name


def test_default_output_directory(tmp_path):
    proc = simulate('--scenario', 'fig2_nocomp', '--duration', '0.2', '--no-plots', '--quiet',
                    cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ''
    assert (tmp_path / 'out' / 'simulate' / 'fig2_nocomp' / 'metrics.json').is_file()


def _assert_one_line_error(proc, *needles: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert 'Traceback' not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith('simulate: error: ')
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


@pytest.mark.parametrize('args,needles', [
    (['--set', 'estimator.bogus=1'], ['estimator.bogus', 'unknown parameter']),
    (['--set', 'robot.k=1'], ['robot', 'unknown section']),
    (['--set', 'estimator.k=abc'], ['estimator.k', 'expected a number']),
    (['--set', 'estimator.k=-5'], ['estimator.k', 'below the range']),
    (['--set', 'estimator.k=nan'], ['estimator.k', 'NaN']),
    (['--set', 'estimator.gain_P=.nan'], ['estimator.gain_P', 'NaN']),
    (['--set', 'estimator.shape=cubic'], ['estimator.shape', 'cubic']),
    (['--set', 'estimator.k'], ['estimator.k', 'node.param=value']),
    (['--set', 'controller.compensate=maybe'], ['controller.compensate']),
    (['--set', 'plant.model=two_link'], ['plant.model', '2 joints']),
    (['--set', 'estimator.law=state_periodic', '--set', 'estimator.position_period=0',
      '--set', 'estimator.position_min=1', '--set', 'estimator.position_max=0'],
     ['estimator.position_max']),
    (['--dt', '0'], ['dt']),
    (['--dt', 'nan'], ['dt']),
    (['--duration', '-1'], ['duration']),
])
def test_bad_overrides(tmp_path, args, needles):
    out = tmp_path / 'never'
    proc = simulate('--scenario', 'fig3a', '--no-plots', '--out', str(out), *args,
                    cwd=tmp_path)
    _assert_one_line_error(proc, *needles)
    assert not out.exists()


def test_unknown_scenario_lists_the_known_ones(tmp_path):
    line = _assert_one_line_error(simulate('--scenario', 'fig99', cwd=tmp_path),
                                  "unknown scenario 'fig99'")
    for name in DESIGN_NAMES:
        assert name in line


def _edited(tmp_path: Path, edit) -> Path:
    raw = yaml.safe_load((REPO_ROOT / 'config' / 'scenarios' / 'fig3a.yaml').read_text())
    # the shipped files name their nodes /**/NAME (any namespace); edit them by NAME
    data = {key.removeprefix('/**/'): value for key, value in raw.items()}
    edit(data)
    path = tmp_path / 'edited.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def _est(data):
    return data['estimator']['ros__parameters']


@pytest.mark.parametrize('edit,needles', [
    (lambda d: _est(d).pop('k'), ['estimator.k', 'missing']),
    (lambda d: _est(d).pop('mu'), ['estimator.mu', 'missing']),
    (lambda d: d['controller']['ros__parameters'].pop('g1'), ['controller.g1', 'missing']),
    (lambda d: _est(d).update(k=[-135.0]), ['estimator.k', 'below the range']),
    (lambda d: d['controller']['ros__parameters'].update(g2=[-20.0]), ['controller.g2']),
    (lambda d: _est(d).update(shape=['cubic']), ['estimator.shape', "'cubic'"]),
    (lambda d: _est(d).update(mu=[math.nan]), ['estimator.mu', 'NaN']),
    (lambda d: d['plant']['ros__parameters'].update(kc=[math.nan]), ['plant.kc', 'NaN']),
])
def test_bad_scenario_file(tmp_path, edit, needles):
    path = _edited(tmp_path, edit)
    proc = simulate('--scenario', str(path), '--no-plots', '--out', str(tmp_path / 'o'),
                    cwd=tmp_path)
    _assert_one_line_error(proc, *needles)


def test_unreadable_scenario_file(tmp_path):
    bad = tmp_path / 'broken.yaml'
    bad.write_text('plant: [unclosed\n')
    _assert_one_line_error(simulate('--scenario', str(bad), cwd=tmp_path), 'broken.yaml')
    _assert_one_line_error(simulate('--scenario', str(tmp_path / 'none.yaml'), cwd=tmp_path),
                           'no such scenario file')


def test_installed_console_script(tmp_path, install_prefix, domain_id):
    """The colcon install's ``simulate`` behaves like ``python -m`` (as ``ros2 run`` runs it)."""
    exe = executable('simulate', install_prefix)
    assert exe.is_file()
    env = ros_env(domain_id, prefix=install_prefix)
    env['MPLBACKEND'] = 'Agg'
    out = tmp_path / 'run'
    proc = subprocess.run([str(exe), '--scenario', 'fig3c', '--duration', '0.5', '--no-plots',
                           '--out', str(out)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / 'metrics.json').read_text())['scenario'] == 'fig3c'
    proc = subprocess.run([str(exe), '--scenario', 'fig99'], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    _assert_one_line_error(proc, 'fig99', 'fig3a')
