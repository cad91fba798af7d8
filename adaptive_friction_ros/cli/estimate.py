"""
``analyze BAG --estimate``: the friction of a recorded run, estimated offline from its states.

The recorded ``/joint_states`` (position, velocity, applied effort) of the chosen joints are
replayed through the estimator laws (:func:`adaptive_friction_ros.core.replay.replay`), for
every setting of ``--set`` / ``--grid`` over the estimator section of ``--scenario`` (default:
the scenario named in the bag's metadata).  The joints are the scenario's, picked from the
bag by name (``--joints A,B`` picks other names, e.g. a robot's, in the estimator's joint
order); the bag may list more joints, in any order.  The estimator never sees kc: the
plant's section is not used, and ``/plant/friction_truth`` only scores the result.

Writes ``DIR/estimate.json`` (per setting and joint: the final khat, its spread = the
standard deviation over the last 10 % of the states, the error against the truth and the
settling time t5 after which khat stays within 5 % of it), and
``DIR/estimate.csv`` (the same, one row per setting), ``DIR/estimate_khat.npz`` (t, khat per
setting, truth) and the figure ``DIR/estimate_khat.png``.
"""

from __future__ import annotations

import csv
from pathlib import Path
import sys
import time
from typing import Any, Sequence

import numpy as np

__all__ = ['EstimateError', 'estimate', 'setting_overrides', 'settling_times', 'run_estimate',
           'SPREAD_FRACTION', 'SETTLING_BAND']

#: The spread of the estimate is its standard deviation over this last fraction of the run.
SPREAD_FRACTION = 0.1
#: The settling band of the estimate around the truth (as metrics.json's).
SETTLING_BAND = 0.05


class EstimateError(ValueError):
    """The estimation cannot run as asked; the message is one line."""


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def setting_overrides(fixed: Sequence[str],
                      grid: Sequence[str]) -> tuple[list[str], list[dict]]:
    """
    Return (the --set overrides, one {key: value} per grid setting) for the estimator.

    Only ``estimator.*`` keys apply: the bag holds the plant, the reference and the
    controller.  Raises :class:`EstimateError` (or GridError) with one line.
    """
    from adaptive_friction_ros.batch.grid import grid_runs, parse_axes
    axes = parse_axes(grid)
    keys = [item.split('=', 1)[0].strip() for item in fixed] + [a.key for a in axes]
    from adaptive_friction_ros.core.params import ParameterError, spec_for
    for key in keys:
        if not key.startswith('estimator.'):
            raise EstimateError(f'{key}: only estimator parameters apply to --estimate (the '
                                'bag holds the plant, the reference and the controller)')
        try:                      # before the bag is read: a typo is refused at once
            spec_for('estimator', key.split('.', 1)[1])
        except ParameterError as exc:
            raise EstimateError(str(exc)) from None
    return list(fixed), [dict(run) for run in grid_runs(axes)]


def _sections(scenario: str, fixed: list[str], combos: list[dict],
              joints: Sequence[str] | None) -> tuple[Any, list[dict]]:
    """Return (the base scenario, one validated estimator section per setting)."""
    from adaptive_friction_ros.core.scenarios import load_scenario
    base = load_scenario(scenario, fixed)
    out = []
    for combo in combos:
        extra = [f'{k}={_text(v)}' for k, v in combo.items()]
        section = dict(load_scenario(scenario, fixed + extra).params['estimator']) \
            if extra else dict(base.params['estimator'])
        if joints is not None:
            section['joints'] = list(joints)
        out.append(section)
    return base, out


def _scenario_name(requested: str | None, custom: dict[str, str], bag: Path) -> str:
    if requested:
        return requested
    named = custom.get('scenario')
    if not named:
        raise EstimateError(f'{bag}: the bag names no scenario; give --scenario NAME|FILE '
                            '(its estimator section and model)')
    return named


def _spread(khat: np.ndarray) -> np.ndarray:
    """Return the std over the last SPREAD_FRACTION of the states, per setting and joint."""
    k = khat.shape[1]
    tail = max(1, int(round(SPREAD_FRACTION * k)))
    return khat[:, k - tail:].std(axis=1)


