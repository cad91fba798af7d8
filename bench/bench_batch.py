#!/usr/bin/env python3
"""
Benchmark the vectorised batch engine against separate ``simulate`` calls: fig3a, 10 s, 1 kHz.

Runs ``runs`` (default 100 and 1000) settings of fig3a at once with
:func:`adaptive_friction_ros.batch.engine.run_group` (estimator.k spread over 10..300, the
scenarios loaded beforehand: in-process engine time only, median of ``repeat``; also the
least wall and CPU time, the CPU time being the steadier figure on a shared machine), and the
first ``simulate_runs`` (default 100) of the same settings one ``simulate`` call each.
Prints one JSON line: per batch size the wall time and per-run cost, the simulate total and
per-run cost, the speed-up per run, and the largest difference between the two on the
compared runs (khat, x, v, u); then the arm: ``arm_runs`` (default 100) fig5 settings
(estimator.k of joint 1 spread over 10..300) batched (``repeat`` times), against one
``simulate`` call, with the compiled arm plant (numba) and once with the numpy one
(``arm_numpy_plant_*``; the first call of the compiled one in a process, which loads or
compiles it, is ``arm_first_call_s``).
Timing only; the tests never assert on these numbers.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import statistics
import sys
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from adaptive_friction_ros.batch.engine import run_group  # noqa: E402
from adaptive_friction_ros.batch.groups import build_group  # noqa: E402
from adaptive_friction_ros.core.compiled import version as numba_version  # noqa: E402
from adaptive_friction_ros.core.scenarios import load_scenario  # noqa: E402
from adaptive_friction_ros.simulator import simulate  # noqa: E402
import numpy as np  # noqa: E402


def settings(runs: int) -> list:
    """Return ``runs`` fig3a scenarios with estimator.k spread over [10, 300]."""
    return [load_scenario('fig3a', [f'estimator.k={k!r}'])
            for k in np.linspace(10.0, 300.0, runs).tolist()]


def timed(scenarios: list, repeat: int,
          compiled: bool | None = None) -> tuple[object, list[float], list[float]]:
    """Run the group ``repeat`` times; return (the last BatchRun, wall times, CPU times)."""
    wall, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        out = run_group(scenarios, compiled=compiled)
        cpu.append(time.process_time() - start_cpu)
        wall.append(time.perf_counter() - start)
    return out, wall, cpu


def main(argv: list[str] | None = None) -> int:
    """Run the measurements and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--runs', default='100,1000', help='batch sizes, comma separated')
    parser.add_argument('--simulate-runs', type=int, default=100,
                        help='separate simulate calls to compare with')
    parser.add_argument('--repeat', type=int, default=3,
                        help='batch runs per size and of the arm (median, least)')
    parser.add_argument('--arm-runs', type=int, default=100,
                        help='fig5 runs batched at once (0: skip the arm)')
    ns = parser.parse_args(argv)
    result: dict = {'scenario': 'fig3a', 'steps': load_scenario('fig3a').steps,
                    'python': sys.version.split()[0], 'numpy': np.__version__}
    batch100 = None
    for runs in [int(r) for r in ns.runs.split(',')]:
        scenarios = settings(runs)
        out, samples, cpu = timed(scenarios, ns.repeat)
        wall = statistics.median(samples)
        result[f'batch_{runs}_wall_s'] = round(wall, 4)
        result[f'batch_{runs}_wall_min_s'] = round(min(samples), 4)
        result[f'batch_{runs}_cpu_min_s'] = round(min(cpu), 4)
        result[f'batch_{runs}_per_run_ms'] = round(1e3 * wall / runs, 4)
        if batch100 is None:
            batch100 = (scenarios, out)
    scenarios, out = batch100
    count = min(ns.simulate_runs, len(scenarios))
    worst = 0.0
    start = time.perf_counter()
    traces = [simulate(s) for s in scenarios[:count]]
    total = time.perf_counter() - start
    for i, trace in enumerate(traces):
        for name in ('khat', 'x', 'v', 'u'):
            diff = getattr(out, name)[:, i, :] - getattr(trace, name)
            worst = max(worst, float(np.max(np.abs(diff))))
    result['simulate_runs'] = count
    result['simulate_total_s'] = round(total, 4)
    result['simulate_per_run_ms'] = round(1e3 * total / count, 4)
    first = [k for k in result if k.endswith('_per_run_ms') and k.startswith('batch_')][0]
    result['speedup_per_run'] = round(result['simulate_per_run_ms'] / result[first], 1)
    result['max_abs_difference'] = worst
    if ns.arm_runs:
        arm = [load_scenario('fig5', [f'estimator.k=[{k!r}, 100.0]'])
               for k in np.linspace(10.0, 300.0, ns.arm_runs).tolist()]
        result['numba'] = numba_version()
        result['arm_plant_compiled'] = build_group(arm[:1])['plant'].compiled
        if result['arm_plant_compiled']:
            start = time.perf_counter()
            run_group([load_scenario('fig5', duration=0.01)])
            result['arm_first_call_s'] = round(time.perf_counter() - start, 3)
            numpy_out, numpy_wall, numpy_cpu = timed(arm, 1, compiled=False)
            result[f'arm_numpy_plant_{ns.arm_runs}_wall_s'] = round(numpy_wall[0], 4)
            result[f'arm_numpy_plant_{ns.arm_runs}_cpu_s'] = round(numpy_cpu[0], 4)
        out, samples, cpu = timed(arm, ns.repeat)
        if result['arm_plant_compiled']:
            result['arm_compiled_equals_numpy_plant'] = all(
                np.array_equal(getattr(out, name), getattr(numpy_out, name))
                for name in ('khat', 'x', 'v', 'u'))
        wall = statistics.median(samples)
        start = time.perf_counter()
        trace = simulate(arm[0])
        one = time.perf_counter() - start
        result[f'arm_batch_{ns.arm_runs}_wall_s'] = round(wall, 4)
        result[f'arm_batch_{ns.arm_runs}_wall_min_s'] = round(min(samples), 4)
        result[f'arm_batch_{ns.arm_runs}_cpu_min_s'] = round(min(cpu), 4)
        result['arm_batch_per_run_ms'] = round(1e3 * wall / ns.arm_runs, 2)
        result['arm_simulate_one_run_ms'] = round(1e3 * one, 2)
        result['arm_max_abs_difference'] = max(
            float(np.max(np.abs(getattr(out, name)[:, 0, :] - getattr(trace, name))))
            for name in ('khat', 'x', 'v', 'u'))
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
