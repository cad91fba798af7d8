"""
Reproduce the paper's figures 2-9 from our own offline runs and judge each claim.

:func:`run_scenarios` simulates every scenario of docs/CONTRACTS.md; the claims of
:mod:`adaptive_friction_ros.claims` state what the paper (and the corrected EQUATIONS.md
section 5) says about each figure, the numeric criterion we hold our runs to (issue 2), and
how to measure it; :func:`judge` applies them;
:func:`render_report` and :func:`render_table` turn the findings into ``REPORT.md`` and the
README results block.  ``reproduce`` (:mod:`adaptive_friction_ros.cli.reproduce`) is the thin
command-line shell.  No rclpy: this runs the numpy core only.
"""

from __future__ import annotations

import time
from typing import Callable, Iterable, Mapping, Sequence

from adaptive_friction_ros.claims import _fmt, Claim, CLAIMS, Finding, Run
from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate

#: Every scenario of docs/CONTRACTS.md, in the order of the paper's figures.
SCENARIOS = (
    'fig2_nocomp', 'fig2_nofriction', 'fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c', 'fig4e',
    'fig5', 'fig5_nocomp', 'fig5_fast', 'fig6', 'fig6_gradient', 'fig8', 'fig8_gradient',
    'fig3a_encoder', 'fig3a_noisy', 'fig3e_noisy', 'fig5_encoder',
)

#: Comparison figures: file stem -> (scenarios, what, title).
COMPARISONS: Mapping[str, tuple[tuple[str, ...], str, str]] = {
    'fig2_tracking': (('fig2_nofriction', 'fig2_nocomp', 'fig3a'), 'x',
                      'Fig. 2: no friction, no compensation, proposed estimator'),
    'fig3a_vs_fig4a_khat': (('fig3a', 'fig4a'), 'khat', 'kc=50, A=1: proposed vs F-P'),
    'fig3c_vs_fig4c_khat': (('fig3c', 'fig4c'), 'khat', 'kc=50, A=0.1: proposed vs F-P'),
    'fig3e_vs_fig4e_khat': (('fig3e', 'fig4e'), 'khat', 'kc=500, A=1: proposed vs F-P'),
    'fig5_tracking': (('fig5', 'fig5_nocomp'), 'x', 'Fig. 5: two-link arm'),
    'fig6_vs_gradient_error': (('fig6', 'fig6_gradient'), 'error',
                               'Fig. 6/7: periodic law vs gradient law, kc(t)'),
    'fig8_vs_gradient_error': (('fig8', 'fig8_gradient'), 'error',
                               'Fig. 8/9: state table vs gradient law, kc(x)'),
}


def run_scenario(name: str, *, dt: float | None = None, overrides: Sequence[str] = ()) -> Run:
    """Simulate one scenario (optionally at control step ``dt`` [s]); return its Run."""
    scenario = load_scenario(name, overrides, dt=dt)
    start = time.perf_counter()
    trace = simulate(scenario)
    wall = time.perf_counter() - start
    return Run(scenario, trace, compute_metrics(trace, source='offline', mode='offline'), wall)


def run_scenarios(names: Iterable[str] = SCENARIOS, *, dt: float | None = None,
                  on_done: Callable[[int, int, Run], None] | None = None) -> dict[str, Run]:
    """Simulate each scenario (optionally at control step ``dt`` [s]); return name -> Run."""
    names = list(names)
    runs: dict[str, Run] = {}
    for i, name in enumerate(names):
        run = runs[name] = run_scenario(name, dt=dt)
        if on_done is not None:
            on_done(i + 1, len(names), run)
    return runs


def judge(runs: Mapping[str, Run],
          claims: Sequence[Claim] = CLAIMS) -> list[tuple[Claim, Finding]]:
    """Apply every claim to the runs (a claim whose scenarios were not run is not judged)."""
    out = []
    for claim in claims:
        if all(n in runs for n in claim.needs):
            out.append((claim, claim.check(runs)))
        else:
            missing = ', '.join(n for n in claim.needs if n not in runs)
            out.append((claim, Finding(f'not run ({missing})', None)))
    return out


