"""
``reproduce``: run every paper scenario offline and judge the paper's claims.

Writes ``OUT/REPORT.md`` (one row per claim of figures 2-9: the paper's words, the value
EQUATIONS.md expects, our criterion, our number, a verdict), ``OUT/results.json``, and per
scenario ``OUT/SCENARIO/metrics.json`` with its figures, plus comparison figures in ``OUT/``.
Exit code 0 when every claim is reproduced, 1 when one is not, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import shlex
import sys

from adaptive_friction_ros import reproduction
from adaptive_friction_ros.cli.common import fail, write_json
from adaptive_friction_ros.core.scenarios import list_scenarios, ScenarioError

PROG = 'reproduce'


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``reproduce``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__.split('\n\n')[0],
        epilog='Examples: reproduce --out out/reproduce; reproduce --dt 1e-4 --no-plots; '
               'reproduce --scenarios fig3a,fig4a; reproduce --readme README.md')
    parser.add_argument('--out', type=Path, default=Path('out') / 'reproduce',
                        help='output directory (default: out/reproduce)')
    parser.add_argument('--dt', type=float, default=None,
                        help='control step in s for every scenario (default: 0.001)')
    parser.add_argument('--scenarios', default=None, metavar='A,B,...',
                        help='run only these scenarios (claims needing others are "not run")')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG figures')
    parser.add_argument('--readme', type=Path, default=None, metavar='FILE',
                        help='also replace the results block of FILE (between '
                             f'{reproduction.README_BEGIN} and {reproduction.README_END})')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    return parser


def _figures(runs, out: Path) -> list[str]:
    from adaptive_friction_ros.plots import write_comparison, write_figures

    written = []
    for stem, (names, what, title) in reproduction.COMPARISONS.items():
        if all(n in runs for n in names):
            path = write_comparison({n: runs[n].trace for n in names}, out / f'{stem}.png',
                                    what=what, title=title)
            written.append(path.name)
    for name, run in runs.items():
        write_figures(run.trace, out / name, title=name)
    return written


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``reproduce`` console script."""
    argv = sys.argv[1:] if args is None else list(args)
    ns = build_parser().parse_args(argv)
    names = list(reproduction.SCENARIOS)
    if ns.scenarios:
        names = [n.strip() for n in ns.scenarios.split(',') if n.strip()]
        known = list_scenarios()
        unknown = [n for n in names if n not in known]
        if unknown:
            fail(PROG, f'unknown scenario {unknown[0]!r}; known: {", ".join(known)}')
    if ns.dt is not None and not (ns.dt > 0):
        fail(PROG, f'--dt must be > 0 s, not {ns.dt}')
    if ns.readme is not None:
        if not ns.readme.is_file():
            fail(PROG, f'--readme {ns.readme}: no such file')
        try:
            reproduction.readme_block(ns.readme.read_text())
        except ValueError as exc:
            fail(PROG, f'--readme {ns.readme}: {exc}')
    try:
        ns.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(PROG, f'cannot create {ns.out}: {exc.strerror}')

    def progress(i: int, total: int, run) -> None:
        if not ns.quiet:
            print(f'[{i}/{total}] {run.scenario.name}: {run.trace.n_steps} steps in '
                  f'{run.wall_s:.2f} s', flush=True)

    try:
        runs = reproduction.run_scenarios(names, dt=ns.dt, on_done=progress)
    except ScenarioError as exc:
        fail(PROG, str(exc))
    for name, run in runs.items():
        write_json(ns.out / name / 'metrics.json', run.metrics)
    figures = [] if ns.no_plots else _figures(runs, ns.out)
    findings = reproduction.judge(runs)
    command = ' '.join([PROG] + [shlex.quote(a) for a in argv])
    report = reproduction.render_report(runs, findings, command=command, figures=figures)
    (ns.out / 'REPORT.md').write_text(report)
    write_json(ns.out / 'results.json', {
        'command': command,
        'claims': [{'figure': c.figure, 'criterion': c.criterion, 'measured': f.measured,
                    'verdict': reproduction.verdict(f)} for c, f in findings],
        'scenarios': {name: run.metrics for name, run in runs.items()},
    })
    if ns.readme is not None:
        table = reproduction.render_table(findings)
        try:
            ns.readme.write_text(reproduction.update_readme(ns.readme.read_text(), table,
                                                            command=command))
        except ValueError as exc:
            fail(PROG, f'--readme {ns.readme}: {exc}')
    failed = [c.figure for c, f in findings if f.passed is False]
    judged = sum(1 for _, f in findings if f.passed is not None)
    print(f'{judged - len(failed)} of {judged} claims reproduced; wrote {ns.out / "REPORT.md"}'
          + (f'; NOT reproduced: {", ".join(failed)}' if failed else ''))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
