"""
:class:`Launcher`: one run of a scenario as a ROS graph, from start to metrics.json.

It takes the run lock of its domain and namespace (:class:`~.runfile.RunLock`), checks that
no other graph with its node names is there (:meth:`.Monitor.intruders`), writes the run's
params file (:func:`~.runfile.write_run_params`), starts the recorder (when recording, first)
and the four nodes from the install prefix, waits until the graph is connected, calls
``plant/start``, runs for the duration (lockstep: until the plant has done duration/dt
steps) while watching the children and the graph, gathers the trace with the monitor (in
composed lockstep from the container's :mod:`.stream_tap`), stops every child (the recorder
last), and writes ``DIR/metrics.json``, ``DIR/trace.npz`` and the figures.

Endings: :class:`~.children.LaunchError` with ``code`` 2 (refused: another graph, bad
set-up) or 1 (a node died, the graph did not connect, the run stalled); KeyboardInterrupt
on Ctrl-C / SIGTERM.  Every child is stopped in every ending.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import signal
import time
from typing import Any, Callable, Sequence

from adaptive_friction_ros.core.node_params import EXECUTORS
from adaptive_friction_ros.core.scenarios import load_scenario, Scenario, ScenarioError
from adaptive_friction_ros.launch.children import (Child, cpu_report, cpu_snapshot,
                                                   exit_text, find_executable, LaunchError,
                                                   spawn, stop_group)
from adaptive_friction_ros.launch.observed import resume_arguments
from adaptive_friction_ros.launch.runfile import (external_nodes, normalize_namespace,
                                                  RunLock, write_run_params)

__all__ = ['Launcher', 'RunResult', 'NODES']

NODES = ('plant', 'reference', 'estimator', 'controller')
#: How long the graph is watched for another graph with our names before starting, s.
DISCOVERY_S = 1.0
#: How often the running graph is checked for intruders, s.
GRAPH_CHECK_S = 0.5


@dataclass
class RunResult:
    """What a run produced."""

    metrics: dict
    out_dir: Path
    trace: Any
    timing: dict | None = None
    steps_per_s: float | None = None
    files: list[Path] = field(default_factory=list)
    graph: dict = field(default_factory=dict)


class Launcher:
    """Start the nodes of a scenario, run it, collect the trace and stop everything."""

    def __init__(self, scenario: str, *, mode: str = 'lockstep', duration: float | None = None,
                 params: Sequence[str] = (), namespace: str = '',
                 out_dir: str | Path | None = None, record: str | Path | None = None,
                 connect_timeout_s: float = 30.0, stall_timeout_s: float = 20.0,
                 plots: bool = True, rt_priority: int = 0, restart: int = 0,
                 compose: bool = False, executor: str | None = None, local_delivery=True,
                 external: Sequence[str] = (), echo: Callable[[str], None] = print) -> None:
        if mode not in ('realtime', 'lockstep'):
            raise ScenarioError(f'unknown mode {mode!r}; known: realtime, lockstep')
        if restart and mode != 'realtime':
            raise ScenarioError('--restart needs --mode realtime (a lockstep run cannot '
                                'lose a step; a node that dies ends it)')
        if restart and compose:
            raise ScenarioError('--restart restarts one node process; with --compose the '
                                'nodes share one process (drop one of the two)')
        if executor is not None and executor not in EXECUTORS:
            raise ScenarioError(f'unknown executor {executor!r}; known: {", ".join(EXECUTORS)}')
        self.compose = bool(compose)
        # composed realtime: the nodes hand their messages over in the process too
        self.local_delivery = self.compose and bool(local_delivery) and mode == 'realtime'
        self.tap = self.compose and mode == 'lockstep'   # streams read in the container
        self.executor = executor
        self.external = external_nodes(external, NODES)   # waited for, not started
        self.started_nodes = tuple(n for n in NODES if n not in self.external)
        self.restart = int(restart)
        if not 0 <= int(rt_priority) <= 99:
            raise ScenarioError(f'rt priority {rt_priority} is not in 0..99')
        self.rt_priority = int(rt_priority) if mode == 'realtime' else 0
        self.params_files = [params] if isinstance(params, (str, Path)) else list(params)
        self.scenario: Scenario = load_scenario(scenario, duration=duration,
                                                extra_files=self.params_files)
        self.mode, self.namespace = mode, normalize_namespace(namespace)
        self.out_dir = Path(out_dir or Path('out') / 'launcher' / self.scenario.name)
        self.record = Path(record) if record else None
        self.connect_timeout_s, self.stall_timeout_s = connect_timeout_s, stall_timeout_s
        self.plots, self.echo = plots, echo
        self.children: list[Child] = []
        self.recorder: Child | None = None
        self._stop_signal: int | None = None
        self._rt_failed, self._next_graph_check = False, 0.0
        self._warned: set[tuple[str, str]] = set()
        self._monitor = None

    # -- child processes ---------------------------------------------------------------------
    def _ros_args(self) -> list[str]:
        args = ['--ros-args']
        if self.namespace:
            args += ['-r', f'__ns:={self.namespace}']
            if self.mode == 'lockstep':  # one clock per graph: /clock lives in the namespace
                args += ['-r', f'/clock:={self.namespace}/clock']
        return args

    def _prioritize(self, pid: int) -> None:
        """Put ``pid`` (0: this thread; later threads inherit it) under SCHED_FIFO if asked."""
        if not self.rt_priority or self._rt_failed:
            return
        try:   # needs CAP_SYS_NICE or an rtprio limit; without, warn once and go on
            os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(self.rt_priority))
        except (OSError, AttributeError) as exc:
            self._rt_failed = True
            self.echo(f'[launcher] warning: SCHED_FIFO priority {self.rt_priority} refused '
                      f'({exc}); running with normal scheduling')

    def _spawn(self, name: str, cmd: list[str]) -> Child:
        return spawn(name, cmd, self.out_dir / 'logs' / f'{name}.log', prepare=self._prioritize)

    def start_children(self) -> None:
        """Start the recorder (when recording) and the four nodes."""
        run_params = write_run_params(self.scenario, mode=self.mode, namespace=self.namespace,
                                      executor=self.executor,
                                      path=self.out_dir / 'params' / 'run.yaml')
        if self.record is not None:
            cmd = [str(find_executable('recorder')), *self._ros_args(), '-p',
                   f'output:={self.record}', '-p', f'mode:={self.mode}', '-p',
                   f'scenario:={self.scenario.path}']
            if self.mode == 'lockstep':
                cmd += ['-p', 'use_sim_time:=true']
            self.recorder = self._spawn('recorder', cmd)
        if self.compose:   # one process, one executor (the recorder keeps its own)
            cmd = [str(find_executable('container')), '--nodes', ','.join(self.started_nodes),
                   *([] if self.local_delivery or self.mode != 'realtime'
                     else ['--no-local-delivery'])]
            if self.tap:   # written on the monitor's request, read and removed by it
                cmd += ['--observe', str(run_params.with_name('streams.npz'))]
            cmd += [*self._ros_args(), '--params-file', str(run_params)]
            self.children.append(self._spawn('container', cmd))
            return
        for name in self.started_nodes:
            cmd = [str(find_executable(name)), *self._ros_args(), '--params-file',
                   str(run_params)]
            self.children.append(self._spawn(name, cmd))

    def check_children(self) -> None:
        """
        Restart a node that died (``restart`` times at most), else raise LaunchError.

        A restarted node resumes from the graph's current state: the estimator from the
        last estimate seen, the plant from the last state seen (the controller holds no
        state; the reference restarts its clock at the next applied effort).
        """
        for i, child in enumerate(self.children):
            code = child.proc.poll()
            if code is None:
                continue
            what = (f'node {child.name!r} {exit_text(code)}; last log lines ({child.log}):\n'
                    f'{child.tail()}')
            if child.restarts >= self.restart:
                raise LaunchError(what)
            self.echo(f'[launcher] {what}\n[launcher] restarting {child.name} '
                      f'({child.restarts + 1} of {self.restart})')
            cmd = child.cmd + (resume_arguments(self._monitor.observed, child.name)
                               if self._monitor is not None else [])
            restarted = spawn(child.name, cmd, child.log, append=True, prepare=self._prioritize)
            restarted.cmd, restarted.restarts = child.cmd, child.restarts + 1
            self.children[i] = restarted
        if self.recorder is not None and self.recorder.proc.poll() is not None:
            raise LaunchError(f"node 'recorder' {exit_text(self.recorder.proc.poll())}; last "
                              f'log lines ({self.recorder.log}):\n{self.recorder.tail()}')

    def stop_children(self) -> None:
        """Stop the nodes (SIGINT, then SIGTERM, then SIGKILL), the recorder last."""
        stop_group(self.children, 5.0, echo=self.echo)
        if self.recorder is not None:
            stop_group([self.recorder], 20.0, echo=self.echo)

    # -- the run -----------------------------------------------------------------------------
    def _on_signal(self, signum, frame) -> None:
        self._stop_signal = signum

    def run(self) -> RunResult:
        """Run the scenario; return the result (raise LaunchError / KeyboardInterrupt)."""
        from adaptive_friction_ros.launch.monitor import Monitor

        lock = RunLock(self.namespace)
        holder, where = lock.acquire(), f'ROS domain {lock.domain}, namespace {lock.namespace}'
        if holder is not None:
            raise LaunchError(f'another run holds {where} ({holder}); give this one its own '
                              '--namespace or ROS_DOMAIN_ID', code=2)
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        monitor = None
        try:
            self._prioritize(0)  # the monitor's middleware threads inherit it
            monitor = Monitor(self.scenario, mode=self.mode, namespace=self.namespace,
                              recording=self.record is not None, tap=self.tap)
            self._monitor = monitor
            self._refuse_other_graphs(monitor, where)
            self.start_children()
            self.echo(f'[launcher] {self.scenario.name} ({self.mode}, {where}): waiting for '
                      'the graph' + (f' (started elsewhere: {", ".join(self.external)})'
                                     if self.external else ''))
            self._wait(lambda: monitor.connected(), self.connect_timeout_s, monitor,
                       lambda: 'the graph did not connect in '
                       f'{self.connect_timeout_s:g} s: {monitor.missing_text}',
                       started=False)
            try:
                monitor.start_plant(lambda: self._spin_check(monitor, started=False))
            except RuntimeError as exc:
                raise LaunchError(str(exc)) from None
            t0 = time.monotonic()
            cpu0 = cpu_snapshot(self.children, self.recorder)
            clock = 'sim time' if self.mode == 'lockstep' else 'wall-clock time'
            self.echo(f'[launcher] running {self.scenario.duration:g} s of {clock}')
            if self.mode == 'lockstep':
                self._run_lockstep(monitor)
            else:
                self._wait(lambda: time.monotonic() - t0 >= self.scenario.duration, None,
                           monitor, '')
            wall = time.monotonic() - t0
            graph = {'compose': self.compose, 'mode': self.mode,
                     'local_delivery': self.local_delivery,
                     **cpu_report(cpu0, cpu_snapshot(self.children, self.recorder), wall),
                     'diagnostics': dict(sorted(monitor.diagnostics.items()))}
            if self.rt_priority and not self._rt_failed:  # decoding is no realtime work
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            try:
                trace = monitor.observed.trace()
                timing = monitor.observed.timing() if self.mode == 'realtime' else None
                if self.mode == 'lockstep':   # without the start call and the collection
                    graph['graph_steps_per_s'] = monitor.observed.steps_per_s()
            except RuntimeError as exc:
                raise LaunchError(f'no usable trace: {exc}') from None
        finally:
            if monitor is not None:
                monitor.close()
            self.stop_children()
            lock.release()
            for s, handler in old.items():
                signal.signal(s, handler)
        return self._write(trace, timing, wall, graph)

    def _refuse_other_graphs(self, monitor, where: str) -> None:
        """Watch the graph for DISCOVERY_S; refuse (code 2) if another graph is there."""
        deadline = time.monotonic() + DISCOVERY_S
        while time.monotonic() < deadline:
            found = monitor.intruders(started=False, external=self.external)
            if found:
                raise LaunchError(f'another graph runs in {where}: {"; ".join(found)}; give '
                                  'this run its own --namespace or ROS_DOMAIN_ID', code=2)
            self._spin_check(monitor, started=False, children=False)

    def _spin_check(self, monitor, *, started: bool = True, children: bool = True) -> None:
        monitor.spin(0.02)
        if self._stop_signal is not None:
            raise KeyboardInterrupt
        if children:
            self.check_children()
            now = time.monotonic()
            if now < self._next_graph_check:
                return
            self._next_graph_check = now + GRAPH_CHECK_S
            ghosts = {c.name: c.restarts for c in self.children if c.restarts}
            found = monitor.intruders(started=True, ghosts=ghosts)
            if found:
                raise LaunchError('another graph joined this one: ' + '; '.join(found),
                                  code=1 if started else 2)
            for topic, writers in monitor.foreign_publishers().items():
                new = [w for w in writers if (topic, w) not in self._warned]
                if new:
                    self._warned.update((topic, w) for w in new)
                    self.echo(f'[launcher] warning: {", ".join(new)} publish(es) on {topic}; '
                              'the nodes and the trace keep only the messages they accept')

    def _wait(self, condition, timeout_s: float | None, monitor, what,
              *, started: bool = True) -> None:
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not condition():
            self._spin_check(monitor, started=started)
            if deadline is not None and time.monotonic() > deadline:
                raise LaunchError(what() if callable(what) else what)

    def _run_lockstep(self, monitor) -> None:
        steps = self.scenario.steps
        last, last_change = -1, time.monotonic()
        while monitor.complete_rows() < steps:
            self._spin_check(monitor)
            rows = monitor.complete_rows()
            if rows != last:
                last, last_change = rows, time.monotonic()
            elif time.monotonic() - last_change > self.stall_timeout_s:
                raise LaunchError(f'lockstep run stalled at step {rows} of {steps}: '
                                  + monitor.progress_text())

    def _write(self, trace, timing: dict | None, wall: float, graph: dict) -> RunResult:
        from adaptive_friction_ros.core.metrics import compute_metrics

        metrics = compute_metrics(trace, source='launcher', mode=self.mode, timing=timing)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        files = [self.out_dir / 'metrics.json', trace.save(self.out_dir / 'trace.npz'),
                 self.out_dir / 'graph.json']
        files[0].write_text(json.dumps(metrics, indent=2) + '\n')
        files[2].write_text(json.dumps(graph, indent=2) + '\n')
        if self.plots:
            from adaptive_friction_ros.plots import write_figures
            files += write_figures(trace, self.out_dir,
                                   title=f'{self.scenario.name} (launcher, {self.mode})')
        rate = trace.n_steps / wall if wall > 0 else None
        return RunResult(metrics=metrics, out_dir=self.out_dir, trace=trace, timing=timing,
                         steps_per_s=rate if self.mode == 'lockstep' else None, files=files,
                         graph=graph)
