#!/usr/bin/env python3
"""
Speed of ``analyze``: bag read-back, metrics and figures for lockstep bags of 10 s and 60 s.

The bags are written with :class:`adaptive_friction_ros.bag.BagWriter` from an offline
fig3a run (the same six per-step topics the recorder writes in lockstep), then analysed
in-process.  Prints one JSON object: per bag its steps, messages, file size and the seconds
for writing, ``read_trace``, ``compute_metrics``, the four figures and the whole analyze.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import tempfile
import time

from adaptive_friction_ros.bag import BagWriter, DEFAULT_TOPICS, make_qos, read_trace, \
    typestore
from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
import numpy as np


def write_bag(path: Path, trace, scenario) -> dict:
    """Write the trace as a lockstep bag (clock, state, reference, truth, estimate, command)."""
    ts = typestore()
    T = ts.types
    n = len(trace.joints)

    def arr(values):
        layout = T['std_msgs/msg/MultiArrayLayout'](
            dim=[T['std_msgs/msg/MultiArrayDimension'](label='joints', size=n, stride=n)],
            data_offset=0)
        return ts.serialize_cdr(T['std_msgs/msg/Float64MultiArray'](
            layout=layout, data=np.asarray(values, dtype=np.float64)),
            'std_msgs/msg/Float64MultiArray')

    custom = {'scenario': scenario.name, 'joints': json.dumps(trace.joints),
              'dt_ns': str(scenario.dt_ns), 'mode': 'lockstep',
              'reference': json.dumps(scenario.params['reference']),
              'plant': json.dumps(scenario.params['plant'])}
    with BagWriter(path, custom_data=custom) as w:
        for topic, msgtype in DEFAULT_TOPICS.items():
            if topic != '/diagnostics':
                w.add_topic(topic, msgtype, qos=[make_qos(durability='transient_local')])
        for k in range(trace.n_steps):
            t_ns = k * scenario.dt_ns
            stamp = T['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
            header = T['std_msgs/msg/Header'](stamp=stamp, frame_id='')
            w.write('/clock', ts.serialize_cdr(T['rosgraph_msgs/msg/Clock'](clock=stamp),
                                               'rosgraph_msgs/msg/Clock'), t_ns)
            js = T['sensor_msgs/msg/JointState'](
                header=header, name=list(trace.joints), position=trace.x[k].copy(),
                velocity=trace.v[k].copy(), effort=np.zeros(n))
            w.write('/joint_states', ts.serialize_cdr(js, 'sensor_msgs/msg/JointState'), t_ns)
            pt = T['trajectory_msgs/msg/JointTrajectoryPoint'](
                positions=trace.xd[k].copy(), velocities=trace.vd[k].copy(),
                accelerations=trace.ad[k].copy(), effort=np.zeros(0),
                time_from_start=T['builtin_interfaces/msg/Duration'](sec=0, nanosec=0))
            ref = T['trajectory_msgs/msg/JointTrajectory'](
                header=header, joint_names=list(trace.joints), points=[pt])
            w.write('/reference', ts.serialize_cdr(ref, 'trajectory_msgs/msg/JointTrajectory'),
                    t_ns)
            w.write('/plant/friction_truth', arr(trace.kc[k]), t_ns)
            w.write('/friction_estimate', arr(trace.khat[k]), t_ns)
            w.write('/effort_commands', arr(trace.u[k]), t_ns)
        counts = w.counts
    return counts


def bench(duration: float, root: Path) -> dict:
    """Write and analyse one bag of ``duration`` seconds of fig3a; return the timings."""
    from adaptive_friction_ros.plots import write_figures
    scenario = load_scenario('fig3a', duration=duration)
    trace = simulate(scenario)
    bag = root / f'bag_{duration:g}s'
    t0 = time.perf_counter()
    counts = write_bag(bag, trace, scenario)
    t1 = time.perf_counter()
    back, info = read_trace(bag)
    t2 = time.perf_counter()
    metrics = compute_metrics(back, source='bag', mode=info['mode'])
    t3 = time.perf_counter()
    write_figures(back, root / f'fig_{duration:g}s')
    t4 = time.perf_counter()
    size = sum(f.stat().st_size for f in bag.iterdir())
    assert back.n_steps == trace.n_steps and metrics['joints'] == trace.joints
    return {'steps': trace.n_steps, 'messages': sum(counts.values()), 'bag_bytes': size,
            'write_s': round(t1 - t0, 3), 'read_trace_s': round(t2 - t1, 3),
            'metrics_s': round(t3 - t2, 4), 'figures_s': round(t4 - t3, 3),
            'analyze_s': round(t4 - t1, 3),
            'read_messages_per_s': round(sum(counts.values()) / (t2 - t1))}


def main() -> int:
    """Run the benchmark and print one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--durations', type=float, nargs='+', default=[10.0, 60.0])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='afr-bench-analyze-') as tmp:
        result = {f'{d:g}s': bench(d, Path(tmp)) for d in args.durations}
    print(json.dumps({'bench': 'analyze', 'scenario': 'fig3a', 'results': result}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
