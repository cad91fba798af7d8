"""
The ``launcher``: run a scenario as a ROS graph of installed nodes and collect the result.

``launcher --scenario NAME [--mode realtime|lockstep] [--duration S] [--params FILE]
[--out DIR] [--record DIR] [--rt-priority N]`` starts ``plant``, ``reference``,
``estimator``, ``controller`` as child processes from the install prefix (as ``ros2 run``
finds them), each in its own process group with its log in ``DIR/logs``.  With ``--record``
the ``recorder`` (``output:=DIR``) is started first and stopped last, so the bag holds the
whole run and is closed cleanly.  It waits until the graph is connected, calls
``plant/start``, runs for the duration (lockstep: until the plant has done duration/dt
steps), gathers the trace with an in-process monitor (:mod:`.monitor`), stops every child
(SIGINT, then SIGTERM, then SIGKILL), and writes ``DIR/metrics.json``, ``DIR/trace.npz`` and
the figures.  A child that dies ends the run with exit code 1 (naming it, with its last log
lines); Ctrl-C gives 130; bad arguments or scenario 2.  ``--rt-priority N`` (realtime) runs
the nodes under SCHED_FIFO priority N when the system allows it.

The logic is :class:`Launcher` (reusable, e.g. from tests and benchmarks); :func:`main` is
the command-line shell.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any, Sequence

from adaptive_friction_ros.core.scenarios import (list_scenarios, load_scenario, Scenario,
                                                  ScenarioError)
import yaml

PACKAGE = 'adaptive_friction_ros'
NODES = ('plant', 'reference', 'estimator', 'controller')
LOG_TAIL = 15


class LaunchError(RuntimeError):
    """The run could not be completed (the message names the node and says why)."""


def find_executable(name: str) -> Path:
    """Return ``<prefix>/lib/adaptive_friction_ros/<name>`` from the ament index."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes:
        marker = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
        exe = Path(prefix) / 'lib' / PACKAGE / name
        if marker.is_file() and exe.is_file():
            return exe
    raise LaunchError(
        f'executable {name!r} of package {PACKAGE} not found on AMENT_PREFIX_PATH '
        f'({os.pathsep.join(prefixes) or "unset"}); build and source the install first '
        '(make build; source install/setup.bash)')


def _has_aliases(path: Path) -> bool:
    return any(isinstance(ev, yaml.AliasEvent) for ev in yaml.parse(path.read_text()))


class _NoAliasDumper(yaml.SafeDumper):
    def ignore_aliases(self, data: Any) -> bool:  # noqa: D102
        return True


def ros_params_file(path: Path, out_dir: Path) -> Path:
    """Return ``path``, or a copy without YAML aliases (which rcl's parser refuses)."""
    if not _has_aliases(path):
        return path
    copy = out_dir / 'params' / path.name
    copy.parent.mkdir(parents=True, exist_ok=True)
    copy.write_text(yaml.dump(yaml.safe_load(path.read_text()), Dumper=_NoAliasDumper,
                              sort_keys=False))
    return copy


@dataclass
class Child:
    """One child process and its log file."""

    name: str
    proc: subprocess.Popen
    log: Path

    def tail(self, lines: int = LOG_TAIL) -> str:
        """Return the last ``lines`` lines of the log."""
        try:
            text = self.log.read_text(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.splitlines()[-lines:])


@dataclass
class RunResult:
    """What a run produced."""

    metrics: dict
    out_dir: Path
    trace: Any
    timing: dict | None = None
    steps_per_s: float | None = None
    files: list[Path] = field(default_factory=list)


