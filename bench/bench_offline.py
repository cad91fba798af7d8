#!/usr/bin/env python3
"""
Benchmark the offline closed loop in-process: fig3a (10 s), fig5 (10 s) and fig6 (30 s).

Prints one JSON object: ``fig3a_wall_s`` (median wall time of ``repeat`` runs of the whole
closed loop, scenario already loaded), ``fig3a_steps``, ``fig3a_steps_per_s``, the min and
max of the runs, ``fig3a_us_per_step`` (from the min), and the same for the arm (``fig5``,
10 s, 10 plant substeps per step) and the periodic law (``fig6``, 30 s, 10 substeps of
kc(t)).  ``*_cpu_min_s`` is the least process CPU time of the runs (less
sensitive than the wall time to other processes on a shared machine), ``*_general_min_s``
the min of the same runs on the general n-joint path
(``ClosedLoop.run(fast=False)``), and ``float_loop_min_s`` a plain float loop of fig3a's
physics (the single-mass closed-form step with the same laws written inline), the floor to
compare fig3a with (``float_loop_recorded_min_s``: the same loop keeping the trace's
columns).  ``numba``: its version when installed (the arm plant's substeps are then
compiled, ``sim_plant.arm_scalar_step.scalar_arm_step``, and fig6's kc(t) substeps and kc
column, ``sim_plant.mass_kernel``; the first fig5 and fig6 runs load or compile them, so
their max is not a step cost).  Timing only; the tests never assert on these
numbers.
"""

from __future__ import annotations

import argparse
from array import array
import json
import math
from pathlib import Path
import statistics
import sys
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from adaptive_friction_ros.core.compiled import version as numba_version  # noqa: E402
from adaptive_friction_ros.core.scenarios import load_scenario  # noqa: E402
from adaptive_friction_ros.simulator import build_closed_loop, simulate  # noqa: E402


def _times(run, repeat: int, cpu: list[float] | None = None) -> list[float]:
    """Return the wall times of ``repeat`` runs (s); their CPU times go to ``cpu``."""
    samples = []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        run()
        samples.append(time.perf_counter() - start)
        if cpu is not None:
            cpu.append(time.process_time() - start_cpu)
    return samples


def measure(name: str, repeat: int) -> dict:
    """Return the timing entries of ``repeat`` runs of scenario ``name``."""
    scenario = load_scenario(name)
    cpu: list[float] = []
    samples = _times(lambda: simulate(scenario), repeat, cpu)
    general = _times(lambda: build_closed_loop(scenario).run(scenario.steps, fast=False),
                     max(1, repeat // 2))
    median = statistics.median(samples)
    return {f'{name}_wall_s': round(median, 4), f'{name}_wall_min_s': round(min(samples), 4),
            f'{name}_wall_max_s': round(max(samples), 4), f'{name}_steps': scenario.steps,
            f'{name}_steps_per_s': round(scenario.steps / median),
            f'{name}_us_per_step': round(1e6 * min(samples) / scenario.steps, 2),
            f'{name}_cpu_min_s': round(min(cpu), 4),
            f'{name}_general_min_s': round(min(general), 4)}


def float_loop(steps: int, *, record: bool = False) -> float:
    """
    Run fig3a's physics and laws as one plain float loop; return the final position.

    With ``record`` the loop also keeps the eight per-step columns a trace holds, as the
    closed loop does (``array('d')`` appends).
    """
    m, kc, dt, k, mu, g1, g2 = 1.0, 50.0, 1e-3, 135.0, 1.0, 200.0, 20.0
    x = v = khat = u_prev = 0.0
    exp = math.exp
    rows = [array('d') for _ in range(8)]
    px, pv, pxd, pvd, pad, pk, pkc, pu = (r.append for r in rows)
    for i in range(steps):
        t = i * dt
        xd = 1.0 if (t / 2.0) % 1.0 < 0.5 else -1.0
        u = -g1 * (x - xd) - g2 * v
        s = (1.0 if v > 0.0 else -1.0) if v != 0.0 else (1.0 if u > 0.0 else -1.0)
        u += khat * s
        if record:
            px(x)
            pv(v)
            pxd(xd)
            pvd(0.0)
            pad(0.0)
            pk(khat)
            pkc(kc)
            pu(u)
        v0 = v
        if v != 0.0:                          # the closed-form Coulomb step
            a = (u - (kc if v > 0.0 else -kc)) / m
            x, v = x + v * dt + 0.5 * a * dt * dt, v + a * dt
        elif abs(u) > kc:
            a = (u - (kc if u > 0.0 else -kc)) / m
            x, v = x + 0.5 * a * dt * dt, a * dt
        if v != 0.0:                          # the exponential estimator's chord update
            s1, w0, w1 = (1.0 if v > 0.0 else -1.0), abs(v0), abs(v)
            sigma = k * mu * exp(-mu * w0) if w0 == w1 else (
                -k * exp(-mu * w0) * math.expm1(-mu * (w1 - w0)) / (w1 - w0))
            khat += sigma * ((s1 * u - khat) * dt / m - s1 * (v - v0))
            khat = min(max(khat, 0.0), 1e4)
        u_prev = u
    return x + u_prev


def main(argv: list[str] | None = None) -> int:
    """Run the measurements and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--repeat', type=int, default=5,
                        help='runs per scenario (median; min reported too)')
    ns = parser.parse_args(argv)
    result = {'repeat': ns.repeat, 'python': sys.version.split()[0]}
    result['numba'] = numba_version()
    result.update(measure('fig3a', ns.repeat))
    result.update(measure('fig5', ns.repeat))
    result.update(measure('fig6', ns.repeat))
    cpu: list[float] = []
    floor = _times(lambda: float_loop(10000), ns.repeat, cpu)
    result['float_loop_min_s'] = round(min(floor), 4)
    result['float_loop_cpu_min_s'] = round(min(cpu), 4)
    recorded = _times(lambda: float_loop(10000, record=True), ns.repeat)
    result['float_loop_recorded_min_s'] = round(min(recorded), 4)
    result['fig3a_over_float_loop'] = round(result['fig3a_wall_min_s'] / min(floor), 2)
    result['fig3a_over_float_loop_recorded'] = round(result['fig3a_wall_min_s'] / min(recorded),
                                                     2)
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