def settling_times(t: np.ndarray, khat: np.ndarray, truth: np.ndarray) -> list[list]:
    """
    Return per setting and joint the time after which |khat - kc| <= 5 % kc for good (s).

    The rule of metrics.json's ``khat_settling_time_s``; None where the end is outside the
    band (or the truth is not known there).
    """
    band = SETTLING_BAND * np.abs(truth)
    out = []
    for i in range(khat.shape[0]):
        row = []
        for j in range(khat.shape[2]):
            inside = np.abs(khat[i, :, j] - truth[:, j]) <= band[:, j]
            if not inside[-1]:
                row.append(None)
                continue
            outside = np.nonzero(~inside)[0]
            row.append(float(t[outside[-1] + 1]) if outside.size else float(t[0]))
        out.append(row)
    return out


def estimate(bag: str | Path, out: str | Path, *, scenario: str | None = None,
             fixed: Sequence[str] = (), grid: Sequence[str] = (),
             joints: Sequence[str] | None = None, batch: bool = True, plots: bool = True,
             progress: Any = None) -> dict[str, Any]:
    """Replay the bag's states through every setting; write the files; return the summary."""
    from adaptive_friction_ros.bag.joint_states import read_joint_states
    from adaptive_friction_ros.core.replay import replay
    from adaptive_friction_ros.core.timebase import seconds
    bag, out = Path(bag), Path(out)
    t0 = time.perf_counter()
    fixed_list, combos = setting_overrides(fixed, grid)
    rec = read_joint_states(bag, progress=progress)
    name = _scenario_name(scenario, rec.custom_data, bag)
    try:
        base, sections = _sections(name, fixed_list, combos, joints)
    except ValueError as exc:     # ScenarioError
        if scenario is None and 'unknown scenario' in str(exc):
            raise EstimateError(f"{bag}: the bag's scenario {name!r} is not known here; give "
                                '--scenario NAME|FILE') from None
        raise
    est_joints = list(base.params['estimator']['joints'])
    bag_joints = list(joints) if joints is not None else est_joints
    if len(bag_joints) != len(est_joints):
        raise EstimateError(f'--joints names {len(bag_joints)} joints, the estimator of '
                            f'{base.name} has {len(est_joints)} ({", ".join(est_joints)})')
    x, v, u = rec.select(bag_joints)
    gap_ns = int(round(sections[0]['state_timeout'] * 1e9)) if rec.mode == 'realtime' else 0
    t_read = time.perf_counter() - t0
    result = replay(sections, rec.stamps, x, v, u, gap_ns=gap_ns, batch=batch)
    t_replay = time.perf_counter() - t0 - t_read
    t = np.array([seconds(int(s) - int(rec.stamps[0])) for s in rec.stamps])
    truth = rec.truth_of(bag_joints)
    kc_final = None
    if truth is not None:
        finite = np.isfinite(truth).all(axis=1)
        kc_final = truth[finite][-1] if finite.any() else None
    final, spread = result.khat[:, -1], _spread(result.khat)
    settle = settling_times(t, result.khat, truth) if truth is not None else None
    rows = []
    for i, combo in enumerate(combos):
        err = None if kc_final is None else [
            100.0 * (final[i, j] - kc_final[j]) / kc_final[j] if kc_final[j] else None
            for j in range(len(bag_joints))]
        rows.append({'values': dict(combo), 'method': result.methods[i],
                     'khat_final': final[i].tolist(), 'khat_spread': spread[i].tolist(),
                     'error_pct': err, 'settling_s': None if settle is None else settle[i]})
    summary = {
        'bag': str(bag), 'scenario': base.name, 'mode': rec.mode, 'states': int(len(t)),
        'duration_s': float(t[-1]) if len(t) else 0.0, 'joints': bag_joints,
        'estimator_joints': est_joints, 'bag_joint_names': rec.names, 'set': fixed_list,
        'swept': list(combos[0]) if combos else [],
        'kc_final': None if kc_final is None else kc_final.tolist(),
        'spread': f'std of khat over the last {SPREAD_FRACTION:.0%} of the states',
        'methods': {m: result.methods.count(m) for m in sorted(set(result.methods))},
        'read_s': t_read, 'replay_s': t_replay, 'settings': rows,
    }
    summary['files'] = _write(out, summary, t, result.khat, truth, base, plots)
    return summary


def _label(row: dict) -> str:
    values = row['values']
    return ', '.join(f'{k.split(".", 1)[1]}={_text(v)}' for k, v in values.items()) or 'as set'


