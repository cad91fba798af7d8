"""
Malformed messages injected into a running graph never reach the actuator (safety).

A separate node (:class:`afr_faults.FaultInjector`) publishes 1000 bad messages of every
kind, spread over the input topics each kind applies to, while the launcher runs fig3a: NaN
or inf values, wrong lengths, unknown joint names, old stamps, wrong array layouts, an
empty trajectory, bytes that do not deserialise.  Every node
counts each one it receives as rejected, with its reason (the "rejected on exit" line of
its log), and keeps its last good input:

* lockstep, in separate processes and composed: the run is bit-identical to ``simulate``
  (the faults change nothing at all);
* realtime, with an effort limit: no non-finite or out-of-limit effort is ever published,
  and khat converges as in a clean run (the tracking figures of both runs are printed: on
  this shared machine they vary with its stalls more than with the faults).
"""

from __future__ import annotations

import json
import math
import threading

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.core.trace import Trace
from adaptive_friction_ros.simulator import simulate
from afr_faults import FaultInjector, rejected_on_exit
import numpy as np
import pytest

ROUNDS = 1000
#: one round (one bad message of every kind: 7) every 20 ms: 350 bad messages a second
#: beside the graph's own ~5000.  Each costs every node that reads it ~0.1 ms of CPU;
#: much faster floods load this 2-core machine enough to delay the loop itself.
ROUND_S = 0.02
#: lockstep's rounds: 1000 in 5 s, so they all land within its 16 s run (12-20 s of wall
#: time here, shorter as lockstep gets faster; at ROUND_S the last rounds raced its end,
#: 1 run of 4).  Lockstep waits for every message, so the flood slows it, never skews it.
LOCKSTEP_ROUND_S = 0.005
#: the input topics of each node (what it must count)
SUBSCRIBED = {'estimator': ('joint_states', 'reference'),
              'controller': ('joint_states', 'reference', 'friction_estimate'),
              'plant': ('effort_commands',)}
LIMIT = 300.0


def _inject_during(launcher, ros_context, mode: str, *args, round_s: float = ROUND_S):
    proc = launcher.start(*args)
    injector = FaultInjector(ros_context, qos_mode=mode)
    errors = []

    def inject() -> None:
        try:
            injector.wait_for_run(states=100, timeout_s=90.0)
            injector.inject(ROUNDS, period_s=round_s)
        except Exception as exc:  # noqa: B902 - reported by the test below
            errors.append(exc)
    thread = threading.Thread(target=inject)
    thread.start()
    code, output = launcher.finish(proc, timeout_s=300.0)
    thread.join(timeout=30.0)
    sent = dict(injector.sent)
    injector.close()
    assert not errors, errors
    assert code == 0, output
    assert 'fault_injector publish(es) on' in output, 'the launcher did not warn'
    return sent, output


def _check_counts(out_dir, sent, *, latest_wins: tuple[str, ...] = ()) -> None:
    """
    Each node counts, by kind and topic, every bad message it received.

    A reader in ``latest_wins`` (realtime: the controller's and the plant's KEEP_LAST 1) is only
    handed the newest message: a bad one replaced by the next before it was taken never
    reached the node, so it counts at most what was sent, and some of every kind.
    """
    for node, topics in SUBSCRIBED.items():
        own = out_dir / 'logs' / f'{node}.log'
        log = own.read_text() if own.exists() else '\n'.join(   # composed: its lines
            line for line in (out_dir / 'logs' / 'container.log').read_text().splitlines()
            if f'[{node}]' in line)
        counted = rejected_on_exit(log)
        want = {key: n for key, n in sent.items() if key[0] in topics}
        assert want and sum(want.values()) >= ROUNDS, want
        if node in latest_wins:
            assert set(counted) == set(want), (node, counted, want)
            assert all(0 < counted[key] <= want[key] for key in want), (node, counted, want)
        else:
            assert counted == want, (node, counted, want)
        assert 'refused to publish' not in log, log[-2000:]


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('graph, duration', [
    ((), 16.0),
    # composed, the streams read by the container's tap: faster, so a longer run keeps
    # the 5 s of injection well inside it
    (('--compose',), 30.0)], ids=['processes', 'composed'])
def test_faults_change_nothing_in_lockstep(launcher, ros_context, tmp_path, graph, duration):
    out = tmp_path / 'out'
    sent, _ = _inject_during(launcher, ros_context, 'lockstep', '--scenario', 'fig3a',
                             '--mode', 'lockstep', '--duration', str(duration), '--out', out,
                             '--no-plots', *graph, round_s=LOCKSTEP_ROUND_S)
    _check_counts(out, sent)
    got = Trace.load(out / 'trace.npz')
    want = simulate(load_scenario('fig3a', duration=duration))
    assert got.n_steps == want.n_steps
    for column in ('u', 'khat', 'x', 'v', 'xd'):
        assert np.array_equal(getattr(got, column), getattr(want, column)), column


@pytest.mark.ros
@pytest.mark.slow
# composed: the nodes hand their own messages over in the process (ros.local_delivery) and
# drop the middleware's copies as echoes; an outside message must still reach each of them
@pytest.mark.parametrize('graph', [(), ('--compose',)], ids=['processes', 'composed'])
def test_faults_never_reach_the_actuator_in_realtime(launcher, ros_context, tmp_path, graph):
    limits = tmp_path / 'limits.yaml'
    limits.write_text(f'plant:\n  ros__parameters:\n    effort_limit: [{LIMIT}]\n'
                      f'controller:\n  ros__parameters:\n    effort_limit: [{LIMIT}]\n')
    # 1000 rounds take 20 s from about 1 s into the run; 28 s leave room for an injector
    # that starts late on a loaded machine (a round sent after the run is counted by no node)
    args = ('--scenario', 'fig3a', '--mode', 'realtime', '--duration', '28', '--params',
            limits, '--no-plots', *graph)
    code, output = launcher.run(*args, '--out', tmp_path / 'clean', timeout_s=300.0)
    assert code == 0, output
    out = tmp_path / 'faulty'
    sent, _ = _inject_during(launcher, ros_context, 'realtime', *args, '--out', out)
    _check_counts(out, sent, latest_wins=('plant', 'controller'))
    trace = Trace.load(out / 'trace.npz')
    assert np.all(np.isfinite(trace.u)) and float(np.max(np.abs(trace.u))) <= LIMIT
    assert np.all(np.isfinite(trace.x)) and np.all(np.isfinite(trace.khat))
    clean = json.loads((tmp_path / 'clean' / 'metrics.json').read_text())
    faulty = json.loads((out / 'metrics.json').read_text())
    for m in (clean, faulty):
        assert abs(m['khat_final'][0] - 50.0) <= 2.5, m
        assert m['khat_settling_time_s'][0] is not None and m['khat_settling_time_s'][0] < 1.0
    # That the faults change nothing is checked to the bit in lockstep (above).  Realtime
    # tracking figures depend on this shared machine's stalls (one 20 ms stall at a
    # saturated switch moves the RMS error by 50 %) and the flood adds CPU load, so they are
    # printed for the record, not asserted; the estimate's convergence is asserted above.
    print(json.dumps({'rms_clean': clean['rms_error'], 'rms_faulty': faulty['rms_error'],
                      'sse_clean': clean['steady_state_error'],
                      'sse_faulty': faulty['steady_state_error'],
                      'timing_clean': clean['timing'], 'timing_faulty': faulty['timing']}))
    assert all(math.isfinite(v) for v in faulty['rms_error'] + clean['rms_error'])
