"""
``launcher``: run a scenario as a ROS 2 graph of the installed nodes and collect the result.

``launcher --scenario NAME [--mode realtime|lockstep] [--duration S] [--params FILE ...]
[--namespace NS] [--compose] [--no-local-delivery] [--executor KIND] [--external NODES]
[--out DIR] [--record DIR] [--rt-priority N] [--restart N] [--no-plots]``.  Exit codes:
0 done, 1 a node died or the run failed, 2 bad arguments, scenario or parameters, or a
graph with the same node names already runs in this domain and namespace, 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from adaptive_friction_ros.core.node_params import EXECUTORS
from adaptive_friction_ros.core.scenarios import list_scenarios, ScenarioError
from adaptive_friction_ros.launch.children import LaunchError
from adaptive_friction_ros.launch.launcher import Launcher, RunResult
from adaptive_friction_ros.launch.runfile import normalize_namespace

__all__ = ['main', 'build_parser', 'summary']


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
    lost = {topic: n for topic, n in result.trace.meta.get('lost_messages', {}).items() if n}
    if lost:
        lines.append('  messages the monitor missed (best effort; rows and timing without '
                     'them): ' + ', '.join(f'{topic} {n}' for topic, n in lost.items()))
    if result.steps_per_s:
        own = result.graph.get('graph_steps_per_s')
        lines.append(f'  lockstep speed {result.steps_per_s:.0f} steps/s'
                     + (f' (the graph alone, first to last state: {own:.0f})' if own else ''))
    if result.graph.get('cpu_share'):
        shares = result.graph['cpu_share']
        lines.append(f'  cpu share (cores): graph {result.graph["graph_cpu_share"]:.2f} ('
                     + ', '.join(f'{n} {v:.2f}' for n, v in shares.items() if v is not None)
                     + ')')
    lines.append(f'  wrote {result.out_dir}/metrics.json, trace.npz, graph.json'
                 + (', figures' if len(result.files) > 3 else ''))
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


def _integer(lo: int, hi: int | None = None):
    """Return an argparse type: an integer in [lo, hi] (hi None: no upper bound)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None
        if value < lo or (hi is not None and value > hi):
            bound = f'in {lo}..{hi}' if hi is not None else f'>= {lo}'
            raise argparse.ArgumentTypeError(f'must be {bound}: {text!r}')
        return value
    return parse


def _namespace(text: str) -> str:
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace
    ns = normalize_namespace(text)
    try:
        validate_namespace(ns or '/')
    except InvalidNamespaceException as exc:
        raise argparse.ArgumentTypeError(f'not a ROS namespace: {text!r} '
                                         f'({str(exc).splitlines()[0]})') from None
    return ns


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``launcher``."""
    parser = _Parser(
        prog='launcher',
        description='Run a scenario as a ROS 2 graph (plant, reference, estimator, controller'
                    ' [, recorder]) started from the installed executables, then write '
                    'DIR/metrics.json, DIR/trace.npz and figures.',
        epilog='Examples:\n  launcher --scenario fig3a --mode lockstep --duration 3\n'
               '  launcher --scenario fig3a --mode realtime --record out/bags/fig3a\n'
               '  launcher --scenario fig3e --mode realtime --namespace /robot1\n'
               '  launcher --scenario fig3a --mode realtime --compose\n'
               'Exit codes: 0 done, 1 a node died / the run failed, 2 bad arguments, '
               'scenario or parameters, or another graph with these node names in this '
               'domain and namespace, 130 interrupted (Ctrl-C).',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--scenario', required=True, metavar='NAME',
                        help='scenario name (config/scenarios/NAME.yaml) or a YAML path')
    parser.add_argument('--mode', choices=('realtime', 'lockstep'), default='lockstep',
                        help='realtime: wall-clock timers; lockstep: one step per command, '
                             'deterministic, equal to `simulate` (default: lockstep)')
    parser.add_argument('--duration', type=_duration, metavar='S',
                        help="run length in seconds of (sim) time (default: the scenario's)")
    parser.add_argument('--params', metavar='FILE', action='append', default=[],
                        help='extra ROS params file layered over the scenario (every node); '
                             'repeatable, later files win')
    parser.add_argument('--namespace', type=_namespace, default='', metavar='NS',
                        help='run the whole graph in this ROS namespace (topics, services '
                             'and, in lockstep, the clock), e.g. /robot1 (default: the root)')
    parser.add_argument('--compose', action='store_true',
                        help='run plant, reference, estimator and controller in one process '
                             'on one executor (the `container` executable) instead of one '
                             'process each: lower latency and CPU, same topics and names; '
                             'the recorder keeps its own process')
    parser.add_argument('--no-local-delivery', action='store_true',
                        help='with --compose in realtime: deliver messages between the '
                             'composed nodes through the middleware only (by default each '
                             'is also handed to the readers in the process directly)')
    parser.add_argument('--executor', choices=EXECUTORS, default=None,
                        help="every node's executor (default: the nodes' parameter, "
                             f'{EXECUTORS[0]})')
    parser.add_argument('--external', metavar='NODES', default='',
                        help='comma-separated nodes of the graph started elsewhere (another '
                             'machine, another network namespace) with the same scenario: '
                             'reference, estimator, controller; the launcher waits for them '
                             'instead of starting them')
    parser.add_argument('--out', metavar='DIR',
                        help='output directory (default: out/launcher/SCENARIO)')
    parser.add_argument('--record', metavar='DIR',
                        help='also record a rosbag2 (mcap) into DIR with the recorder node')
    parser.add_argument('--rt-priority', type=_integer(0, 99), default=0, metavar='N',
                        help='realtime mode: run the nodes and the monitor of the launcher under '
                             'SCHED_FIFO priority N (1..99; needs CAP_SYS_NICE or an rtprio '
                             'limit, else a warning); 0 = normal scheduling (default)')
    parser.add_argument('--restart', type=_integer(0), default=0, metavar='N',
                        help='realtime: restart a node that dies, up to N times, and go on; '
                             "the restarted node resumes from the graph's current state "
                             '(default 0: a node that dies ends the run, exit code 1)')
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
                            params=opts.params, namespace=opts.namespace, out_dir=opts.out,
                            record=opts.record, plots=not opts.no_plots,
                            rt_priority=opts.rt_priority, restart=opts.restart,
                            compose=opts.compose, executor=opts.executor,
                            local_delivery=not opts.no_local_delivery,
                            external=[n for n in opts.external.split(',') if n.strip()])
    except ScenarioError as exc:
        msg = str(exc)
        if 'unknown scenario' in msg and 'known' not in msg:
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
        return exc.code
    print(summary(result), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
