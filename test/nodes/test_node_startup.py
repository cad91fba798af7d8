"""
Nodes refuse invalid start-up parameters with one line and exit code 2.

Covers the core validation (range, type, choice of a section parameter) and the
descriptor checks of rclpy (the plant's integer range of ``max_steps``).
"""

from __future__ import annotations

import subprocess

from afr_testing import executable
import pytest


@pytest.mark.ros
@pytest.mark.parametrize('node, param, words', [
    ('estimator', 'k:=[-1.0]', ['estimator.k', 'below the range']),
    ('controller', 'g1:=[abc]', ['controller.g1', 'expected a number']),
    ('plant', 'mode:=fast', ['mode', 'realtime, lockstep']),
    ('plant', 'max_steps:=-3', ['plant.max_steps', 'below the range']),
    ('reference', 'shape:=[zigzag]', ['reference.shape', 'zigzag']),
])
def test_invalid_start_parameter(process_guard, node_env, node, param, words):
    proc = process_guard.popen([executable(node), '--ros-args', '-p', param], env=node_env)
    try:
        code = proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{node} kept running with {param}:\n{process_guard.output(proc)}')
    output = process_guard.output(proc)
    assert code == 2, output
    errors = [ln for ln in output.splitlines() if ln.startswith('error: ')]
    assert len(errors) == 1, output
    assert 'Traceback' not in output, output
    for word in words:
        assert word in errors[0], (word, errors[0])