def _write(out: Path, summary: dict, t: np.ndarray, khat: np.ndarray,
           truth: np.ndarray | None, base: Any, plots: bool) -> list[str]:
    from adaptive_friction_ros.cli.common import write_json
    out.mkdir(parents=True, exist_ok=True)
    joints = summary['joints']
    files = [out / 'estimate.json', out / 'estimate.csv', out / 'estimate_khat.npz']
    with open(files[1], 'w', newline='') as fh:
        writer = csv.writer(fh)
        header = ['setting'] + summary['swept'] + ['method']
        for j in joints:
            header += [f'khat_final_{j}', f'khat_spread_{j}', f'kc_{j}', f'error_pct_{j}',
                       f'settling_s_{j}']
        writer.writerow(header)
        kc = summary['kc_final']
        for i, row in enumerate(summary['settings']):
            line = [i] + [_text(row['values'][k]) for k in summary['swept']] + [row['method']]
            for j in range(len(joints)):
                err = row['error_pct'][j] if row['error_pct'] else None
                settle = row['settling_s'][j] if row['settling_s'] else None
                line += [repr(row['khat_final'][j]), repr(row['khat_spread'][j]),
                         '' if kc is None else repr(kc[j]), '' if err is None else repr(err),
                         '' if settle is None else repr(settle)]
            writer.writerow(line)
    np.savez_compressed(files[2], t=t, khat=khat,
                        truth=truth if truth is not None else np.zeros((0, len(joints))))
    if plots:
        from adaptive_friction_ros.estimate_plots import write_estimate_figure
        unit = 'N m' if base.params['estimator']['model'] == 'two_link' else 'N'
        files.append(write_estimate_figure(
            out, t, khat, joints=joints, labels=[_label(r) for r in summary['settings']],
            truth=truth, unit=unit,
            title=f'khat replayed from {Path(summary["bag"]).name} ({summary["scenario"]})'))
    summary['files'] = [str(f) for f in files]
    write_json(files[0], summary)
    return summary['files']


def table(summary: dict) -> list[str]:
    """Return the short stdout table: one line per setting and joint."""
    lines = [f'{summary["scenario"]}: {summary["states"]} states, {summary["duration_s"]:.3g} s, '
             f'{len(summary["settings"])} settings ('
             + ', '.join(f'{n} {m}' for m, n in summary['methods'].items()) + ')']
    kc = summary['kc_final']
    for row in summary['settings']:
        for j, name in enumerate(summary['joints']):
            err = row['error_pct'][j] if row['error_pct'] else None
            settle = row['settling_s'][j] if row['settling_s'] else None
            lines.append(f'  {_label(row)}  {name}: khat_final {row["khat_final"][j]:.6g}  '
                         f'spread {row["khat_spread"][j]:.3g}'
                         + ('' if kc is None else f'  kc {kc[j]:.6g}')
                         + ('' if err is None else f'  error {err:+.3f} %')
                         + ('' if kc is None else '  t5 ' + (
                             'never' if settle is None else f'{settle:.3g} s')))
    return lines


def run_estimate(args: Any, bag: Path, out: Path, progress: Any) -> int:
    """Run ``analyze --estimate`` from parsed arguments; return the exit status."""
    from adaptive_friction_ros.bag import BagError
    from adaptive_friction_ros.batch.grid import GridError
    from adaptive_friction_ros.core.replay import ReplayError
    from adaptive_friction_ros.core.scenarios import ScenarioError
    joints = None
    if args.joints is not None:
        joints = [j.strip() for j in args.joints.split(',')]
        if not all(joints) or len(set(joints)) != len(joints):
            print(f'analyze: error: --joints {args.joints}: give distinct joint names, '
                  'comma-separated', file=sys.stderr)
            return 2
    try:
        summary = estimate(bag, out, scenario=args.scenario, fixed=args.set, grid=args.grid,
                           joints=joints, batch=not args.loop, plots=not args.no_plots,
                           progress=progress)
    except (BagError, GridError, ReplayError, ScenarioError, EstimateError) as exc:
        print(f'analyze: error: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    except OSError as exc:
        print(f'analyze: error: {bag}: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('analyze: interrupted', file=sys.stderr)
        return 130
    for line in table(summary):
        print(line)
    print(f'read {summary["read_s"]:.2f} s, replay {summary["replay_s"]:.2f} s')
    for f in summary['files']:
        print(f'wrote {f}')
    return 0
