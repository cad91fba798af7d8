"""
Dead nodes never leave an effort applied; switches and resets are no effort step (safety).

The graph is started node by node in realtime as a user does (fig3a), and the test's probe
watches it from the outside:

* the plant is killed: the controller's commands become exactly zero within its
  ``state_timeout`` (plus a period and the scheduling slack of this shared machine), stay
  zero, and /diagnostics says STALE; the plant restarted, control resumes and the estimate
  is kept (not reset to 0);
* the controller is killed: the plant applies exactly zero effort (the effort field of
  /joint_states) within its ``command_timeout``;
* ``controller/enable_compensation`` and ``estimator/reset`` move the effort in small steps
  (ramps), not in one jump of khat.

The timing figures are printed as JSON for the record; the asserts leave 0.25 s of slack
for scheduling, so they fail on a watchdog that does not trip, not on a busy machine.
"""

from __future__ import annotations

import json
import re
import signal
import time

from adaptive_friction_ros.ros.loop_node import REJECT_LOG_INTERVAL_S
from afr_graph import GraphProbe
from afr_testing import executable, node_names, REPO_ROOT
import pytest

SCENARIO = REPO_ROOT / 'config' / 'scenarios' / 'fig3a.yaml'
TIMEOUT_S = 0.05          # the nodes' defaults (state_timeout, command_timeout)
SLACK_S = 0.25


class Run:
    """The four nodes (realtime) and a probe that records commands and states with times."""

    def __init__(self, guard, env, context, listen: tuple[str, ...]) -> None:
        self.guard, self.env = guard, env
        self.procs = {}
        # a Python probe keeps up with two 1 kHz topics, not with four
        self.probe = GraphProbe(context, listen=listen + ('diagnostics',))

    @property
    def cmds(self) -> list[float]:
        return [c[0] for c in self.probe.commands]

    @property
    def cmd_times(self) -> list[float]:
        return self.probe.command_times

    @property
    def efforts(self) -> list[float]:
        return [m.effort[0] for m in self.probe.states]

    @property
    def state_times(self) -> list[float]:
        return self.probe.state_times

    @property
    def state_stamps(self) -> list[int]:
        return [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                for m in self.probe.states]

    def start(self, name: str, *extra: str):
        self.procs[name] = self.guard.popen([executable(name), '--ros-args', '--params-file',
                                             SCENARIO, *extra], env=self.env)
        return self.procs[name]

    def wait(self, condition, timeout_s: float = 60.0, what: str = '') -> None:
        logs = {n: self.guard.output(p)[-800:] for n, p in self.procs.items()}
        self.probe.wait(condition, timeout_s, f'{what}; logs: {logs}')

    def up(self, *names: str) -> None:
        self.wait(lambda: {f'/{n}' for n in names} <= node_names(self.probe.node), 60.0,
                  f'{names} did not come up')

    def subscribed(self, topic: str, node: str) -> bool:
        """Return whether ``node`` subscribes ``topic`` (seen by the probe)."""
        return any(i.node_name == node
                   for i in self.probe.node.get_subscriptions_info_by_topic(topic))

    def kill(self, name: str) -> float:
        self.guard.stop(self.procs.pop(name), sig=signal.SIGKILL)
        return time.monotonic()

    def close(self) -> None:
        self.probe.close()
        for name, proc in list(self.procs.items()):
            assert self.guard.stop(proc, timeout_s=15.0) == 0, (name,
                                                                self.guard.output(proc))


@pytest.fixture
def run(request, process_guard, node_env, ros_context):
    listen = getattr(request, 'param', ('friction_estimate', 'effort_commands'))
    graph = Run(process_guard, node_env, ros_context, listen)
    try:
        yield graph
    finally:
        graph.close()


def _estimates(run) -> list[list[float]]:
    return run.probe.estimates


def _zero_from(values: list[float]) -> int:
    """Return the index from which every value is exactly 0 (fail if the last is not)."""
    assert values and values[-1] == 0.0, values[-10:]
    last_nonzero = max((i for i, v in enumerate(values) if v != 0.0), default=-1)
    return last_nonzero + 1


def _converged(run):
    return lambda: len(run.probe.estimates) > 500 and abs(run.probe.estimates[-1][0] - 50.0) < 1.0


def _warned_ns(log: str, node: str, after_ns: int, *, last: bool = False) -> int | None:
    """Return the ROS log stamp (ns) of ``node``'s first (or last) "no fresh" warning after."""
    stamps = [int(sec) * 1_000_000_000 + int(nsec.ljust(9, '0')[:9]) for sec, nsec in
              re.findall(rf'\[WARN\] \[(\d+)\.(\d+)\] \[{node}\]: no fresh', log)]
    stamps = [stamp for stamp in stamps if stamp > after_ns]
    if not stamps:
        return None
    return stamps[-1] if last else stamps[0]


