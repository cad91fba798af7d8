#!/usr/bin/env python3
"""
Run every benchmark script under bench/ and collect their JSON results.

Convention: each ``bench/*.py`` other than this runner (and files starting with ``_``) is a
stand-alone script that prints exactly one JSON object as the last line of its stdout
(progress may go to stderr) and exits 0.  Timing numbers live here, never in test asserts.
``make bench`` runs this with the colcon install sourced; the combined object maps each
script's name to its result and is printed and written to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import time

BENCH_DIR = Path(__file__).resolve().parent


def discover(selected: list[str]) -> list[Path]:
    """Return the benchmark scripts to run (all, or those named in ``selected``)."""
    scripts = sorted(p for p in BENCH_DIR.glob('*.py')
                     if p.name != Path(__file__).name and not p.name.startswith('_'))
    if selected:
        wanted = {s.removesuffix('.py') for s in selected}
        scripts = [p for p in scripts if p.stem in wanted]
    return scripts


def _bench_env() -> dict:
    """Return the environment for benchmark processes (loopback-only discovery)."""
    env = os.environ.copy()
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


def run_one(script: Path, *, timeout_s: float) -> dict:
    """Run one benchmark script; return its JSON object (or an ``error`` entry)."""
    start = time.monotonic()
    try:
        proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                              timeout=timeout_s, stdin=subprocess.DEVNULL,
                              start_new_session=True, env=_bench_env())
    except subprocess.TimeoutExpired:
        return {'error': f'timed out after {timeout_s:g} s'}
    elapsed = time.monotonic() - start
    sys.stderr.write(proc.stderr)
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    if proc.returncode != 0:
        return {'error': f'exit {proc.returncode}', 'stdout_tail': lines[-5:],
                'wall_s': round(elapsed, 3)}
    try:
        result = json.loads(lines[-1]) if lines else None
    except json.JSONDecodeError as exc:
        return {'error': f'last stdout line is not JSON: {exc}', 'stdout_tail': lines[-5:]}
    if not isinstance(result, dict):
        return {'error': 'last stdout line is not a JSON object', 'stdout_tail': lines[-5:]}
    result.setdefault('wall_s', round(elapsed, 3))
    return result


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks; exit non-zero if any failed."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('names', nargs='*', help='benchmarks to run (default: all)')
    parser.add_argument('--out', type=Path, help='write the combined JSON object here')
    parser.add_argument('--timeout', type=float, default=900.0,
                        help='per-benchmark timeout in seconds (default 900)')
    args = parser.parse_args(argv)

    scripts = discover(args.names)
    results = {}
    for script in scripts:
        sys.stderr.write(f'== bench {script.stem}\n')
        results[script.stem] = run_one(script, timeout_s=args.timeout)
        print(json.dumps({script.stem: results[script.stem]}), flush=True)
    combined = {'python': sys.version.split()[0], 'benchmarks': results}
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(combined, indent=2) + '\n')
        sys.stderr.write(f'wrote {args.out}\n')
    failed = [name for name, res in results.items() if 'error' in res]
    if failed:
        sys.stderr.write(f'failed: {", ".join(failed)}\n')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
