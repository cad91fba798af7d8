"""
``simulate``: run a scenario's closed loop offline (no middleware).

Writes ``OUT/metrics.json`` (docs/CONTRACTS.md, ``source: "offline"``), ``OUT/trace.npz`` (t, x, v,
xd, khat, kc, u per joint) and PNG figures (tracking, khat against kc, effort, error).
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

from adaptive_friction_ros.cli.common import fail, ProgressBar, write_json
from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import list_scenarios, load_scenario, ScenarioError
from adaptive_friction_ros.simulator import build_closed_loop

PROG = 'simulate'


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``simulate``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__.split('\n\n')[0],
        epilog='scenarios: ' + ', '.join(list_scenarios()) + '. Example: simulate --scenario '
               'fig3c --set estimator.shape=power --set estimator.k=10 --set estimator.mu=2')
    parser.add_argument('--scenario', required=True,
                        help='scenario name (config/scenarios/NAME.yaml) or a YAML path')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='NODE.PARAM=VALUE',
                        help='override a parameter (YAML value), e.g. estimator.k=100; '
                             'repeatable')
    parser.add_argument('--dt', type=float, default=None,
                        help="control step in s (sets every node's rate_hz; default: the "
                             "scenario's, 0.001)")
    parser.add_argument('--duration', type=float, default=None,
                        help="run length in s (default: the scenario's)")
    parser.add_argument('--out', type=Path, default=None,
                        help='output directory (default: out/simulate/SCENARIO)')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG figures')
    parser.add_argument('--quiet', action='store_true', help='no summary, no progress')
    return parser


def summary_lines(metrics: dict) -> list[str]:
    """Return a short human-readable summary of a metrics dict."""
    lines = []
    for j, name in enumerate(metrics['joints']):
        t5 = metrics['khat_settling_time_s'][j]
        sse = metrics['steady_state_error'][j]
        lines.append(
            f'  {name}: rms error {metrics["rms_error"][j]:.4g}, second half '
            f'{metrics["rms_error_second_half"][j]:.4g}'
            + (f', steady-state {sse:.3g}' if sse is not None else '')
            + f', khat {metrics["khat_final"][j]:.4g} (kc {metrics["kc_final"][j]:.4g}), '
            + ('settled (5 %) at ' + f'{t5:.3g} s' if t5 is not None else 'never settled'))
    return lines


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``simulate`` console script."""
    ns = build_parser().parse_args(args)
    try:
        scenario = load_scenario(ns.scenario, ns.overrides, dt=ns.dt, duration=ns.duration)
    except ScenarioError as exc:
        fail(PROG, str(exc))
    out = ns.out or Path('out') / 'simulate' / scenario.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(PROG, f'cannot create {out}: {exc.strerror}')
    progress = None if ns.quiet or scenario.steps < 20000 else ProgressBar(scenario.name)
    try:
        loop = build_closed_loop(scenario)
    except ValueError as exc:   # a parameter combination the core objects refuse
        fail(PROG, f'{scenario.name}: {str(exc).splitlines()[0] if str(exc) else exc!r}')
    start = time.perf_counter()
    trace = loop.run(scenario.steps, progress=progress)
    elapsed = time.perf_counter() - start
    metrics = compute_metrics(trace, source='offline', mode='offline')
    write_json(out / 'metrics.json', metrics)
    trace.save(out / 'trace.npz')
    figures = []
    if not ns.no_plots:
        from adaptive_friction_ros.plots import write_figures
        figures = write_figures(trace, out)
    if not ns.quiet:
        print(f'{scenario.name}: {scenario.steps} steps of {scenario.dt * 1e3:g} ms '
              f'simulated in {elapsed:.2f} s ({trace.meta["estimator"]})')
        print('\n'.join(summary_lines(metrics)))
        print(f'  wrote {out / "metrics.json"}, {out / "trace.npz"}'
              + (f' and {len(figures)} figures' if figures else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