def verdict(finding: Finding) -> str:
    """Return the verdict word of a finding."""
    return {True: 'reproduced', False: 'NOT reproduced', None: 'not run'}[finding.passed]


def render_table(findings: Sequence[tuple[Claim, Finding]]) -> str:
    """Return the claims table (Markdown) shared by REPORT.md and the README."""
    rows = ['| figure | the paper says | expected (EQUATIONS.md 5) | our criterion | ours '
            '| verdict |', '|---|---|---|---|---|---|']
    for claim, finding in findings:
        cells = (claim.figure, claim.paper, claim.expected, claim.criterion, finding.measured,
                 verdict(finding))
        rows.append('| ' + ' | '.join(c.replace('|', '\\|') for c in cells) + ' |')
    return '\n'.join(rows)


def _metrics_table(runs: Mapping[str, Run]) -> str:
    rows = ['| scenario | estimator | dt [s] | steps | wall [s] | khat settling [s] | '
            'steady-state error | RMS error, 2nd half | khat final (kc final) |',
            '|---|---|---|---|---|---|---|---|---|']

    def joined(values, digits=3):
        return ' / '.join(_fmt(v, digits) for v in values)

    for name, run in runs.items():
        m = run.metrics
        sse = m['steady_state_error']
        rows.append(
            f'| {name} | {run.trace.meta.get("estimator", "")} | {m["dt_s"]:g} | '
            f'{run.trace.n_steps} | {run.wall_s:.2f} | {joined(m["khat_settling_time_s"])} '
            f'| {"n/a" if all(v is None for v in sse) else joined(sse)} | '
            f'{joined(m["rms_error_second_half"])} | '
            + ' / '.join(f'{k:.4g} ({c:.4g})' for k, c in zip(m['khat_final'], m['kc_final']))
            + ' |')
    return '\n'.join(rows)


def render_report(runs: Mapping[str, Run], findings: Sequence[tuple[Claim, Finding]], *,
                  command: str, figures: Sequence[str] = ()) -> str:
    """Return REPORT.md: claims, per-scenario metrics and the figures written."""
    passed = sum(1 for _, f in findings if f.passed)
    judged = sum(1 for _, f in findings if f.passed is not None)
    dts = sorted({run.metrics['dt_s'] for run in runs.values()})
    lines = [
        "# Reproduction of the paper's figures 2-9",
        '',
        f'Produced by `{command}` (offline closed loop, control step '
        f'{", ".join(f"{d:g}" for d in dts)} s). {passed} of {judged} claims reproduced.',
        'The paper prints no numbers: "expected" is what EQUATIONS.md section 5 says a correct '
        'implementation reaches; "our criterion" is the bound our tests hold the runs to. '
        't5 = time after which khat stays within 5 % of kc; A = square-wave amplitude. '
        "Figs. 7 and 9 are Ahn and Chen's methods; the constant-parameter gradient law "
        'stands in as the baseline there.',
        '',
        render_table(findings),
        '',
        '## Per-scenario metrics (metrics.json of each run)',
        '',
        _metrics_table(runs),
    ]
    if figures:
        lines += ['', '## Figures', '']
        lines += [f'![{name}]({name})' for name in figures]
    return '\n'.join(lines) + '\n'


README_BEGIN = '<!-- reproduce:begin -->'
README_END = '<!-- reproduce:end -->'


def readme_block(text: str) -> tuple[int, int]:
    """Return the span of the results block in ``text`` (ValueError when it has none)."""
    start, end = text.find(README_BEGIN), text.find(README_END)
    if start < 0 or end < start:
        raise ValueError(f'no {README_BEGIN} ... {README_END} block')
    return start, end


def update_readme(text: str, table: str, *, command: str) -> str:
    """Return ``text`` with the block between the reproduce markers replaced by ``table``."""
    start, end = readme_block(text)
    block = f'{README_BEGIN}\n_Generated by `{command}`._\n\n{table}\n'
    return text[:start] + block + text[end:]
