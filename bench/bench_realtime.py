#!/usr/bin/env python3
"""
Benchmark the ROS graph: realtime fig3a in each arrangement, lockstep speed, under load.

Runs the installed ``launcher`` (install prefix from ``$AFR_INSTALL_PREFIX``, else
``install/adaptive_friction_ros`` of the repository) on a free ROS domain id.  Each entry
is one ``launcher --scenario fig3a --mode realtime --duration D`` run:

* ``processes``: one process per node (the default graph), controller ``trigger: state``;
* ``composed``: ``--compose`` (one process, the EventsExecutor, messages between its nodes
  handed over in the process as well);
* ``composed_middleware``: ``--compose --no-local-delivery`` (through the middleware only);
* ``processes_timer`` / ``composed_timer``: the controller on its own cycle
  (``trigger: timer``): the phase the state trigger removes;
* ``composed_single``: ``--compose --executor single`` (the SingleThreadedExecutor);
* ``processes_rt`` / ``composed_rt``: ``--rt-priority 20`` (SCHED_FIFO);

with, per entry: ``control_rate_hz``, ``control_rate_error_pct``, ``period_jitter_p99_us``,
``latency_p50_us``, ``latency_p99_us``, ``overruns`` (metrics.json ``timing``),
``khat_settling_time_s`` (|khat - kc| <= 5 % kc for good), ``khat_final``, ``kc``,
``rms_error``, ``cpu_share`` (cores, per process, from /proc over the run: graph.json),
``graph_cpu_share`` (the nodes' processes, without the launcher's monitor) and
``cycle_cost_us`` (per node: p50/p99 of its compute time per cycle, from /diagnostics),
``controller_latency_us`` (p50/p99 from the controller's /diagnostics: publish time minus
the stamp of the state each command was built from, paired exactly) and
``monitor_lost_messages`` (per topic, what the best-effort monitor missed).
``lockstep``: ``launcher --scenario fig3e --mode lockstep --duration 3`` in steps/s, for
both arrangements: ``steps_per_s`` over the launcher's run (with the start call and the
streams' collection) and ``graph_steps_per_s`` from the first to the last state
published.  ``--load N`` starts N busy processes beside every run (``load`` in the JSON),
so one can see how the loop degrades on a loaded machine; ``--only`` picks entries.

Prints one JSON object (also ``load_average_1min`` at the start: the machine is shared).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile
from typing import Sequence

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'test'))

from afr_testing import DomainAllocator, ros_env  # noqa: E402
import numpy as np  # noqa: E402

#: entry -> extra launcher arguments (the controller's trigger is a params file: TIMER)
ENTRIES = {
    'processes': (),
    'composed': ('--compose',),
    'composed_middleware': ('--compose', '--no-local-delivery'),
    'processes_timer': ('TIMER',),
    'composed_timer': ('--compose', 'TIMER'),
    'composed_single': ('--compose', '--executor', 'single'),
    'processes_rt': ('--rt-priority', '20'),
    'composed_rt': ('--compose', '--rt-priority', '20'),
}
LOCKSTEP = {'processes': (), 'composed': ('--compose',)}


def install_prefix() -> Path:
    """Return the package prefix: ``$AFR_INSTALL_PREFIX``, else the repository's install."""
    env = os.environ.get('AFR_INSTALL_PREFIX')
    return Path(env) if env else REPO / 'install' / 'adaptive_friction_ros'


@contextlib.contextmanager
def bench_ros_env():
    """Yield the environment of a free ROS domain id (locked while the block runs)."""
    allocator = DomainAllocator(base=int(os.environ.get('AFR_BENCH_DOMAIN_BASE', '60')))
    domain = allocator.acquire()
    try:
        yield ros_env(domain, prefix=install_prefix())
    finally:
        allocator.release(domain)


def run_launcher(env: dict, out: Path, *args: str,
                 wrap: Sequence[str] = ()) -> tuple[dict, dict, str]:
    """
    Run ``launcher ARGS --out OUT --no-plots``; return (metrics, graph.json, stdout).

    ``wrap`` is put before the command (``ip netns exec NS`` runs it in a namespace).
    """
    exe = install_prefix() / 'lib' / 'adaptive_friction_ros' / 'launcher'
    proc = subprocess.run([*wrap, str(exe), *args, '--out', str(out), '--no-plots'],
                          env=env, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f'launcher {" ".join(args)} failed ({proc.returncode}):\n'
                           f'{proc.stdout}\n{proc.stderr}')
    return (json.loads((out / 'metrics.json').read_text()),
            json.loads((out / 'graph.json').read_text()), proc.stdout)


def node_diagnostics(graph: dict) -> dict[str, dict[str, str]]:
    """Return node name (without namespace) -> its last /diagnostics values, from graph.json."""
    return {name.split(':')[0].rsplit('/', 1)[-1]: values
            for name, values in graph.get('diagnostics', {}).items()}


