"""
``launcher --record DIR``: the recorder starts before the run and stops after every node.

The bag must hold the whole lockstep run (its trace equals the launcher's, from step 0)
and be closed cleanly (not truncated), with the recorder's "closed bag" line logged after
the last line of every other node.
"""

from __future__ import annotations

import re

from adaptive_friction_ros.core.trace import Trace
import numpy as np
import pytest

_STAMP = re.compile(r'^\[\w+\] \[(\d+\.\d+)\]')


def _stamps(text: str) -> list[float]:
    return [float(m.group(1)) for m in map(_STAMP.match, text.splitlines()) if m]


@pytest.mark.ros
@pytest.mark.slow
def test_record_holds_the_whole_run(launcher, tmp_path):
    from adaptive_friction_ros.bag import read_trace

    out, bag = tmp_path / 'out', tmp_path / 'bag'
    code, output = launcher.run('--scenario', 'fig3e', '--mode', 'lockstep', '--duration',
                                '1', '--out', out, '--record', bag, '--no-plots')
    assert code == 0, output
    recorded, info = read_trace(bag)
    assert not info['truncated'], info
    ran = Trace.load(out / 'trace.npz')
    assert recorded.n_steps == ran.n_steps == 1000, info
    for column in ('t', 'x', 'v', 'xd', 'khat', 'kc', 'u'):
        assert np.array_equal(getattr(recorded, column), getattr(ran, column)), column
    logs = {p.stem: p.read_text(errors='replace') for p in (out / 'logs').glob('*.log')}
    assert set(logs) == {'recorder', 'plant', 'reference', 'estimator', 'controller'}
    closed = [ln for ln in logs['recorder'].splitlines() if 'closed bag' in ln]
    assert closed, logs['recorder']
    closed_at = _stamps(closed[-1])[0]
    for name, text in logs.items():
        if name != 'recorder' and _stamps(text):
            assert max(_stamps(text)) <= closed_at, f'{name} logged after the bag closed'
