#!/usr/bin/env python3
"""
Speed of ``analyze --estimate``: replaying 10 s of recorded states through many settings.

The states are those of offline fig3a and fig5 runs (10 000 states each, what a lockstep
bag of them holds).  For S settings of the Lyapunov law (shapes, k, mu over a grid) it times
the batch over settings (:class:`adaptive_friction_ros.core.lyapunov_batch.LyapunovBatch`)
and one estimator object per setting (the loop), checks that both agree to 1e-12, and prints
one JSON object: per scenario and S the seconds of each, the cost per setting and the
speed-up.  The loop is timed on at most ``--loop-max`` settings and its per-setting cost
scaled.  Timing numbers only: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import time

from adaptive_friction_ros.bag.from_trace import applied_effort
from adaptive_friction_ros.core.replay import replay
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np


def _states(name: str):
    scenario = load_scenario(name)
    trace = simulate(scenario)
    u = applied_effort(np.asarray(trace.u), scenario.params['plant']['effort_limit'])
    stamps = np.arange(len(trace.t), dtype=np.int64) * scenario.dt_ns
    return scenario, stamps, np.asarray(trace.x), np.asarray(trace.v), u


def _settings(base: dict, count: int) -> list[dict]:
    n = len(base['joints'])
    shapes = ('exponential', 'power', 'log_sigmoid')
    out = []
    for i in range(count):
        p = dict(base)
        p['shape'] = [shapes[i % 3]] * n
        p['k'] = [10.0 + 290.0 * ((i * 7) % count) / max(count - 1, 1)] * n
        p['mu'] = [(0.5, 1.0, 2.0, 3.0)[(i // 3) % 4]] * n
        out.append(p)
    return out


def main() -> None:
    """Time the batch and the loop; print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--counts', default='1,10,100')
    parser.add_argument('--loop-max', type=int, default=10)
    args = parser.parse_args()
    result = {}
    for name in ('fig3a', 'fig5'):
        scenario, stamps, x, v, u = _states(name)
        rows = []
        for count in (int(c) for c in args.counts.split(',')):
            sections = _settings(scenario.params['estimator'], count)
            t0 = time.perf_counter()
            batched = replay(sections, stamps, x, v, u)
            t_batch = time.perf_counter() - t0
            timed = sections[:args.loop_max]
            t0 = time.perf_counter()
            looped = replay(timed, stamps, x, v, u, batch=False)
            per_loop = (time.perf_counter() - t0) / len(timed)
            worst = float(np.max(np.abs(batched.khat[:len(timed)] - looped.khat)
                                 / np.maximum(1.0, np.abs(looped.khat))))
            rows.append({'settings': count, 'batch_s': round(t_batch, 4),
                         'batch_per_setting_ms': round(1e3 * t_batch / count, 3),
                         'loop_per_setting_ms': round(1e3 * per_loop, 3),
                         'loop_s_scaled': round(per_loop * count, 3),
                         'speedup': round(per_loop * count / t_batch, 1),
                         'max_rel_diff': worst})
        result[name] = {'states': int(len(stamps)), 'joints': len(scenario.joints),
                        'runs': rows}
    print(json.dumps(result))


if __name__ == '__main__':
    main()
