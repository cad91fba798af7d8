#!/usr/bin/env python3
"""
Benchmark the ROS graph: realtime fig3a timing and convergence, lockstep speed.

Runs the installed ``launcher`` (install prefix from ``$AFR_INSTALL_PREFIX``, else
``install/adaptive_friction_ros`` of the repository) on a free ROS domain id:

* ``launcher --scenario fig3a --mode realtime --duration 10``: ``control_rate_hz``,
  ``period_jitter_p99_us``, ``latency_p50_us``, ``latency_p99_us``, ``overruns`` (from
  metrics.json ``timing``), ``khat_settling_time_s`` (|khat - kc| <= 5 % kc for good),
  ``khat_final``, ``kc``;
* the same with ``--params config/realtime.yaml`` (``stuck_learning: raise_only``), under
  ``realtime_yaml``;
* the same with ``--rt-priority 20`` (SCHED_FIFO nodes), under ``rt_priority_20``;
* ``launcher --scenario fig3e --mode lockstep --duration 3``: ``lockstep_steps_per_s``.

Prints one JSON object (also ``load_average_1min`` at the start: the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'test'))

from afr_testing import DomainAllocator, ros_env  # noqa: E402


def _prefix() -> Path:
    env = os.environ.get('AFR_INSTALL_PREFIX')
    return Path(env) if env else REPO / 'install' / 'adaptive_friction_ros'


def run_launcher(env: dict, out: Path, *args: str) -> tuple[dict, str]:
    """Run ``launcher ARGS --out OUT --no-plots``; return (metrics.json, stdout)."""
    exe = _prefix() / 'lib' / 'adaptive_friction_ros' / 'launcher'
    proc = subprocess.run([str(exe), *args, '--out', str(out), '--no-plots'], env=env,
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f'launcher {" ".join(args)} failed ({proc.returncode}):\n'
                           f'{proc.stdout}\n{proc.stderr}')
    return json.loads((out / 'metrics.json').read_text()), proc.stdout


def realtime_figures(metrics: dict) -> dict:
    """Return the figures of one realtime run from its metrics.json."""
    timing = metrics['timing']
    rate = timing['control_rate_hz']
    return {
        'scenario': metrics['scenario'], 'mode': 'realtime',
        'duration_s': metrics['duration_s'],
        **{k: timing[k] for k in ('control_rate_hz', 'period_jitter_p99_us', 'latency_p50_us',
                                  'latency_p99_us', 'overruns')},
        'control_rate_error_pct': abs(rate - 1000.0) / 10.0 if rate else None,
        'khat_settling_time_s': metrics['khat_settling_time_s'][0],
        'khat_final': metrics['khat_final'][0], 'kc': metrics['kc_final'][0],
        'rms_error': metrics['rms_error'][0],
    }


def main(argv: list[str] | None = None) -> int:
    """Run the two launcher runs and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='realtime run, s')
    parser.add_argument('--rt-priority', type=int, default=20,
                        help='SCHED_FIFO priority of the second realtime run (0: skip it)')
    parser.add_argument('--no-lockstep', action='store_true', help='skip the lockstep run')
    opts = parser.parse_args(argv)
    allocator = DomainAllocator(base=int(os.environ.get('AFR_BENCH_DOMAIN_BASE', '60')))
    domain = allocator.acquire()
    result: dict = {'load_average_1min': os.getloadavg()[0]}
    try:
        env = ros_env(domain, prefix=_prefix())
        with tempfile.TemporaryDirectory() as tmp:
            args = ('--scenario', 'fig3a', '--mode', 'realtime', '--duration',
                    str(opts.duration))
            result.update(realtime_figures(run_launcher(env, Path(tmp) / 'rt', *args)[0]))
            result['realtime_yaml'] = realtime_figures(run_launcher(
                env, Path(tmp) / 'rt_yaml', *args, '--params',
                str(REPO / 'config' / 'realtime.yaml'))[0])
            if opts.rt_priority:
                result[f'rt_priority_{opts.rt_priority}'] = realtime_figures(run_launcher(
                    env, Path(tmp) / 'rt_fifo', *args, '--rt-priority',
                    str(opts.rt_priority))[0])
            if not opts.no_lockstep:
                _, text = run_launcher(env, Path(tmp) / 'ls', '--scenario', 'fig3e', '--mode',
                                       'lockstep', '--duration', '3')
                speed = re.search(r'lockstep speed (\d+) steps/s', text)
                result['lockstep_steps_per_s'] = int(speed.group(1)) if speed else None
    finally:
        allocator.release(domain)
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
