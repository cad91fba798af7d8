"""
``sweep``: run a scenario over a grid (or random draws) of settings, batched where possible.

Writes ``OUT/results.csv`` (one row a run: the swept values and every metric of
metrics.json), ``OUT/summary.json`` and heatmaps of khat's settling time, the steady-state
error and the RMS error over the first two axes (one panel per value of the others).
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

from adaptive_friction_ros.batch.grid import grid_runs, GridError, parse_axes, random_runs
from adaptive_friction_ros.batch.runner import plan
from adaptive_friction_ros.batch.sweep import check_axes, load_runs, run_sweep, SweepError
from adaptive_friction_ros.batch.table import flat_row, summary, write_csv
from adaptive_friction_ros.cli.common import fail, ProgressBar, write_json
from adaptive_friction_ros.core.scenarios import list_scenarios

PROG = 'sweep'


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``sweep``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__.split('\n\n')[0],
        epilog='scenarios: ' + ', '.join(list_scenarios()) + '. Example: sweep --scenario '
               'fig3a --grid estimator.k=10:300:30 --grid estimator.mu=0.5,1,2,3 '
               '--grid plant.kc=50,500 --out out/sweep')
    parser.add_argument('--scenario', required=True,
                        help='scenario name (config/scenarios/NAME.yaml) or a YAML path')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='NODE.PARAM=VALUE',
                        help='fixed override for every run (YAML value); repeatable')
    parser.add_argument('--grid', dest='axes', action='append', default=[],
                        metavar='NODE.PARAM=SPEC',
                        help='swept key: a:b:step (inclusive), v1,v2,... or one value; '
                             'repeatable (the first two are the heatmap axes)')
    parser.add_argument('--random', type=int, default=None, metavar='N',
                        help='N random settings instead of the grid (ranges drawn '
                             'uniformly, lists by value)')
    parser.add_argument('--seed', type=int, default=0, help='seed of --random (default 0)')
    parser.add_argument('--jobs', type=int, default=1, metavar='J',
                        help='worker processes (default 1)')
    parser.add_argument('--duration', type=float, default=None,
                        help="run length in s (default: the scenario's)")
    parser.add_argument('--out', type=Path, required=True, help='output directory')
    parser.add_argument('--no-plots', action='store_true', help='skip the heatmaps')
    parser.add_argument('--quiet', action='store_true', help='no progress, no summary line')
    return parser


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``sweep`` console script."""
    ns = build_parser().parse_args(args)
    if ns.jobs < 1:
        fail(PROG, f'--jobs must be >= 1, got {ns.jobs}')
    try:
        axes = parse_axes(ns.axes)
        runs = (random_runs(axes, ns.random, ns.seed) if ns.random is not None
                else grid_runs(axes))
        check_axes(ns.scenario, ns.overrides, axes)
        scenarios = load_runs(ns.scenario, ns.overrides, runs, duration=ns.duration)
    except (GridError, SweepError) as exc:
        fail(PROG, str(exc))
    try:
        ns.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(PROG, f'cannot create {ns.out}: {exc.strerror}')
    work = plan(scenarios)
    fallback: dict[str, int] = {}
    for reason in work.fallback.values():
        fallback[reason] = fallback.get(reason, 0) + 1
    progress = None if ns.quiet else ProgressBar(f'{PROG} {len(runs)} runs')
    start = time.perf_counter()
    try:
        results = run_sweep(scenarios, jobs=ns.jobs, progress=progress)
    except (SweepError, ValueError) as exc:
        fail(PROG, str(exc).splitlines()[0] if str(exc) else repr(exc))
    wall = time.perf_counter() - start
    metrics = [m for m, _ in results]
    rows = [flat_row(i, engine, run, m) for i, (run, (m, engine)) in
            enumerate(zip(runs, results))]
    write_csv(ns.out / 'results.csv', rows)
    figures: list[str] = []
    if not ns.no_plots:
        from adaptive_friction_ros.sweep_plots import write_heatmaps
        figures = write_heatmaps(ns.out, axes=axes, runs=runs, metrics=metrics,
                                 random=ns.random is not None)
    info = summary(scenario=scenarios[0].name, sets=ns.overrides, axes=axes,
                   mode='random' if ns.random is not None else 'grid', rows=rows,
                   metrics=metrics, fallback=fallback, wall_s=wall, figures=figures)
    write_json(ns.out / 'summary.json', info)
    if not ns.quiet:
        wrote = f' and {len(figures)} figures' if figures else ''
        print(f'{PROG}: {len(rows)} runs of {scenarios[0].name} in {wall:.1f} s '
              f'({info["batched"]} batched, {info["simulated"]} through simulate); '
              f'{info["converged"]} settled; wrote {ns.out / "results.csv"}, '
              f'{ns.out / "summary.json"}{wrote}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