class Launcher:
    """Start the nodes of a scenario, run it, collect the trace and stop everything."""

    def __init__(self, scenario: str, *, mode: str = 'lockstep', duration: float | None = None,
                 params: str | None = None, out_dir: str | Path | None = None,
                 record: str | Path | None = None, connect_timeout_s: float = 30.0,
                 stall_timeout_s: float = 20.0, plots: bool = True,
                 rt_priority: int = 0, echo=print) -> None:
        if mode not in ('realtime', 'lockstep'):
            raise ScenarioError(f'unknown mode {mode!r}; known: realtime, lockstep')
        if not 0 <= int(rt_priority) <= 99:
            raise ScenarioError(f'rt priority {rt_priority} is not in 0..99')
        self.rt_priority = int(rt_priority) if mode == 'realtime' else 0
        extra = [params] if params else []
        self.scenario: Scenario = load_scenario(scenario, duration=duration, extra_files=extra)
        self.mode = mode
        self.params_file = params
        self.out_dir = Path(out_dir or Path('out') / 'launcher' / self.scenario.name)
        self.record = Path(record) if record else None
        self.connect_timeout_s = connect_timeout_s
        self.stall_timeout_s = stall_timeout_s
        self.plots = plots
        self.echo = echo
        self.children: list[Child] = []
        self.recorder: Child | None = None
        self._stop_signal: int | None = None
        self._rt_failed = False

    # -- child processes ---------------------------------------------------------------------
    def _command(self, name: str, scenario_file: Path) -> list[str]:
        cmd = [str(find_executable(name)), '--ros-args', '--params-file', str(scenario_file)]
        if self.params_file:
            cmd += ['--params-file', str(ros_params_file(Path(self.params_file), self.out_dir))]
        joints = ','.join(self.scenario.joints)
        cmd += ['-p', f'mode:={self.mode}', '-p', f'joints:=[{joints}]']
        if self.mode == 'lockstep' and name != 'plant':  # the plant is the clock source
            cmd += ['-p', 'use_sim_time:=true']
        if name == 'plant':
            cmd += ['-p', 'autostart:=false']
            if self.mode == 'lockstep':
                cmd += ['-p', f'max_steps:={self.scenario.steps}']
        return cmd

    def _spawn(self, name: str, cmd: list[str]) -> Child:
        log = self.out_dir / 'logs' / f'{name}.log'
        log.parent.mkdir(parents=True, exist_ok=True)
        with open(log, 'wb') as fh:
            proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, start_new_session=True,
                                    env=dict(os.environ, PYTHONUNBUFFERED='1'))
        self._prioritize(proc.pid)
        return Child(name, proc, log)

    def _prioritize(self, pid: int) -> None:
        """
        Put ``pid`` (0: this thread) under SCHED_FIFO ``rt_priority`` when asked.

        Threads created afterwards (the middleware's) inherit the policy.  Without the
        permission (CAP_SYS_NICE or an rtprio limit) it warns once and goes on.
        """
        if not self.rt_priority or self._rt_failed:
            return
        try:
            os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(self.rt_priority))
        except (OSError, AttributeError) as exc:
            self._rt_failed = True
            self.echo(f'[launcher] warning: SCHED_FIFO priority {self.rt_priority} refused '
                      f'({exc}); running with normal scheduling')

    def start_children(self) -> None:
        """Start the recorder (when recording) and the four nodes."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        scenario_file = ros_params_file(self.scenario.path, self.out_dir)
        if self.record is not None:
            cmd = [str(find_executable('recorder')), '--ros-args', '-p',
                   f'output:={self.record}', '-p', f'mode:={self.mode}', '-p',
                   f'scenario:={self.scenario.path}']
            if self.mode == 'lockstep':
                cmd += ['-p', 'use_sim_time:=true']
            self.recorder = self._spawn('recorder', cmd)
        for name in NODES:
            self.children.append(self._spawn(name, self._command(name, scenario_file)))

    def check_children(self) -> None:
        """Raise :class:`LaunchError` naming the first child that has exited."""
        for child in self.children + ([self.recorder] if self.recorder else []):
            code = child.proc.poll()
            if code is not None:
                raise LaunchError(f'node {child.name!r} died (exit code {code}); last log '
                                  f'lines ({child.log}):\n{child.tail()}')

    def _stop_group(self, children: Sequence[Child], timeout_s: float) -> None:
        for sig, wait in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0),
                          (signal.SIGKILL, 3.0)):
            alive = [c for c in children if c.proc.poll() is None]
            if alive and sig != signal.SIGINT:
                self.echo(f'[launcher] warning: {", ".join(c.name for c in alive)} did not '
                          f'stop in time; sending {signal.Signals(sig).name}')
            for child in alive:
                try:
                    os.killpg(child.proc.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            for child in alive:
                try:
                    child.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        for child in children:  # the group may outlive its leader
            try:
                os.killpg(child.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def stop_children(self) -> None:
        """Stop the nodes (SIGINT, then SIGTERM, then SIGKILL), the recorder last."""
        self._stop_group(self.children, 5.0)
        if self.recorder is not None:
            self._stop_group([self.recorder], 20.0)

    # -- the run -----------------------------------------------------------------------------
    def _on_signal(self, signum, frame) -> None:
        self._stop_signal = signum

    def run(self) -> RunResult:
        """Run the scenario; return the result (raise LaunchError / KeyboardInterrupt)."""
        from adaptive_friction_ros.nodes.monitor import Monitor

        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        monitor = None
        try:
            self._prioritize(0)  # the monitor's middleware threads inherit it
            monitor = Monitor(self.scenario, mode=self.mode, recording=self.record is not None)
            self.start_children()
            self.echo(f'[launcher] {self.scenario.name} ({self.mode}): waiting for the graph')
            self._wait(monitor.connected, self.connect_timeout_s, monitor,
                       lambda: 'the graph did not connect in '
                       f'{self.connect_timeout_s:g} s: {monitor.missing_text}')
            try:
                monitor.start_plant(lambda: self._spin_check(monitor))
            except RuntimeError as exc:
                raise LaunchError(str(exc)) from None
            t0 = time.monotonic()
            clock = 'sim time' if self.mode == 'lockstep' else 'wall-clock time'
            self.echo(f'[launcher] running {self.scenario.duration:g} s of {clock}')
            if self.mode == 'lockstep':
                self._run_lockstep(monitor)
            else:
                self._wait(lambda: time.monotonic() - t0 >= self.scenario.duration, None,
                           monitor, '')
            wall = time.monotonic() - t0
            if self.rt_priority and not self._rt_failed:  # decoding is no realtime work
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            try:
                trace = monitor.trace()
                timing = monitor.timing() if self.mode == 'realtime' else None
            except RuntimeError as exc:
                raise LaunchError(f'no usable trace: {exc}') from None
        finally:
            if monitor is not None:
                monitor.close()
            self.stop_children()
            for s, handler in old.items():
                signal.signal(s, handler)
        return self._write(trace, timing, wall)

    def _spin_check(self, monitor) -> None:
        monitor.spin(0.02)
        if self._stop_signal is not None:
            raise KeyboardInterrupt
        self.check_children()

    def _wait(self, condition, timeout_s: float | None, monitor, what: str) -> None:
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not condition():
            self._spin_check(monitor)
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

    def _write(self, trace, timing: dict | None, wall: float) -> RunResult:
        from adaptive_friction_ros.core.metrics import compute_metrics

        metrics = compute_metrics(trace, source='launcher', mode=self.mode, timing=timing)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        files = [self.out_dir / 'metrics.json', trace.save(self.out_dir / 'trace.npz')]
        files[0].write_text(json.dumps(metrics, indent=2) + '\n')
        if self.plots:
            try:
                from adaptive_friction_ros.plots import write_figures
            except ImportError:  # pragma: no cover - plots are optional
                write_figures = None
            if write_figures is not None:
                files += write_figures(trace, self.out_dir,
                                       title=f'{self.scenario.name} (launcher, {self.mode})')
        rate = trace.n_steps / wall if wall > 0 else None
        return RunResult(metrics=metrics, out_dir=self.out_dir, trace=trace, timing=timing,
                         steps_per_s=rate if self.mode == 'lockstep' else None, files=files)


def summary(result: RunResult) -> str:
    """Return a few lines describing the run."""
    m = result.metrics

    def fmt(xs) -> str:
        return '[' + ', '.join('null' if v is None else f'{v:.4g}' for v in xs) + ']'
    lines = [f'scenario {m["scenario"]} ({m["mode"]}, {m["duration_s"]:g} s, '
             f'dt {m["dt_s"]:g} s, joints {", ".join(m["joints"])})',
             f'  rms error {fmt(m["rms_error"])}, second half {fmt(m["rms_error_second_half"])}',
             f'  khat final {fmt(m["khat_final"])} (kc {fmt(m["kc_final"])}), '
             f'settling {fmt(m["khat_settling_time_s"])} s']
    if result.timing:
        t = result.timing
        lines.append(f'  control rate {t["control_rate_hz"]:.1f} Hz, jitter p99 '
                     f'{t["period_jitter_p99_us"]:.0f} us, latency p50/p99 '
                     f'{t["latency_p50_us"]:.0f}/{t["latency_p99_us"]:.0f} us, '
                     f'overruns {t["overruns"]}')
    if result.steps_per_s:
        lines.append(f'  lockstep speed {result.steps_per_s:.0f} steps/s')
    lines.append(f'  wrote {result.out_dir}/metrics.json, trace.npz'
                 + (', figures' if len(result.files) > 2 else ''))
    return '\n'.join(lines)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (exit code 2)."""

    def error(self, message: str) -> None:  # noqa: D102
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def _duration(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number of seconds: {text!r}') from None
    if not (value > 0.0 and value < float('inf')):
        raise argparse.ArgumentTypeError(f'must be a positive number of seconds: {text!r}')
    return value


def _priority(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None
    if not 0 <= value <= 99:
        raise argparse.ArgumentTypeError(f'must be in 0..99: {text!r}')
    return value


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``launcher``."""
    parser = _Parser(
        prog='launcher',
        description='Run a scenario as a ROS 2 graph (plant, reference, estimator, controller'
                    ' [, recorder]) started from the installed executables, then write '
                    'DIR/metrics.json, DIR/trace.npz and figures.',
        epilog='Examples:\n  launcher --scenario fig3a --mode lockstep --duration 3\n'
               '  launcher --scenario fig3a --mode realtime --record out/bags/fig3a\n'
               'Exit codes: 0 done, 1 a node died / the run failed, 2 bad arguments or '
               'scenario, 130 interrupted (Ctrl-C).',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--scenario', required=True, metavar='NAME',
                        help='scenario name (config/scenarios/NAME.yaml) or a YAML path')
    parser.add_argument('--mode', choices=('realtime', 'lockstep'), default='lockstep',
                        help='realtime: wall-clock timers; lockstep: one step per command, '
                             'deterministic, equal to `simulate` (default: lockstep)')
    parser.add_argument('--duration', type=_duration, metavar='S',
                        help="run length in seconds of (sim) time (default: the scenario's)")
    parser.add_argument('--params', metavar='FILE',
                        help='extra ROS params file layered over the scenario (every node)')
    parser.add_argument('--out', metavar='DIR',
                        help='output directory (default: out/launcher/SCENARIO)')
    parser.add_argument('--record', metavar='DIR',
                        help='also record a rosbag2 (mcap) into DIR with the recorder node')
    parser.add_argument('--rt-priority', type=_priority, default=0, metavar='N',
                        help='realtime mode: run the nodes and the monitor of the launcher under '
                             'SCHED_FIFO priority N (1..99; needs CAP_SYS_NICE or an rtprio '
                             'limit, else a warning); 0 = normal scheduling (default)')
    parser.add_argument('--no-plots', action='store_true', help='do not write the figures')
    return parser


def main(args: Sequence[str] | None = None) -> int:
    """Command-line entry point of ``launcher``."""
    parser = build_parser()
    argv = list(sys.argv[1:] if args is None else args)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    opts = parser.parse_args(argv)
    try:
        launcher = Launcher(opts.scenario, mode=opts.mode, duration=opts.duration,
                            params=opts.params, out_dir=opts.out, record=opts.record,
                            plots=not opts.no_plots, rt_priority=opts.rt_priority)
    except ScenarioError as exc:
        msg = str(exc)
        if 'known' not in msg:
            msg += '; known scenarios: ' + ', '.join(list_scenarios())
        print(f'launcher: error: {msg}', file=sys.stderr)
        return 2
    try:
        result = launcher.run()
    except KeyboardInterrupt:
        print('[launcher] interrupted: every node stopped', file=sys.stderr)
        return 130
    except LaunchError as exc:
        print(f'[launcher] error: {exc}', file=sys.stderr)
        return 1
    print(summary(result), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
