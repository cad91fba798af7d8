#!/usr/bin/env python3
"""
Benchmark the offline closed loop in-process: the fig3a scenario, 10 s at 1 kHz.

Prints one JSON object: ``fig3a_wall_s`` (median wall time of ``repeat`` runs of the whole
closed loop, scenario already loaded), ``fig3a_steps``, ``fig3a_steps_per_s``, the min and
max of the runs, and the same for the arm (``fig5``, 10 s, 10 plant substeps per step) as a
heavier case.  Timing only; the tests never assert on these numbers.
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

from adaptive_friction_ros.core.scenarios import load_scenario  # noqa: E402
from adaptive_friction_ros.simulator import simulate  # noqa: E402


def measure(name: str, repeat: int) -> dict:
    """Return the timing entries of ``repeat`` runs of scenario ``name``."""
    scenario = load_scenario(name)
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        trace = simulate(scenario)
        samples.append(time.perf_counter() - start)
    assert trace.n_steps == scenario.steps
    median = statistics.median(samples)
    return {f'{name}_wall_s': round(median, 4), f'{name}_wall_min_s': round(min(samples), 4),
            f'{name}_wall_max_s': round(max(samples), 4), f'{name}_steps': scenario.steps,
            f'{name}_steps_per_s': round(scenario.steps / median)}


def main(argv: list[str] | None = None) -> int:
    """Run the measurements and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--repeat', type=int, default=5, help='runs per scenario (median)')
    ns = parser.parse_args(argv)
    result = {'repeat': ns.repeat, 'python': sys.version.split()[0]}
    result.update(measure('fig3a', ns.repeat))
    result.update(measure('fig5', max(1, ns.repeat // 2)))
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
