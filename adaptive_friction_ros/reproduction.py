"""
Reproduce the paper's figures 2-9 from our own offline runs and judge each claim.

:func:`run_scenarios` simulates every scenario of docs/CONTRACTS.md; :data:`CLAIMS` states what the
paper (and the corrected EQUATIONS.md section 5) says about each figure, the numeric
criterion we hold our runs to (issue 2), and how to measure it; :func:`judge` applies them;
:func:`render_report` and :func:`render_table` turn the findings into ``REPORT.md`` and the
README results block.  ``reproduce`` (:mod:`adaptive_friction_ros.cli.reproduce`) is the thin
command-line shell.  No rclpy: this runs the numpy core only.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable, Iterable, Mapping, Sequence

from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario, Scenario
from adaptive_friction_ros.core.trace import Trace
from adaptive_friction_ros.simulator import simulate
import numpy as np

#: Every scenario of docs/CONTRACTS.md, in the order of the paper's figures.
SCENARIOS = (
    'fig2_nocomp', 'fig2_nofriction', 'fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c', 'fig4e',
    'fig5', 'fig5_nocomp', 'fig5_fast', 'fig6', 'fig6_gradient', 'fig8', 'fig8_gradient',
    'fig3a_encoder', 'fig3e_noisy',
)

#: Steady-state error bound of a tracking case, as a fraction of the square-wave amplitude.
SSE_BOUND = 5e-4


@dataclass
class Run:
    """One simulated scenario: its trace, its metrics.json dict and the wall time [s]."""

    scenario: Scenario
    trace: Trace
    metrics: dict
    wall_s: float

    @property
    def amplitude(self) -> float:
        """Square-wave amplitude A of joint 0 (the unit of the steady-state bounds)."""
        return float(np.atleast_1d(self.scenario.params['reference']['amplitude'])[0])

    def rms_window(self, t0: float, t1: float | None = None) -> list[float]:
        """RMS tracking error per joint over ``t0 <= t < t1`` [position unit]."""
        err = self.trace.error[self.trace.window(t0, t1)]
        return [float(v) for v in np.sqrt(np.mean(err ** 2, axis=0))]


@dataclass
class Finding:
    """The outcome of one claim: what we measured (text) and whether the criterion holds."""

    measured: str
    passed: bool | None  # None: a scenario it needs was not run


@dataclass(frozen=True)
class Claim:
    """A statement of the paper about one figure, with the criterion that tests it."""

    figure: str
    paper: str
    expected: str
    criterion: str
    needs: tuple[str, ...]
    check: Callable[[Mapping[str, Run]], Finding]


def _fmt(value: float | None, digits: int = 3) -> str:
    return 'never' if value is None else f'{value:.{digits}g}'


def _tracking(name: str, t5_max: float) -> Callable[[Mapping[str, Run]], Finding]:
    def check(runs: Mapping[str, Run]) -> Finding:
        run = runs[name]
        t5 = run.metrics['khat_settling_time_s'][0]
        sse = run.metrics['steady_state_error'][0]
        bound = SSE_BOUND * run.amplitude
        ok = t5 is not None and t5 < t5_max and sse is not None and sse < bound
        return Finding(f't5 {_fmt(t5)} s, steady-state error {_fmt(sse)}', ok)
    return check


def _stuck(name: str) -> Callable[[Mapping[str, Run]], Finding]:
    def check(runs: Mapping[str, Run]) -> Finding:
        run = runs[name]
        t5 = run.metrics['khat_settling_time_s'][0]
        x_max = float(np.max(np.abs(run.trace.x[run.trace.window(0.0, 5.0), 0])))
        ok = t5 is None and x_max < 0.5 * run.amplitude
        return Finding(f't5 {_fmt(t5)}, max |x| over [0, 5] s {x_max:.3g} '
                       f'(A = {run.amplitude:g})', ok)
    return check


def _sse(name: str, *, above: float | None = None,
         below: float | None = None) -> Callable[[Mapping[str, Run]], Finding]:
    def check(runs: Mapping[str, Run]) -> Finding:
        sse = runs[name].metrics['steady_state_error'][0]
        ok = (sse is not None and (above is None or sse > above)
              and (below is None or sse < below))
        return Finding(f'steady-state error {_fmt(sse)}', ok)
    return check


def _arm_rms(runs: Mapping[str, Run]) -> Finding:
    ours = runs['fig5'].rms_window(5.0, 10.0)
    base = runs['fig5_nocomp'].rms_window(5.0, 10.0)
    ratios = [a / b for a, b in zip(ours, base)]
    return Finding('RMS E [5,10] s ' + ' / '.join(f'{a:.3g}' for a in ours) + ' vs '
                   + ' / '.join(f'{b:.3g}' for b in base) + ' uncompensated (ratio '
                   + ' / '.join(f'{r:.2f}' for r in ratios) + ')',
                   all(r < 0.3 for r in ratios))


def _arm_fast(runs: Mapping[str, Run]) -> Finding:
    t5 = runs['fig5_fast'].metrics['khat_settling_time_s']
    return Finding('t5 ' + ' / '.join(_fmt(v) for v in t5) + ' s',
                   all(v is not None and v < 1.5 for v in t5))


#: Chatter bound of the real-sensor claims: friction-term reversals per second, last 2 s.
REVERSALS_BOUND = 10.0


def _real_sensor(name: str, exact: str, sse_ratio: float) -> Callable[[Mapping[str, Run]],
                                                                      Finding]:
    """Check khat within 5 % of kc from 1 s on, few reversals, sse near the exact run's."""
    def check(runs: Mapping[str, Run]) -> Finding:
        run = runs[name]
        trace = run.trace
        after = trace.window(1.0)
        kc = trace.kc[after, 0]
        worst = float(np.max(np.abs(trace.khat[after, 0] - kc) / np.abs(kc)))
        flips = run.metrics['friction_reversals_per_s'][0]
        sse = run.metrics['steady_state_error'][0]
        floor = runs[exact].metrics['steady_state_error'][0]
        ratio = sse / floor if sse is not None and floor else float('inf')
        ok = worst < 0.05 and flips is not None and flips < REVERSALS_BOUND \
            and ratio < sse_ratio
        return Finding(f'|khat - kc| <= {100 * worst:.1f} % from 1 s on, {_fmt(flips)} '
                       f'reversals/s, steady-state error {_fmt(sse)} ({ratio:.1f}x that '
                       f'of {exact})', ok)
    return check


