"""
The launcher stops every node it started, whatever ends the run.

Three endings: the normal end of a run, SIGINT (Ctrl-C) to the launcher mid-run, and a
child node killed with SIGKILL mid-run (the launcher then exits non-zero naming the node).
Every process started carries the process guard's tag, so leftovers are found in /proc.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from afr_testing import node_pids, tagged_pids, wait_for
import pytest

CHILDREN = ('plant', 'reference', 'estimator', 'controller')


def _children(tag: str) -> dict[str, int]:
    """Return node name -> pid of the tagged processes running an installed node."""
    return node_pids(tag, CHILDREN)


def _start_realtime(launcher, tmp_path, *extra: str):
    proc = launcher.start('--scenario', 'fig3a', '--mode', 'realtime', '--duration', '60',
                          '--out', tmp_path / 'out', '--no-plots', *extra)

    def running() -> bool:
        assert proc.poll() is None, launcher.guard.output(proc)
        return '[launcher] running' in launcher.guard.output(proc)
    assert wait_for(running, timeout_s=90.0, interval_s=0.1), launcher.guard.output(proc)
    children = _children(launcher.guard.tag)
    assert set(children) == set(CHILDREN), children
    return proc, children


def _assert_nothing_left(launcher, proc) -> None:
    assert 'did not stop in time' not in launcher.guard.output(proc), \
        launcher.guard.output(proc)
    left = [p for p in tagged_pids(launcher.guard.tag) if p != proc.pid]
    assert not left, f'processes left after the launcher ended: {left}'


@pytest.mark.ros
def test_normal_end_leaves_nothing(launcher, tmp_path):
    code, output = launcher.run('--scenario', 'fig3e', '--mode', 'lockstep', '--duration',
                                '0.5', '--out', tmp_path / 'out', '--no-plots')
    assert code == 0, output
    _assert_nothing_left(launcher, launcher.guard.procs[-1])
    logs = tmp_path / 'out' / 'logs'
    assert sorted(p.stem for p in logs.glob('*.log')) == sorted(CHILDREN)


@pytest.mark.ros
@pytest.mark.slow
def test_sigint_mid_run_stops_every_node(launcher, tmp_path):
    proc, children = _start_realtime(launcher, tmp_path, '--rt-priority', '5')
    refused = 'SCHED_FIFO priority 5 refused' in launcher.guard.output(proc)
    # whether this machine grants SCHED_FIFO is asked independently of the launcher
    allowed = subprocess.run([sys.executable, '-c', 'import os; os.sched_setscheduler(0, '
                              'os.SCHED_FIFO, os.sched_param(1))'], capture_output=True,
                             timeout=60).returncode == 0
    assert refused != allowed, (refused, allowed, launcher.guard.output(proc)[-2000:])
    if allowed:
        for name, pid in children.items():
            assert os.sched_getscheduler(pid) == os.SCHED_FIFO, name
            assert os.sched_getparam(pid).sched_priority == 5, name
    proc.send_signal(signal.SIGINT)
    code, output = launcher.finish(proc, timeout_s=60.0)
    assert code == 130, output
    assert 'interrupted' in output
    _assert_nothing_left(launcher, proc)


@pytest.mark.ros
@pytest.mark.slow
def test_killed_child_ends_the_run(launcher, tmp_path):
    proc, children = _start_realtime(launcher, tmp_path)
    os.kill(children['estimator'], signal.SIGKILL)
    code, output = launcher.finish(proc, timeout_s=60.0)
    assert code == 1, output
    assert "node 'estimator' died" in output, output
    assert 'exit code -9' in output, output
    _assert_nothing_left(launcher, proc)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('node', ['controller', 'estimator', 'plant'])
def test_restart_brings_a_killed_node_back_and_the_run_completes(launcher, tmp_path, node):
    import json
    out = tmp_path / 'out'
    proc = launcher.start('--scenario', 'fig3a', '--mode', 'realtime', '--duration', '8',
                          '--restart', '1', '--out', out, '--no-plots')
    assert wait_for(lambda: '[launcher] running' in launcher.guard.output(proc)
                    or proc.poll() is not None, timeout_s=90.0, interval_s=0.1)
    assert proc.poll() is None, launcher.guard.output(proc)
    wait_for(lambda: proc.poll() is not None, timeout_s=2.0)     # let khat converge first
    children = _children(launcher.guard.tag)
    os.kill(children[node], signal.SIGKILL)
    code, output = launcher.finish(proc, timeout_s=120.0)
    assert code == 0, output
    assert f'restarting {node} (1 of 1)' in output and f"node '{node}' died" in output, output
    metrics = json.loads((out / 'metrics.json').read_text())
    assert abs(metrics['khat_final'][0] - 50.0) <= 2.5, metrics['khat_final']
    _assert_nothing_left(launcher, proc)


@pytest.mark.ros
def test_restart_needs_realtime(launcher, tmp_path):
    code, output = launcher.run('--scenario', 'fig3a', '--restart', '1', '--out', tmp_path,
                                timeout_s=60.0)
    assert code == 2, output
    assert '--restart needs --mode realtime' in output, output