def cycle_costs(graph: dict) -> dict:
    """Return node -> {p50, p99} compute time per cycle (us) from graph.json diagnostics."""
    return {node: {'p50': float(values['cycle_cost_p50_us']),
                   'p99': float(values['cycle_cost_p99_us'])}
            for node, values in node_diagnostics(graph).items()
            if 'cycle_cost_p50_us' in values}


def controller_latency(graph: dict) -> dict | None:
    """Return the controller's own {p50, p99} latency (us) from graph.json, if reported."""
    values = node_diagnostics(graph).get('controller', {})
    if 'latency_p99_us' not in values:
        return None
    return {'p50': float(values['latency_p50_us']), 'p99': float(values['latency_p99_us'])}


def realtime_figures(metrics: dict, graph: dict, out: Path | None = None) -> dict:
    """
    Return the figures of one realtime run from its metrics.json and graph.json.

    With the run's ``out`` directory also ``monitor_lost_messages``: per topic, the
    messages the launcher's (best-effort) monitor missed, from the trace's meta.
    """
    lost = {}
    if out is not None:   # trace.npz's header (core.trace.Trace.save), read without the package
        with np.load(out / 'trace.npz', allow_pickle=False) as data:
            lost = json.loads(str(data['header']))['meta'].get('lost_messages', {})
    timing = metrics['timing']
    rate = timing['control_rate_hz']
    return {
        **{k: timing[k] for k in ('control_rate_hz', 'period_jitter_p99_us', 'latency_p50_us',
                                  'latency_p99_us', 'overruns')},
        'control_rate_error_pct': round(abs(rate - 1000.0) / 10.0, 3) if rate else None,
        'khat_settling_time_s': metrics['khat_settling_time_s'][0],
        'khat_final': metrics['khat_final'][0], 'kc': metrics['kc_final'][0],
        'rms_error': metrics['rms_error'][0],
        'cpu_share': graph['cpu_share'], 'graph_cpu_share': graph['graph_cpu_share'],
        'cycle_cost_us': cycle_costs(graph),
        'controller_latency_us': controller_latency(graph),
        **({'monitor_lost_messages': lost} if out is not None else {}),
    }


@contextlib.contextmanager
def busy_processes(n: int):
    """Run ``n`` busy-looping processes for the duration of the block."""
    procs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                              stdin=subprocess.DEVNULL) for _ in range(n)]
    try:
        yield
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()


def _args(extra: tuple[str, ...], timer: Path) -> list[str]:
    """Return the launcher arguments of an entry (TIMER: the trigger-timer params file)."""
    out: list[str] = []
    for arg in extra:
        out += ['--params', str(timer)] if arg == 'TIMER' else [arg]
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the launcher runs and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='realtime run, s')
    parser.add_argument('--load', type=int, default=0, metavar='N',
                        help='busy processes beside every run (default 0)')
    parser.add_argument('--only', default='', metavar='NAMES',
                        help='comma-separated entries to run (default: all): '
                             + ', '.join(ENTRIES) + ', lockstep')
    opts = parser.parse_args(argv)
    wanted = [n for n in opts.only.split(',') if n] or [*ENTRIES, 'lockstep']
    unknown = sorted(set(wanted) - set(ENTRIES) - {'lockstep'})
    if unknown:
        parser.error(f'unknown entries {", ".join(unknown)}')
    result: dict = {'load_average_1min': os.getloadavg()[0], 'load': opts.load,
                    'scenario': 'fig3a', 'duration_s': opts.duration, 'cpus': os.cpu_count()}
    with bench_ros_env() as env, tempfile.TemporaryDirectory() as tmp, \
            busy_processes(opts.load):
        timer = Path(tmp) / 'timer.yaml'
        timer.write_text('/**/controller:\n  ros__parameters:\n    trigger: timer\n')
        base = ('--scenario', 'fig3a', '--mode', 'realtime', '--duration',
                str(opts.duration))
        for name, extra in ENTRIES.items():
            if name not in wanted:
                continue
            sys.stderr.write(f'-- {name}\n')
            metrics, graph, _ = run_launcher(env, Path(tmp) / name, *base,
                                             *_args(extra, timer))
            result[name] = realtime_figures(metrics, graph, Path(tmp) / name)
        if 'lockstep' in wanted:
            result['lockstep'] = {}
            for name, extra in LOCKSTEP.items():
                sys.stderr.write(f'-- lockstep {name}\n')
                _, graph, text = run_launcher(env, Path(tmp) / f'ls_{name}', '--scenario',
                                              'fig3e', '--mode', 'lockstep', '--duration',
                                              '3', *extra)
                speed = re.search(r'lockstep speed (\d+) steps/s', text)
                result['lockstep'][name] = {
                    'steps_per_s': int(speed.group(1)) if speed else None,
                    'graph_steps_per_s': graph.get('graph_steps_per_s'),
                    'cpu_share': graph['cpu_share'],
                    'cycle_cost_us': cycle_costs(graph)}
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
