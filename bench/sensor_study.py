#!/usr/bin/env python3
"""
Real sensors: khat error, steady-state error and chatter against the sensor, offline.

For fig3a and fig3e (10 s each, 1 ms) this runs ``simulate`` through the plant's sensor
model at each velocity-noise level (standard deviation, m/s, seed 1) and each encoder
resolution (m, finite-difference velocity), twice: with the paper's literal settings, and
with the recommended ones of the README's "Real sensors" section, scaled to the sensor:

* noise sd: estimator and controller ``v_eps`` = 4 sd; for fig3a (kc 50) estimator
  ``k`` = 40, ``mu`` = 0.3 and controller ``rest_push_min`` = 0.07 N (fig3a_noisy), for
  fig3e (kc 500) ``k`` = 30, ``mu`` = 1 and 0.1 N (fig3e_noisy);
* resolution r: the estimator's ``velocity_estimate: difference``, ``v_eps`` = 3 r / dt
  (three velocity quanta) in both, ``k`` = 40, ``rest_push_min`` = 0.1 N.

Per run: ``khat_max_rel_error_after_1s`` (max |khat - kc| / kc over t >= 1 s),
``steady_state_error`` and ``friction_reversals_per_s`` (metrics.json).  Prints one JSON
object and, with ``--figure PNG``, draws the two panels (error and chatter against the
sensor) the README shows.  ``delay`` holds the same figures for the shipped sensor
scenarios at each whole-step measurement delay (``plant.sensor_delay_steps``).  About a
minute and a half here.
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

NOISE = (0.0, 0.005, 0.01, 0.02, 0.04)
#: measurement delays, whole steps of 1 ms, on the shipped sensor scenarios (and fig3a exact)
DELAY_STEPS = (0, 2, 5, 10, 20)
DELAY_SCENARIOS = ('fig3a', 'fig3a_encoder', 'fig3a_noisy', 'fig3e_noisy')
RESOLUTION = (0.0, 1e-6, 1e-5, 3e-5, 1e-4)
DT = 1e-3


#: the recommended gains against velocity noise: (k, mu, rest_push_min) per scenario
NOISE_GAINS = {'fig3a': (40.0, 0.3, 0.07), 'fig3e': (30.0, 1.0, 0.1)}


def noise_settings(sd: float, recommended: bool, name: str) -> list[str]:
    """Return the ``--set`` overrides of one noise level."""
    sets = [f'plant.sensor_velocity_noise=[{sd!r}]', 'plant.sensor_seed=1']
    if recommended and sd > 0.0:
        eps = 4.0 * sd
        k, mu, push = NOISE_GAINS[name]
        sets += [f'estimator.k=[{k!r}]', f'estimator.mu=[{mu!r}]', f'estimator.v_eps=[{eps!r}]',
                 f'controller.v_eps=[{eps!r}]', f'controller.rest_push_min={push!r}']
    return sets


def encoder_settings(resolution: float, recommended: bool, name: str) -> list[str]:
    """Return the ``--set`` overrides of one encoder resolution."""
    if resolution == 0.0:
        return []
    sets = [f'plant.sensor_resolution=[{resolution!r}]', 'plant.sensor_velocity=difference']
    if recommended:
        eps = 3.0 * resolution / DT
        sets += ['estimator.k=[40.0]', 'estimator.velocity_estimate=difference',
                 f'estimator.v_eps=[{eps!r}]', f'controller.v_eps=[{eps!r}]',
                 'controller.rest_push_min=0.1']
    return sets


def figures_of(name: str, sets: list[str]) -> dict:
    """Run one case; return its figures."""
    trace = simulate(load_scenario(name, sets))
    metrics = compute_metrics(trace, source='offline', mode='offline')
    after = trace.window(1.0)
    kc = trace.kc[after, 0]
    worst = float(np.max(np.abs(trace.khat[after, 0] - kc) / np.abs(kc)))
    return {'khat_max_rel_error_after_1s': worst,
            'steady_state_error': metrics['steady_state_error'][0],
            'friction_reversals_per_s': metrics['friction_reversals_per_s'][0]}


def draw(results: dict, path: Path) -> None:
    """Draw khat error and chatter against noise and resolution (literal vs recommended)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex='col')
    for col, (sweep, levels, unit) in enumerate((('noise', NOISE, 'velocity noise sd, m/s'),
                                                 ('encoder', RESOLUTION, 'resolution, m'))):
        where = list(range(len(levels)))          # evenly spaced: 0 (exact) and decades
        for name, style in (('fig3a', '-'), ('fig3e', '--')):
            for choice, colour in (('literal', 'tab:red'), ('recommended', 'tab:blue')):
                rows = results[sweep][name][choice]
                # floors: an exact run's 1e-13 % and 0 reversals would leave the log axes
                err = [max(100.0 * r['khat_max_rel_error_after_1s'], 0.01) for r in rows]
                rev = [max(r['friction_reversals_per_s'], 0.5) for r in rows]
                label = f'{name} {choice}'
                axes[0, col].plot(where, err, style, color=colour, marker='o', label=label)
                axes[1, col].plot(where, rev, style, color=colour, marker='o', label=label)
        axes[0, col].axhline(5.0, color='grey', lw=0.8)
        axes[1, col].axhline(10.0, color='grey', lw=0.8)
        axes[0, col].set_ylabel('max |khat - kc| / kc after 1 s, % (floor 0.01)')
        axes[1, col].set_ylabel('friction reversals per s, last 2 s')
        axes[1, col].set_xlabel(unit + ' (0: exact sensor)')
        axes[1, col].set_xticks(where, [f'{v:g}' for v in levels])
        axes[0, col].set_yscale('log')
        axes[1, col].set_yscale('log')
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Real sensors: the paper's literal settings and the recommended ones")
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main(argv: list[str] | None = None) -> int:
    """Run the study; print its JSON."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--figure', type=Path, help='write the figure to this PNG')
    opts = parser.parse_args(argv)
    results: dict = {'noise': {}, 'encoder': {}, 'noise_levels': NOISE,
                     'resolutions': RESOLUTION}
    for name in ('fig3a', 'fig3e'):
        for sweep, levels, settings in (('noise', NOISE, noise_settings),
                                        ('encoder', RESOLUTION, encoder_settings)):
            out = results[sweep].setdefault(name, {})
            for choice in ('literal', 'recommended'):
                out[choice] = []
                for level in levels:
                    sets = settings(level, choice == 'recommended', name)
                    out[choice].append(figures_of(name, sets))
                    print(f'{name} {sweep} {level:g} {choice}', file=sys.stderr, flush=True)
    results['delay_steps'] = DELAY_STEPS
    results['delay'] = {name: [figures_of(name, [f'plant.sensor_delay_steps={d}'])
                               for d in DELAY_STEPS] for name in DELAY_SCENARIOS}
    if opts.figure:
        draw(results, opts.figure)
    print(json.dumps(results, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