def _kill_until_zero(run, name: str, values, times, stamps=None, warner=None) -> float:
    """
    Kill node ``name``; return the time from the kill to the first of the zeros that last.

    ``values()``/``times()`` are the effort stream the probe watches and its arrival times;
    the effort must end exactly zero and stay so (150 messages).  With ``stamps()`` (the
    messages' header stamps, ns of the system clock) the time is that of the plant: a
    state's effort is the effort applied over the step that ends at its stamp, so the zero
    began at the stamp of the last non-zero state, not when a busy Python probe got round to
    reading it, nor when the plant's publisher got its first zero out.  (Fast DDS has held a
    publisher for whole seconds after a reader's SIGKILL, bench/bench_peer_kill.py; the
    plant then steps over the held-up time with the command it picks after it: zero, once
    the last command is older than command_timeout.)  Commands carry no
    stamp: with ``warner`` (the node that must zero them) the time is that of its "no fresh
    ... zero effort" warning in its log (the line's ROS time stamp), for the same reason.
    """
    values()   # the stream is live
    if warner is not None:
        # the node logs one watchdog line per REJECT_LOG_INTERVAL_S (a start-up trip, before
        # every input had come, may have taken the current one): kill once it is over
        run.wait(lambda: time.time_ns() - (_warned_ns(run.guard.output(run.procs[warner]),
                                                      warner, 0, last=True) or 0)
                 > (REJECT_LOG_INTERVAL_S + 0.5) * 1e9, 20.0, 'the log interval')
    killed_wall_ns = time.time_ns()
    killed = run.kill(name)
    n = len(values())
    run.wait(lambda: len(values()) > n + 150 and not any(values()[-150:]), 20.0,
             f'no lasting zero effort without the {name}')
    first_zero = n + _zero_from(values()[n:])
    if stamps is not None:
        tripped = (stamps()[first_zero - 1] - killed_wall_ns) * 1e-9
    elif warner is not None:
        warned = _warned_ns(run.guard.output(run.procs[warner]), warner, killed_wall_ns)
        assert warned is not None, run.guard.output(run.procs[warner])[-2000:]
        tripped = (warned - killed_wall_ns) * 1e-9
    else:
        tripped = times()[first_zero] - killed
    # the last non-zero values after the kill, with their times from it (s)
    since = ([(st - killed_wall_ns) * 1e-9 for st in stamps()] if stamps else
             [t - killed for t in times()])
    assert tripped <= TIMEOUT_S + 0.001 + SLACK_S, (tripped, [
        (round(t, 4), v) for t, v in zip(since[n:], values()[n:]) if v != 0.0][-5:])
    return tripped


@pytest.mark.ros
@pytest.mark.slow
def test_plant_killed_then_restarted(run):
    for name in ('controller', 'estimator', 'reference', 'plant'):
        run.start(name)
    run.up('controller', 'estimator', 'reference', 'plant')
    run.wait(_converged(run), 60.0, 'khat did not converge to kc = 50')
    run.wait(lambda: any(abs(c) > 1.0 for c in run.cmds[-50:]), 10.0, 'no effort')
    # from the kill (the plant's last state was sent before it) to the first zero received
    tripped = _kill_until_zero(run, 'plant', lambda: run.cmds, lambda: run.cmd_times,
                               warner='controller')
    from diagnostic_msgs.msg import DiagnosticStatus
    run.wait(lambda: run.probe.diagnostics.get('/controller')
             and run.probe.diagnostics['/controller'][-1][2] == DiagnosticStatus.STALE, 5.0,
             'no STALE report')
    khat_before = _estimates(run)[-1][0]
    n_est = len(_estimates(run))
    run.start('plant')
    n_cmd = len(run.cmds)
    run.wait(lambda: any(c != 0.0 for c in run.cmds[n_cmd:]), 60.0, 'control did not resume')
    run.wait(lambda: len(_estimates(run)) > n_est + 20, 10.0, 'no estimates after restart')
    resumed = [k[0] for k in _estimates(run)[n_est:n_est + 20]]
    assert min(resumed) >= 0.9 * khat_before, (khat_before, resumed)
    print(json.dumps({'plant_killed_to_zero_effort_s': tripped, 'khat_kept': resumed[0]}))


@pytest.mark.ros
@pytest.mark.slow
# In session 5 this took 1.0-2.0 s in 2 of 3 full runs (0.05 s alone): the plant, behind its
# input, worked through a KEEP_LAST 1000 queue of the dead controller's commands, each one
# "fresh" to the watchdog on arrival.  The realtime plant now reads them latest-wins.
@pytest.mark.parametrize('run', [('joint_states',)], indirect=True)
def test_controller_killed_plant_applies_zero(run):
    for name in ('controller', 'estimator', 'reference', 'plant'):
        run.start(name)
    run.up('controller', 'estimator', 'reference', 'plant')
    run.wait(lambda: len(run.efforts) > 2000, 60.0, 'the loop did not run')
    run.wait(lambda: any(abs(e) > 1.0 for e in run.efforts[-50:]), 10.0, 'no applied effort')
    tripped = _kill_until_zero(run, 'controller', lambda: run.efforts, lambda: run.state_times,
                               lambda: run.state_stamps)
    print(json.dumps({'controller_killed_to_zero_effort_s': tripped}))


