#!/usr/bin/env python3
"""
Offline: what a command applied 0-3 control cycles late does to the periodic laws.

A realtime loop applies each command a cycle or two after the state it was built from
(bench_realtime.py measures the latency).  This replays fig6 and fig8 offline with the
command delayed by d cycles, for the exact law and with ``memory_filter`` /
``memory_projection``, and reports the RMS tracking error over [15, 30] s and max |khat|
(inf: the run diverged).  Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

VARIANTS = {
    'exact': (),
    'filter': ('estimator.memory_filter=true',),
    'projection': ('estimator.memory_projection=true',),
    'filter+projection': ('estimator.memory_filter=true', 'estimator.memory_projection=true'),
}


def run(name: str, overrides, delay: int) -> dict:
    """Return RMS e [15, 30] s and max |khat| of one delayed run."""
    from adaptive_friction_ros.core.scenarios import load_scenario
    from adaptive_friction_ros.core.timebase import seconds
    from adaptive_friction_ros.simulator import build_closed_loop
    scenario = load_scenario(name, overrides, duration=30.0)
    loop = build_closed_loop(scenario)
    plant, reference = loop.plant, loop.reference
    estimator, controller = loop.estimator, loop.controller
    pending = [[0.0] * plant.n] * delay
    errors, khat_max, last = [], 0.0, None
    for _ in range(scenario.steps):
        t = seconds(plant.t_ns)
        dt = 0.0 if last is None else seconds(plant.t_ns - last)
        last = plant.t_ns
        ref = reference.sample(t)
        khat = estimator.update(t=t, dt=dt, x=plant.x, v=plant.v, u=plant.u_applied, ref=ref)
        errors.append(plant.x[0] - ref[0][0])
        khat_max = max(khat_max, abs(khat[0]))
        pending.append(controller.compute(x=plant.x, v=plant.v, ref=ref, khat=khat))
        plant.step(pending.pop(0), scenario.dt_ns)
        if not math.isfinite(plant.x[0]) or abs(plant.x[0]) > 1e6:
            return {'rms_error_15_30': None, 'max_abs_khat': None, 'diverged': True}
    err = np.asarray(errors[int(15.0 / scenario.dt):])
    return {'rms_error_15_30': float(np.sqrt(np.mean(err ** 2))), 'max_abs_khat': khat_max,
            'diverged': False}


def main(argv: list[str] | None = None) -> int:
    """Run every scenario, variant and delay; print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--delays', default='0,1,2,3')
    opts = parser.parse_args(argv)
    delays = [int(d) for d in opts.delays.split(',')]
    result: dict = {}
    for name in ('fig6', 'fig8'):
        for variant, overrides in VARIANTS.items():
            if name == 'fig8' and 'filter' in variant:
                continue        # memory_filter is a periodic-law (time) option
            result[f'{name} {variant}'] = {d: run(name, overrides, d) for d in delays}
            print(f'{name} {variant} done', file=sys.stderr, flush=True)
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
