#!/usr/bin/env python3
"""
Write the mutation-testing report of ``make mutation``: score, survivors and their diffs.

Reads ``mutmut results --all true`` (run from the repository root, after ``mutmut run``),
drops the mutants listed in ``test/mutation/equivalent.txt`` (one ``name  reason`` per
line: mutants that change no behaviour, reviewed), and writes ``OUT/REPORT.md``: the
counts per status, the score over the non-equivalent mutants (killed / (killed +
survived + no tests + timeouts)), and each survivor's diff (``mutmut show``).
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


def equivalent_mutants(path: Path = HERE / 'equivalent.txt') -> dict[str, str]:
    """Return reviewed equivalent mutants: name -> why it changes no behaviour."""
    out = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            line = line.strip()
            if line and not line.startswith('#'):
                name, _, reason = line.partition(' ')
                out[name] = reason.strip()
    return out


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
    equivalent = equivalent_mutants()
    counts = Counter(s for n, s in status.items() if n not in equivalent)
    judged = sum(counts[s] for s in COUNTED)
    score = counts['killed'] / judged if judged else 0.0
    survivors = sorted(n for n, s in status.items()
                       if s in COUNTED - KILLED and n not in equivalent)
    lines = ['# Mutation testing', '',
             f'{len(status)} mutants; {len(equivalent)} reviewed as equivalent '
             '(test/mutation/equivalent.txt); score over the rest '
             f'{100.0 * score:.1f} % ({counts["killed"]} killed of {judged}).', '',
             '| status | mutants |', '|---|---|']
    lines += [f'| {s} | {c} |' for s, c in sorted(counts.items())]
    lines += ['', '## Survivors', '']
    for name in survivors:
        lines += [f'### {name} ({status[name]})', '', '```diff',
                  _mutmut(opts.mutmut, 'show', name).strip(), '```', '']
    opts.out.mkdir(parents=True, exist_ok=True)
    (opts.out / 'REPORT.md').write_text('\n'.join(lines) + '\n')
    print(f'mutation score {100.0 * score:.1f} % ({counts["killed"]}/{judged}), '
          f'{len(survivors)} survivors: {opts.out / "REPORT.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
