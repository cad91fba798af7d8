"""
Realtime smoke test: the wall-clock graph runs, converges and reports its timing.

Loose checks only (the machine is shared; the timing figures belong to
``bench/bench_realtime.py``): metrics.json has the ``timing`` keys with numbers, the
estimate converges to kc, and the trace covers the run.
"""

from __future__ import annotations

import json
import math

from adaptive_friction_ros.core.trace import Trace
import numpy as np
import pytest

TIMING_KEYS = ('control_rate_hz', 'period_jitter_p99_us', 'latency_p50_us', 'latency_p99_us',
               'overruns')


@pytest.mark.ros
@pytest.mark.slow
def test_realtime_fig3a(launcher, tmp_path):
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', 'fig3a', '--mode', 'realtime', '--duration',
                                '4', '--out', out, '--no-plots')
    assert code == 0, output
    assert 'control rate' in output
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['source'] == 'launcher' and metrics['mode'] == 'realtime'
    timing = metrics['timing']
    assert set(TIMING_KEYS) <= set(timing), timing
    for key in TIMING_KEYS:
        assert isinstance(timing[key], (int, float)) and math.isfinite(timing[key]), timing
    assert timing['control_rate_hz'] > 100.0, timing
    assert 0.0 < timing['latency_p50_us'] <= timing['latency_p99_us'], timing
    kc, khat = metrics['kc_final'][0], metrics['khat_final'][0]
    assert abs(khat - kc) <= 0.1 * kc, (khat, kc)
    trace = Trace.load(out / 'trace.npz')
    assert 3.0 < trace.t[-1] < 4.01, trace.t[-1]
    assert np.all(np.diff(trace.t) > 0.0)
