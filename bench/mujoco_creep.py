#!/usr/bin/env python3
"""
MuJoCo's soft dry friction against the estimator: khat with and without the remedy.

MuJoCo makes ``frictionloss`` a soft constraint: under a force below it a joint creeps
(1 kg slider, frictionloss 50, 40 N: about 0.04 m/s), and even with the noslip solver a
joint coming to rest keeps a velocity that decays by a factor per step but is never 0.  An
estimator that takes v = 0 as rest sees both as motion and learns the held effort as the
friction.  This runs ``fig3a_mujoco`` (slider, frictionloss 50) with a square wave of
amplitude ``--amplitude`` (0.1 m) for combinations of the plant's ``noslip_iterations``
(-1 = the MJCF's 0, or 10) and ``friction_timeconst`` (0 = the MJCF's 0.02 s, or 2e-4 s =
two MuJoCo steps) and of the estimator's and controller's velocity dead zone ``v_eps``
(m/s), and prints one JSON object (one line): per run the final khat,
min and max khat over t >= 2 s, the khat settling time (5 %) and the steady-state error.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from adaptive_friction_ros.core.metrics import compute_metrics  # noqa: E402
from adaptive_friction_ros.core.scenarios import load_scenario  # noqa: E402
from adaptive_friction_ros.simulator import simulate  # noqa: E402
import numpy as np  # noqa: E402

#: (noslip_iterations, friction_timeconst, v_eps): the MJCF as written, each remedy alone,
#: and together
SETTINGS = ((-1, 0.0, 0.0), (-1, 0.0, 1e-3), (-1, 0.0, 1e-2), (-1, 0.0, 5e-2),
            (10, 0.0, 0.0), (10, 0.0, 1e-2), (-1, 2e-4, 0.0), (-1, 2e-4, 1e-3),
            (10, 2e-4, 0.0), (10, 2e-4, 1e-3))


def run(scenario: str, amplitude: float, noslip: int, timeconst: float, v_eps: float,
        duration: float) -> dict:
    """Run one combination and return its numbers."""
    sets = [f'reference.amplitude=[{amplitude!r}]', f'plant.noslip_iterations={noslip}',
            f'plant.friction_timeconst={timeconst!r}',
            f'estimator.v_eps=[{v_eps!r}]', f'controller.v_eps=[{v_eps!r}]']
    trace = simulate(load_scenario(scenario, sets, duration=duration))
    metrics = compute_metrics(trace, source='offline', mode='offline')
    late = trace.t >= 2.0
    khat = trace.khat[:, 0]
    return {'noslip_iterations': noslip, 'friction_timeconst': timeconst, 'v_eps': v_eps,
            'khat_final': float(khat[-1]),
            'khat_min_after_2s': float(np.min(khat[late])),
            'khat_max_after_2s': float(np.max(khat[late])),
            'kc': float(trace.kc[-1, 0]),
            'khat_settling_time_s': metrics['khat_settling_time_s'][0],
            'steady_state_error': metrics['steady_state_error'][0]}


def main() -> int:
    """Run the study and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--scenario', default='fig3a_mujoco')
    parser.add_argument('--amplitude', type=float, default=0.1)
    parser.add_argument('--duration', type=float, default=10.0)
    ns = parser.parse_args()
    runs = [run(ns.scenario, ns.amplitude, *setting, ns.duration) for setting in SETTINGS]
    print(json.dumps({'scenario': ns.scenario, 'amplitude': ns.amplitude, 'runs': runs}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
