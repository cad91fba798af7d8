#!/usr/bin/env python3
"""
Benchmark the periodic laws in realtime: fig6 (kc(t)) and fig8 (kc(x)), 30 s each.

Runs the installed ``launcher --scenario S --mode realtime --duration 30`` ``--runs`` times
per scenario, then once more with ``--load N`` busy processes beside it (default 1), and
reports per run, from the run's trace: ``rms_error_15_30`` (RMS of x - xd over [15, 30] s;
lockstep gives 1.5e-4 on fig6 and 4.7e-5 on fig8), ``khat_within_5pct_last_period``
(share of the last period's samples with |khat - kc| <= 5 % kc; lockstep: 0.93 and 1.0,
the exact law dips at reversals), ``khat_median_rel_error_last_period``, and the timing of
metrics.json.  Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys
import tempfile

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'test'))
sys.path.insert(0, str(REPO / 'bench'))

from adaptive_friction_ros.core.scenarios import load_scenario  # noqa: E402
from bench_realtime import bench_ros_env, busy_processes, run_launcher  # noqa: E402
import numpy as np  # noqa: E402


def figures(out: Path, period: float) -> dict:
    """Return the figures of one run from its trace.npz and metrics.json."""
    from adaptive_friction_ros.core.trace import Trace
    trace = Trace.load(out / 'trace.npz')
    metrics = json.loads((out / 'metrics.json').read_text())
    err = trace.error[trace.window(15.0), 0]
    last = trace.window(trace.t[-1] - period)
    rel = np.abs(trace.khat[last, 0] - trace.kc[last, 0]) / np.abs(trace.kc[last, 0])
    return {'rms_error_15_30': float(np.sqrt(np.mean(err ** 2))),
            'khat_within_5pct_last_period': float(np.mean(rel <= 0.05)),
            'khat_median_rel_error_last_period': float(np.median(rel)),
            'steps': trace.n_steps, **metrics['timing']}


def main(argv: list[str] | None = None) -> int:
    """Run the realtime periodic-law runs and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--runs', type=int, default=3, help='quiet runs per scenario')
    parser.add_argument('--load', type=int, default=1, help='busy processes of the last run')
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--scenarios', default='fig6,fig8')
    parser.add_argument('--params', action='append', default=[], metavar='FILE',
                        help='params file layered over the scenario (launcher --params)')
    parser.add_argument('--compose', action='store_true',
                        help='run the nodes composed in one process (launcher --compose)')
    parser.add_argument('--rt-priority', type=int, default=0, metavar='N',
                        help='SCHED_FIFO priority of the nodes (launcher --rt-priority)')
    opts = parser.parse_args(argv)
    result: dict = {'load_average_1min': os.getloadavg()[0], 'params': opts.params,
                    'compose': opts.compose, 'rt_priority': opts.rt_priority}
    with bench_ros_env() as env, tempfile.TemporaryDirectory() as tmp:
        for name in opts.scenarios.split(','):
            # the last period of the reference (the motion the memory is learnt over)
            period = float(load_scenario(name).params['reference']['period'][0])
            args = ('--scenario', name, '--mode', 'realtime', '--duration',
                    str(opts.duration), *[a for f in opts.params for a in ('--params', f)],
                    *(['--compose'] if opts.compose else []),
                    *(['--rt-priority', str(opts.rt_priority)] if opts.rt_priority else []))
            runs = []
            for i in range(opts.runs + (1 if opts.load else 0)):
                busy = opts.load if i == opts.runs else 0
                out = Path(tmp) / f'{name}{i}'
                with busy_processes(busy):
                    run_launcher(env, out, *args)
                runs.append({'busy_processes': busy, **figures(out, period)})
                print(f'{name} run {i + 1}: {runs[-1]["rms_error_15_30"]:.3g}',
                      file=sys.stderr, flush=True)
            result[name] = runs
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
