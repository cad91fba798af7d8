"""
The launcher's command line: useful help, one-line errors with exit code 2.

No node is started: bad input is refused before anything runs.
"""

from __future__ import annotations

import subprocess

from afr_testing import executable, ros_env
import pytest


def _run(domain_id, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(executable('launcher')), *args], env=ros_env(domain_id),
                          capture_output=True, text=True, timeout=60)


@pytest.fixture
def cli(install_prefix, domain_id):
    """Return a runner of ``launcher ARGS`` from the install."""
    return lambda *args: _run(domain_id, *args)


def test_help_lists_the_options(cli):
    out = cli('--help')
    assert out.returncode == 0, out.stderr
    for option in ('--scenario', '--mode', 'realtime', 'lockstep', '--duration', '--params',
                   '--out', '--record', 'Exit codes'):
        assert option in out.stdout, option


@pytest.mark.parametrize('args, words', [
    (['--scenario', 'no_such_scenario'], ["unknown scenario 'no_such_scenario'", 'fig3e']),
    (['--scenario', 'fig3e', '--duration', 'abc'], ['--duration', 'abc']),
    (['--scenario', 'fig3e', '--duration', '-1'], ['--duration', 'positive']),
    (['--scenario', 'fig3e', '--duration', '0'], ['--duration', 'positive']),
    (['--scenario', 'fig3e', '--mode', 'fast'], ['--mode', 'fast']),
    (['--mode', 'lockstep'], ['--scenario']),
])
def test_bad_input_is_one_line_exit_2(cli, args, words):
    out = cli(*args)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith('launcher: error: '), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert not out.stdout.strip()


def test_out_of_range_params_file_is_refused(cli, tmp_path):
    extra = tmp_path / 'bad.yaml'
    extra.write_text('estimator:\n  ros__parameters:\n    k: [-3.0]\n')
    out = cli('--scenario', 'fig3e', '--params', str(extra))
    assert out.returncode == 2, out.stdout + out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'estimator.k' in lines[0], out.stderr


@pytest.mark.ros
def test_compose_with_restart_is_refused(launcher, tmp_path):
    code, output = launcher.run('--scenario', 'fig3a', '--mode', 'realtime', '--compose',
                                '--restart', '1', '--out', tmp_path / 'out', '--no-plots')
    assert code == 2, output
    assert '--restart' in output and '--compose' in output, output