@pytest.mark.ros
@pytest.mark.slow
def test_compensation_switch_and_reset_ramp(run):
    """Constant inputs from the probe, so every change of the command is the switch's."""
    from std_srvs.srv import SetBool, Trigger
    # inputs sent once and held: the controller commands on its own cycle (trigger timer)
    run.start('controller', '-p', 'state_timeout:=0.0', '-p', 'trigger:=timer',
              '-r', 'friction_estimate:=/test/khat')
    from std_msgs.msg import Float64MultiArray
    probe = run.probe
    khat_pub = probe.node.create_publisher(Float64MultiArray, '/test/khat', 10)
    run.wait(lambda: run.subscribed('/test/khat', 'controller')
             and run.subscribed('/joint_states', 'controller')
             and run.subscribed('/reference', 'controller'), 60.0, 'controller not up')

    def inputs() -> bool:   # until the controller has matched the probe and computed
        probe.publish_state(1_000_000, [0.0], [0.5], [0.0])          # moving: s = +1
        probe.publish_reference(1_000_000, [0.0], [0.0], [0.0])
        probe.publish_array(khat_pub, [50.0])
        return bool(run.cmds) and run.cmds[-1] == 40.0
    run.wait(inputs, 20.0, 'u = 50 - 20 * 0.5')
    # from the last command seen at 40: the first ramped one may be the next to arrive
    n = len(run.cmds) - 1
    assert run.cmds[n] == 40.0
    assert probe.call(SetBool, '/controller/enable_compensation',
                      SetBool.Request(data=False)).success
    run.wait(lambda: run.cmds[-1] == -10.0, 10.0, 'compensation did not go off')
    steps = [abs(b - a) for a, b in zip(run.cmds[n:], run.cmds[n + 1:])]
    # 50 N over compensation_ramp = 0.05 s at 1 kHz: 1 N per command, never one 50 N jump
    assert max(steps) <= 1.0 + 1e-9 and sum(steps) == pytest.approx(50.0), max(steps)
    # the estimator: converged on constant motion, then reset
    run.start('estimator', '-p', 'khat_initial:=[0.0]')
    run.wait(lambda: run.subscribed('/joint_states', 'estimator'), 60.0, 'estimator not up')
    stamp = 2_000_000

    def feed(count: int) -> None:
        nonlocal stamp
        for _ in range(count):
            stamp += 1_000_000
            probe.publish_state(stamp, [0.0], [0.5], [50.0])
            probe.spin(0.001)

    run.wait(lambda: feed(1) or len(probe.estimates) > 0, 20.0, 'no estimate')
    feed(400)
    run.wait(lambda: len(probe.estimates) >= 400, 20.0, 'estimates')
    assert abs(probe.estimates[-1][0] - 50.0) < 0.5
    m = len(probe.estimates)
    assert probe.call(Trigger, '/estimator/reset', Trigger.Request()).success
    feed(100)
    run.wait(lambda: len(probe.estimates) >= m + 100, 20.0, 'estimates after reset')
    after = [k[0] for k in probe.estimates[m - 1:]]
    jumps = [abs(b - a) for a, b in zip(after, after[1:])]
    assert min(after) < 49.0, 'the reset did nothing'
    assert max(jumps) < 5.0, max(jumps)     # without the ramp: one jump of ~50
    print(json.dumps({'compensation_step_max_n': max(steps), 'reset_step_max_n': max(jumps)}))


@pytest.mark.ros
@pytest.mark.slow
def test_an_estimate_pinned_at_khat_max_is_an_error(run):
    """khat_max = 30 < kc: the estimate sits at the bound; after pinned_timeout: ERROR."""
    from diagnostic_msgs.msg import DiagnosticStatus
    run.start('estimator', '-p', 'khat_max:=[30.0]', '-p', 'pinned_timeout:=0.2')
    probe = run.probe
    run.wait(lambda: run.subscribed('/joint_states', 'estimator'), 60.0, 'estimator not up')
    stamp = 0

    def feed() -> bool:     # moving at constant speed against kc = 50: khat rises to 30
        nonlocal stamp
        for _ in range(20):
            stamp += 1_000_000
            probe.publish_state(stamp, [0.0], [0.5], [50.0])
        reports = probe.diagnostics.get('/estimator', [])
        return bool(reports) and reports[-1][2] == DiagnosticStatus.ERROR
    run.wait(feed, 30.0, 'no ERROR for a pinned estimate')
    assert probe.estimates[-1] == [30.0]
