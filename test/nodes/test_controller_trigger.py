"""
The controller's phase (``trigger``): a command per joint state, as soon as its estimate.

The controller runs alone (fig3a, realtime) against the test's probe, which plays the
plant, the reference and the estimator on the live graph:

* ``trigger:=state`` (default): no command while a state waits for its estimate; one
  command as soon as the estimate comes, built with that estimate; a state whose estimate
  never came is commanded (with the last estimate) when the next state arrives;
* ``trigger:=timer``: commands on the controller's own 1 kHz cycle, states or not.

The controller's watchdog is set to 1 s, so the probe's pace never trips it.
"""

from __future__ import annotations

import time

from afr_graph import GraphProbe
from afr_testing import executable, node_names, REPO_ROOT
import pytest

SCENARIO = REPO_ROOT / 'config' / 'scenarios' / 'fig3a.yaml'
QUIET_S = 0.008           # a timer-driven controller sends ~8 commands in this time


class Loop:
    """The probe's side of the loop: state k, reference k, estimate k on demand."""

    def __init__(self, probe: GraphProbe) -> None:
        self.probe = probe
        self.k = 0
        self.t0 = time.time_ns()

    def state(self) -> None:
        self.k += 1
        stamp = self.t0 + self.k * 1_000_000
        self.probe.publish_reference(stamp, [1.0], [0.0], [0.0])
        self.probe.publish_state(stamp, [0.2], [0.0], [0.0])

    def estimate(self, khat: float) -> None:
        self.probe.publish_array(self.probe.khat_pub, [khat])

    def quiet(self, seconds: float = QUIET_S) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.probe.spin(0.002)

    def commands_after(self, action, count: int, what: str) -> list[float]:
        before = len(self.probe.commands)
        action()
        self.probe.wait(lambda: len(self.probe.commands) >= before + count, 5.0, what)
        return [c[0] for c in self.probe.commands[before:]]


@pytest.fixture
def controller(process_guard, node_env, ros_context, request):
    extra = getattr(request, 'param', ())
    # a watchdog of 1 s: the probe's pace (a Python executor) is not what is tested here
    proc = process_guard.popen([executable('controller'), '--ros-args', '--params-file',
                                SCENARIO, '-p', 'state_timeout:=1.0', *extra], env=node_env)
    probe = GraphProbe(ros_context, listen=('effort_commands',))
    probe.wait(lambda: '/controller' in node_names(probe.node), 60.0,
               f'controller did not come up: {process_guard.output(proc)[-800:]}')
    probe.wait(lambda: probe.state_pub.get_subscription_count() >= 1
               and probe.khat_pub.get_subscription_count() >= 1, 30.0, 'not matched')
    loop = Loop(probe)
    # the first full set of inputs starts the loop
    loop.state()
    loop.quiet(0.01)
    loop.commands_after(lambda: loop.estimate(5.0), 1, 'no first command')
    try:
        yield loop
    finally:
        probe.close()


@pytest.mark.ros
def test_state_trigger_commands_each_state_when_its_estimate_arrives(controller):
    loop = controller
    for khat in (3.0, 7.0, 7.0, 3.0):
        before = len(loop.probe.commands)
        loop.state()
        loop.quiet()
        assert len(loop.probe.commands) == before, 'commanded before the estimate came'
        new = loop.commands_after(lambda: loop.estimate(khat), 1, 'no command on the estimate')
        loop.quiet()
        got = loop.probe.commands[before:]
        assert len(got) == 1, f'one command per state, got {got}'
        assert new[0] == got[0][0]
    # the feed-forward is khat times the intent sign (+1: the mass is below its reference),
    # so the commands of khat 7 and khat 3 differ by exactly 4
    cmds = [c[0] for c in loop.probe.commands[-4:]]
    assert cmds[1] - cmds[0] == pytest.approx(4.0, abs=1e-9), cmds
    assert cmds[2] == pytest.approx(cmds[1], abs=1e-9) and cmds[3] == pytest.approx(cmds[0])


@pytest.mark.ros
def test_state_trigger_commands_a_state_whose_estimate_never_came(controller):
    loop = controller
    before = len(loop.probe.commands)
    loop.state()              # its estimate is lost
    loop.quiet(0.005)         # more than half a period
    assert len(loop.probe.commands) == before
    got = loop.commands_after(loop.state, 1, 'the next state did not command the last one')
    loop.quiet()
    assert len(loop.probe.commands) == before + 1, loop.probe.commands[before:]
    assert got[0] == loop.probe.commands[before - 1][0]   # same inputs, last estimate


@pytest.mark.ros
@pytest.mark.parametrize('controller', [('-p', 'trigger:=timer')], indirect=True)
def test_timer_trigger_commands_on_its_own_cycle(controller):
    loop = controller
    loop.state()
    loop.estimate(5.0)
    before = len(loop.probe.commands)
    loop.quiet(0.03)
    assert len(loop.probe.commands) - before >= 10, 'no commands between states'