#: RMS e [15, 30] s that EQUATIONS.md section 5 expects of the periodic laws, and the margin
#: our criterion allows above it (the finer step of ``--dt 1e-4`` only lowers the error).
PERIODIC_EXPECTED = {'fig6': 1.5e-4, 'fig8': 2.4e-4}
PERIODIC_MARGIN = 1.05


def _versus_baseline(name: str, baseline: str) -> Callable[[Mapping[str, Run]], Finding]:
    bound = PERIODIC_MARGIN * PERIODIC_EXPECTED[name]

    def check(runs: Mapping[str, Run]) -> Finding:
        ours = runs[name].rms_window(15.0, 30.0)[0]
        base = runs[baseline].rms_window(15.0, 30.0)[0]
        gain = base / ours if ours > 0 else float('inf')
        return Finding(f'RMS e [15,30] s {ours:.3g} vs {base:.3g} gradient law '
                       f'({gain:.0f}x better)', ours < bound and gain >= 5.0)
    return check


CLAIMS: tuple[Claim, ...] = (
    Claim('Fig. 2', 'without friction the loop follows the square wave',
          'steady-state error 1.5e-4 A (the floor)', 'steady-state error < 5e-4 A',
          ('fig2_nofriction',), _sse('fig2_nofriction', below=SSE_BOUND)),
    Claim('Fig. 2', 'with friction and no compensation: large error, stuck short of the '
          'target', 'stuck, error ~0.18', 'steady-state error > 0.1',
          ('fig2_nocomp',), _sse('fig2_nocomp', above=0.1)),
    Claim('Fig. 3a/b', 'proposed estimator (exp., k=135, mu=1), kc=50, A=1: almost perfect '
          'tracking', 't5 ~0.26 s, then the floor', 't5 < 0.4 s, sse < 5e-4 A',
          ('fig3a',), _tracking('fig3a', 0.4)),
    Claim('Fig. 3c/d', 'same, A=0.1: almost perfect tracking too',
          't5 ~0.03 s, then the floor', 't5 < 0.1 s, sse < 5e-4 A',
          ('fig3c',), _tracking('fig3c', 0.1)),
    Claim('Fig. 3e/f', 'same, kc=500: robust to the friction level',
          't5 ~0.21 s, then the floor', 't5 < 0.4 s, sse < 5e-4 A',
          ('fig3e',), _tracking('fig3e', 0.4)),
    Claim('Fig. 4a/b', 'Friedland-Park (k=10, mu=2), kc=50, A=1: almost the same as Fig. 3a',
          't5 ~0.05 s', 't5 < 0.4 s, sse < 5e-4 A', ('fig4a',), _tracking('fig4a', 0.4)),
    Claim('Fig. 4c/d', 'Friedland-Park, A=0.1: output almost zero, estimate converges very '
          'slowly', 'never (stuck)', 'never settles, max |x| < A/2 over [0, 5] s',
          ('fig4c',), _stuck('fig4c')),
    Claim('Fig. 4e/f', 'Friedland-Park, kc=500: tracking not satisfactory',
          'never (stuck)', 'never settles, max |x| < A/2 over [0, 5] s',
          ('fig4e',), _stuck('fig4e')),
    Claim('Fig. 5a/b', 'two-link arm (kc 500/100): the coupled estimator compensates the '
          'friction', 'RMS E [5,10] ~0.046 / 0.053 vs 0.24 / 0.55',
          'RMS E [5,10] s < 0.3x uncompensated, each joint', ('fig5', 'fig5_nocomp'), _arm_rms),
    Claim('Fig. 5 (k1=150)', '(ours) faster first-joint estimator gain', 'not in the paper',
          't5 < 1.5 s, both joints', ('fig5_fast',), _arm_fast),
    Claim('Fig. 6 vs 7', 'periodic adaptive law on kc(t) beats the constant-parameter law',
          'RMS e [15,30] ~1.5e-4',
          'RMS e [15,30] s < 1.575e-4 (1.5e-4 + 5 %) and >= 5x better than gradient',
          ('fig6', 'fig6_gradient'), _versus_baseline('fig6', 'fig6_gradient')),
    Claim('Fig. 8 vs 9', 'state-periodic law on kc(x): more precise, faster convergence',
          'RMS e [15,30] ~2.4e-4',
          'RMS e [15,30] s < 2.52e-4 (2.4e-4 + 5 %) and >= 5x better than gradient',
          ('fig8', 'fig8_gradient'), _versus_baseline('fig8', 'fig8_gradient')),
    Claim('Encoder', '(ours) fig3a through 1e-5 m counts, finite-difference velocity, with '
          'the recommended settings', 'not in the paper',
          'khat within 5 % from 1 s on, < 10 reversals/s, sse < 8x the exact fig3a',
          ('fig3a_encoder', 'fig3a'), _real_sensor('fig3a_encoder', 'fig3a', 8.0)),
    Claim('Velocity noise', '(ours) fig3e with 0.02 m/s velocity noise, with the recommended '
          'settings', 'not in the paper',
          'khat within 5 % from 1 s on, < 10 reversals/s, sse < 3x the exact fig3e',
          ('fig3e_noisy', 'fig3e'), _real_sensor('fig3e_noisy', 'fig3e', 3.0)),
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
