"""
``analyze BAG [--out DIR] [--csv]``: metrics and figures of a recorded run.

Reads a rosbag2 (mcap) bag written by the recorder (or ``ros2 bag record``), rebuilds the
per-step trace (joints matched by name), writes ``DIR/metrics.json`` (source "bag"), the
PNG figures and, with ``--csv``, ``DIR/trace.csv`` (one row per step: ``t`` in s, then
``x, v, xd, khat, kc, u`` of each joint).  Progress goes to stderr; bad input gives a
one-line error and exit status 2.  Also runs as ``python -m adaptive_friction_ros.cli.analyze``.

``analyze BAG --estimate [--scenario NAME] [--set estimator.p=v ...] [--grid key=a:b:step |
key=v1,v2 ...] [--joints A,B]`` estimates the friction from the recorded joint states
instead (:mod:`adaptive_friction_ros.cli.estimate`).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
import time
from typing import Any, Sequence
import warnings

import numpy as np

CSV_FIELDS = ('x', 'v', 'xd', 'khat', 'kc', 'u')


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='analyze', description='Metrics (metrics.json) and figures of a recorded bag.')
    p.add_argument('bag', help='bag directory (metadata.yaml + .mcap) or an .mcap file')
    p.add_argument('--out', metavar='DIR', default=None,
                   help='output directory (default: BAG_analysis beside the bag)')
    p.add_argument('--csv', action='store_true',
                   help='also write DIR/trace.csv with the aligned per-step traces')
    p.add_argument('--no-plots', action='store_true', help='skip the PNG figures')
    p.add_argument('--quiet', '-q', action='store_true', help='no progress on stderr')
    e = p.add_argument_group('estimating friction from the recorded joint states')
    e.add_argument('--estimate', action='store_true',
                   help='replay /joint_states (position, velocity, effort) through the '
                   'estimator offline: khat per joint, its final value and spread')
    e.add_argument('--scenario', metavar='NAME|FILE', default=None,
                   help="the estimator's settings and model (default: the bag's scenario)")
    e.add_argument('--set', metavar='estimator.param=value', action='append', default=[],
                   help='override an estimator parameter (repeatable)')
    e.add_argument('--grid', metavar='key=start:stop:step|key=v1,v2', action='append',
                   default=[], help='sweep an estimator parameter (repeatable: the product)')
    e.add_argument('--joints', metavar='A,B', default=None,
                   help="the bag's joints to use, in the estimator's joint order (default: "
                   "the scenario's joint names)")
    e.add_argument('--loop', action='store_true',
                   help='run one estimator object per setting (no batch over settings)')
    return p


class _Progress:
    """Percentage on stderr: in place on a terminal, every 25 % otherwise."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.label = label
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.last = -1

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        pct = int(100 * min(max(fraction, 0.0), 1.0))
        step = 1 if self.tty else 25
        if self.last >= 0 and pct // step == self.last // step:
            return
        self.last = pct
        end = '\r' if self.tty and pct < 100 else '\n'
        print(f'{self.label}: {pct:3d}%', end=end, file=sys.stderr, flush=True)


def write_csv(trace: Any, path: Path) -> Path:
    """Write the aligned per-step trace as CSV (t, then x v xd khat kc u per joint)."""
    cols = [np.asarray(trace.t, dtype=float)[:, None]]
    header = ['t']
    for j, name in enumerate(trace.joints):
        for f in CSV_FIELDS:
            cols.append(np.asarray(getattr(trace, f), dtype=float)[:, j:j + 1])
            header.append(f'{f}_{name}')
    data = np.hstack(cols)
    np.savetxt(path, data, delimiter=',', header=','.join(header), comments='', fmt='%.17g')
    return path


