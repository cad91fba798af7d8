"""Tests of ``reproduce``: the claims, the report, the README block and bad input."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

from adaptive_friction_ros import claims, reproduction
from afr_testing import offline_run, REPO_ROOT
import pytest


@pytest.fixture(scope='module')
def all_runs():
    """Every scenario of docs/CONTRACTS.md at the default 1 ms step (shared with test/core)."""
    return {name: offline_run(name) for name in reproduction.SCENARIOS}


def _reproduce(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT) + os.pathsep
               + os.environ.get('PYTHONPATH', ''))
    return subprocess.run([sys.executable, '-m', 'adaptive_friction_ros.cli.reproduce', *args],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_every_claim_is_reproduced(all_runs):
    findings = reproduction.judge(all_runs)
    assert len(findings) == len(reproduction.CLAIMS)
    failed = [(c.figure, f.measured) for c, f in findings if f.passed is not True]
    assert not failed


@pytest.mark.slow
def test_readme_results_block_is_current(all_runs):
    table = reproduction.render_table(reproduction.judge(all_runs))
    readme = (REPO_ROOT / 'README.md').read_text()
    start = readme.index(reproduction.README_BEGIN)
    end = readme.index(reproduction.README_END)
    assert table in readme[start:end], 'README results are stale: run `make readme-results`'


def test_claims_cover_every_scenario():
    needed = {n for claim in reproduction.CLAIMS for n in claim.needs}
    assert needed == set(reproduction.SCENARIOS)


def test_a_failing_claim_is_reported_as_not_reproduced():
    runs = reproduction.run_scenarios(['fig4c'])
    # fig4c is judged by the "stays stuck" claim; hold it to the tracking claim instead
    claim = reproduction.Claim('test', 'tracks', '', '', ('fig4c',),
                               claims._tracking('fig4c', 0.4))
    (_, finding), = reproduction.judge(runs, [claim])
    assert finding.passed is False
    assert reproduction.verdict(finding) == 'NOT reproduced'
    assert 't5 never' in finding.measured


def test_table_escapes_pipes_and_marks_missing_runs():
    table = reproduction.render_table(reproduction.judge({}))
    lines = table.splitlines()
    assert len(lines) == 2 + len(reproduction.CLAIMS)
    for line in lines[2:]:
        assert line.replace('\\|', '').count('|') == 7, line
        assert line.endswith('| not run |')


def test_update_readme_replaces_only_the_block():
    text = f'head\n{reproduction.README_BEGIN}\nold\n{reproduction.README_END}\ntail\n'
    new = reproduction.update_readme(text, '| t |', command='reproduce')
    assert new.startswith('head\n') and new.endswith(f'{reproduction.README_END}\ntail\n')
    assert '| t |' in new and 'old' not in new
    with pytest.raises(ValueError):
        reproduction.update_readme('no markers', '| t |', command='reproduce')


def test_cli_subset_writes_report_results_and_figures(tmp_path):
    out = tmp_path / 'rep'
    proc = _reproduce('--scenarios', 'fig3c,fig4c', '--out', str(out), '--quiet',
                      cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert '2 of 2 claims reproduced' in proc.stdout
    report = (out / 'REPORT.md').read_text()
    assert report.count('| reproduced |') == 2
    assert report.count('| not run |') == len(reproduction.CLAIMS) - 2
    assert (out / 'fig3c' / 'metrics.json').is_file()
    assert (out / 'fig3c_vs_fig4c_khat.png').stat().st_size > 10_000
    assert (out / 'results.json').is_file()


@pytest.mark.parametrize('args, needle', [
    (['--scenarios', 'fig3a,nope'], "unknown scenario 'nope'"),
    (['--dt', '-1'], '--dt must be > 0'),
    (['--readme', 'missing.md'], 'no such file'),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, args, needle):
    proc = _reproduce(*args, '--out', str(tmp_path / 'o'), cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert 'Traceback' not in proc.stderr


def test_cli_readme_without_markers_is_refused(tmp_path):
    readme = tmp_path / 'README.md'
    readme.write_text('# no block\n')
    proc = _reproduce('--scenarios', 'fig3c', '--no-plots', '--readme', str(readme),
                      '--out', str(tmp_path / 'o'), cwd=tmp_path)
    assert proc.returncode == 2 and 'reproduce:begin' in proc.stderr
    assert readme.read_text() == '# no block\n'
