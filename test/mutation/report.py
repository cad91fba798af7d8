#!/usr/bin/env python3
"""
Write the mutation-testing report of ``make mutation``: score, survivors and their diffs.

Reads ``mutmut results --all true`` (run from the repository root, after ``mutmut run``)
and the reviews in ``test/mutation/reviewed/*.txt`` (one ``name  equivalent|accepted  why``
per line, see the README there), and writes ``OUT/REPORT.md``: the counts per status, the
score over the non-equivalent mutants (killed / (killed + survived + no tests + timeouts)),
the score per module, and each survivor's diff (``mutmut show``) with its review if any.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path
import subprocess
import sys

HERE = Path(__file__).resolve().parent
KILLED = {'killed'}
COUNTED = {'killed', 'survived', 'no tests', 'timeout', 'suspicious'}


VERDICTS = ('equivalent', 'accepted')


class ReviewError(ValueError):
    """A line of a review file that is not ``name  equivalent|accepted  why``."""


def reviewed_mutants(folder: Path = HERE / 'reviewed') -> dict[str, tuple[str, str]]:
    """Return the reviewed mutants: name -> (verdict, why)."""
    out: dict[str, tuple[str, str]] = {}
    for path in sorted(folder.glob('*.txt')):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            line = line.strip()
            if not line or line.startswith('#'):
                continue
            fields = line.split(None, 2)
            if len(fields) < 3 or fields[1] not in VERDICTS:
                raise ReviewError(f'{path.name}:{number}: expected "name  '
                                  f'{"|".join(VERDICTS)}  why", got {line!r}')
            if fields[0] in out:
                raise ReviewError(f'{path.name}:{number}: {fields[0]} reviewed twice')
            out[fields[0]] = (fields[1], fields[2])
    return out


def module_of(name: str) -> str:
    """Return the module of a mutmut name (``pkg.mod.x_func__mutmut_3`` -> ``pkg.mod``)."""
    parts = name.split('.')
    for i, part in enumerate(parts):
        if part.startswith('x_') or part.startswith('x\u01c1'):
            return '.'.join(parts[:i])
    return name.rpartition('.')[0]


def _mutmut(mutmut: str, *args: str) -> str:
    return subprocess.run([mutmut, *args], capture_output=True, text=True, check=True).stdout


def main(argv: list[str] | None = None) -> int:
    """Write OUT/REPORT.md; print the score line."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('out', type=Path, help='output directory')
    parser.add_argument('--mutmut', default=str(Path(sys.executable).parent / 'mutmut'))
    opts = parser.parse_args(argv)
    status: dict[str, str] = {}
    for line in _mutmut(opts.mutmut, 'results', '--all', 'true').splitlines():
        name, sep, state = line.strip().rpartition(': ')
        if sep and name:
            status[name] = state.strip()
    reviews = reviewed_mutants()
    equivalent = {n for n, (verdict, _) in reviews.items() if verdict == 'equivalent'}
    counts = Counter(s for n, s in status.items() if n not in equivalent)
    judged = sum(counts[s] for s in COUNTED)
    score = counts['killed'] / judged if judged else 0.0
    survivors = sorted(n for n, s in status.items()
                       if s in COUNTED - KILLED and n not in equivalent)
    lines = ['# Mutation testing', '',
             f'{len(status)} mutants; {len(equivalent)} reviewed as equivalent '
             '(test/mutation/reviewed/); score over the rest '
             f'{100.0 * score:.1f} % ({counts["killed"]} killed of {judged}).', '',
             '| status | mutants |', '|---|---|']
    lines += [f'| {s} | {c} |' for s, c in sorted(counts.items())]
    per_module: dict[str, Counter] = {}
    for name, state in status.items():
        if name not in equivalent:
            per_module.setdefault(module_of(name), Counter())[state] += 1
    lines += ['', '| module | killed | survived (accepted) | no tests | other | score |',
              '|---|---|---|---|---|---|']
    for module, c in sorted(per_module.items()):
        accepted = sum(1 for n in survivors if module_of(n) == module and n in reviews)
        module_judged = sum(c[s] for s in COUNTED)
        other = sum(v for s, v in c.items() if s not in COUNTED)
        module_score = 100.0 * c['killed'] / module_judged if module_judged else 100.0
        lines.append(f'| {module} | {c["killed"]} | {c["survived"]} ({accepted}) | '
                     f'{c["no tests"]} | {other} | {module_score:.1f} % |')
    # a review whose mutant is no longer a survivor (killed since, or renamed by a change of
    # its function) says nothing any more: list it, so it is moved or dropped
    stale = sorted(n for n in reviews if status.get(n) not in COUNTED - KILLED)
    if stale:
        lines += ['', f'## Stale reviews ({len(stale)})', '',
                  'Reviewed in test/mutation/reviewed/ but not a survivor of this run '
                  '(killed, or renamed when its function changed): check and update.', '']
        lines += [f'- {n} ({status.get(n, "no such mutant")}): {reviews[n][1]}' for n in stale]
    lines += ['', '## Survivors', '']
    for name in survivors:
        why = reviews.get(name)
        lines += [f'### {name} ({status[name]})', '']
        if why:
            lines += [f'Accepted: {why[1]}', '']
        lines += ['```diff', _mutmut(opts.mutmut, 'show', name).strip(), '```', '']
    opts.out.mkdir(parents=True, exist_ok=True)
    (opts.out / 'REPORT.md').write_text('\n'.join(lines) + '\n')
    print(f'mutation score {100.0 * score:.1f} % ({counts["killed"]}/{judged}), '
          f'{len(survivors)} survivors, {len(stale)} stale reviews: {opts.out / "REPORT.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