def bag_timing(bag: str | Path, namespace: str = '/') -> dict[str, Any] | None:
    """
    Return the timing of a realtime bag from the recorder's log times (or None).

    The rule of :func:`core.alignment.loop_timing` on log times: the commands logged within
    the span of the states give ``control_rate_hz``, ``period_jitter_p99_us`` and
    ``overruns`` (against the median period); ``latency_*`` run from each state's stamp to
    the log time of the first command logged after it (so they include the recorder's own
    delivery delay).
    """
    from adaptive_friction_ros.bag import read_raw
    from adaptive_friction_ros.core.alignment import loop_timing
    from adaptive_friction_ros.core.topics import EFFORT_COMMANDS, JOINT_STATES
    from adaptive_friction_ros.bag.decode import stamp_ns
    from adaptive_friction_ros.bag.types import typestore
    cmd_topic, state_topic = namespace + EFFORT_COMMANDS, namespace + JOINT_STATES
    raw = read_raw(bag, topics=[cmd_topic, state_topic])
    cmd = np.array([m.log_time for m in raw.messages if m.topic == cmd_topic], dtype=np.int64)
    states = [m for m in raw.messages if m.topic == state_topic]
    ts = typestore()
    stamps = np.array([stamp_ns(ts.deserialize_cdr(m.data, 'sensor_msgs/msg/JointState').header)
                       for m in states], dtype=np.int64)
    timing = loop_timing(cmd, np.array([m.log_time for m in states], dtype=np.int64), stamps)
    if timing is not None:
        timing['source'] = 'bag log times'
    return timing


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f'not JSON serialisable: {type(value).__name__}')


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    return obj


def analyze(bag: str | Path, out: str | Path, *, csv: bool = False, plots: bool = True,
            progress: Any = None) -> dict[str, Any]:
    """Analyse one bag into ``out``; return a summary (metrics, info, files written)."""
    from adaptive_friction_ros.bag import read_trace
    from adaptive_friction_ros.core.metrics import compute_metrics
    trace, info = read_trace(bag, progress=progress)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mode = info['mode']
    timing = bag_timing(bag, info['namespace']) if mode == 'realtime' else None
    metrics = compute_metrics(trace, source='bag', mode=mode, timing=timing)
    files = [out / 'metrics.json']
    (out / 'metrics.json').write_text(
        json.dumps(_clean(metrics), indent=2, default=_json_default) + '\n')
    if csv:
        files.append(write_csv(trace, out / 'trace.csv'))
    if plots:
        from adaptive_friction_ros.plots import write_figures
        title = f'{trace.scenario} (recorded bag, {mode})'
        files.extend(write_figures(trace, out, title=title))
    return {'metrics': metrics, 'info': info, 'files': files, 'trace': trace}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``analyze`` executable; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    from adaptive_friction_ros.bag import BagError, BagWarning
    bag = Path(args.bag)
    out = Path(args.out) if args.out else bag.parent / f'{bag.name.removesuffix(".mcap")}' \
        '_analysis'
    if args.estimate:
        from adaptive_friction_ros.cli.estimate import run_estimate
        return run_estimate(args, bag, out, _Progress(f'reading {bag.name}', not args.quiet))
    if args.set or args.grid or args.scenario or args.joints or args.loop:
        print('analyze: error: --scenario, --set, --grid, --joints and --loop need --estimate',
              file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    progress = _Progress(f'reading {bag.name}', not args.quiet)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always', BagWarning)
            result = analyze(bag, out, csv=args.csv, plots=not args.no_plots,
                             progress=progress)
    except BagError as exc:
        print(f'analyze: error: {exc}', file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f'analyze: error: {bag}: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('analyze: interrupted', file=sys.stderr)
        return 130
    for w in caught:
        if issubclass(w.category, BagWarning):
            print(f'analyze: warning: {w.message}', file=sys.stderr)
    info, m = result['info'], result['metrics']
    for note in info['warnings']:
        if not info['truncated'] and not args.quiet:
            print(f'analyze: note: {note}', file=sys.stderr)
    print(f'{m["scenario"]}: {info["rows"]} steps, mode {m["mode"]}, '
          f'{time.perf_counter() - t0:.2f} s')
    for j, name in enumerate(m['joints']):
        print(f'  {name}: rms_error {_fmt(m["rms_error"][j])}  khat_final '
              f'{_fmt(m["khat_final"][j])}  kc_final {_fmt(m["kc_final"][j])}  '
              f'settling {_fmt(m["khat_settling_time_s"][j])} s')
    for f in result['files']:
        print(f'wrote {f}')
    return 0


def _fmt(value: Any) -> str:
    return 'n/a' if value is None else f'{value:.6g}'


if __name__ == '__main__':
    raise SystemExit(main())
