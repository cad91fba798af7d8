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
@pytest.mark.parametrize('graph', [(), ('--compose',), ('--compose', '--no-local-delivery'),
                                   ('--params', 'TIMER')],
                         ids=['processes', 'composed', 'composed-middleware', 'timer-trigger'])
def test_realtime_fig3a(launcher, tmp_path, graph):
    out = tmp_path / 'out'
    if graph == ('--params', 'TIMER'):
        timer = tmp_path / 'timer.yaml'
        timer.write_text('controller:\n  ros__parameters:\n    trigger: timer\n')
        graph = ('--params', str(timer))
    code, output = launcher.run('--scenario', 'fig3a', '--mode', 'realtime', '--duration',
                                '4', '--out', out, '--no-plots', *graph)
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
    # graph.json: each process's CPU share and every node's last /diagnostics
    graph_info = json.loads((out / 'graph.json').read_text())
    assert graph_info['compose'] == ('--compose' in graph)
    # composed realtime: the nodes hand their messages over in the process unless told not
    assert graph_info['local_delivery'] == ('--compose' in graph
                                            and '--no-local-delivery' not in graph)
    assert 0.0 < graph_info['graph_cpu_share'] < 8.0, graph_info
    nodes = graph_info['diagnostics']
    assert set(nodes) == {f'/{n}: loop' for n in ('plant', 'reference', 'estimator',
                                                  'controller')}, nodes
    for name, values in nodes.items():
        cost = float(values['cycle_cost_p50_us'])
        assert 0.0 < cost <= float(values['cycle_cost_p99_us']), (name, values)
    print(f'\nrealtime fig3a {graph}: {timing}, cpu {graph_info["cpu_share"]}')


@pytest.mark.ros
@pytest.mark.slow
def test_realtime_encoder_samples_whole_periods_and_converges_like_lockstep(launcher, tmp_path):
    """
    fig3a_encoder in realtime: every state whole periods after the last, khat within 5 %.

    The timer's uneven steps (one of 30 us after a late cycle) made the finite-difference
    velocity's quantum resolution / 30 us = 0.33 m/s, and khat ended 10 % low (45 against
    lockstep's 50.3); the sensed plant now steps whole periods, as a drive samples.  (Most
    steps are one period; a stall is one step of several.)
    """
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', 'fig3a_encoder', '--mode', 'realtime',
                                '--duration', '8', '--compose', '--out', out, '--no-plots')
    assert code == 0, output
    trace = Trace.load(out / 'trace.npz')
    steps = np.diff(trace.t) / 1e-3
    assert steps.size > 1000 and np.all(steps >= 0.999999), steps.min()
    assert np.max(np.abs(steps - np.round(steps))) < 1e-6, steps
    assert np.mean(np.round(steps) == 1.0) > 0.5, np.bincount(np.round(steps).astype(int))
    metrics = json.loads((out / 'metrics.json').read_text())
    assert abs(metrics['khat_final'][0] - 50.0) <= 2.5, metrics['khat_final']
    print(f'\nrealtime fig3a_encoder: khat {metrics["khat_final"]}, '
          f't5 {metrics["khat_settling_time_s"]}, timing {metrics["timing"]}')


@pytest.mark.ros
@pytest.mark.slow
def test_realtime_on_the_mujoco_plant_converges(launcher, tmp_path):
    """The MuJoCo slider in realtime (each elapsed interval stepped): khat reaches 50."""
    out = tmp_path / 'out'
    code, output = launcher.run('--scenario', 'fig3a_mujoco', '--mode', 'realtime',
                                '--duration', '4', '--compose', '--out', out, '--no-plots')
    assert code == 0, output
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['kc_final'] == [50.0]      # the MJCF's frictionloss, from friction_truth
    assert abs(metrics['khat_final'][0] - 50.0) <= 0.1 * 50.0, metrics['khat_final']
    assert metrics['timing']['control_rate_hz'] > 100.0, metrics['timing']
