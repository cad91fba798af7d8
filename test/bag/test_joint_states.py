"""Reading a bag's joint states by name, with the truth (bag/joint_states.py)."""

from __future__ import annotations

import json

from adaptive_friction_ros.bag import BagError, BagWriter, DEFAULT_TOPICS, make_qos, typestore
from adaptive_friction_ros.bag.joint_states import read_joint_states
import numpy as np
import pytest


def _write(path, rows, *, truth=None, joints_meta=None):
    """rows: per state (stamp_ns, names, position, velocity, effort)."""
    ts = typestore()
    T = ts.types
    custom = {'joints': json.dumps(joints_meta)} if joints_meta else {}
    with BagWriter(path, custom_data=custom) as w:
        w.add_topic('/joint_states', DEFAULT_TOPICS['/joint_states'], qos=[make_qos()])
        if truth is not None:
            w.add_topic('/plant/friction_truth', DEFAULT_TOPICS['/plant/friction_truth'])
        for i, (stamp, names, pos, vel, eff) in enumerate(rows):
            msg = T['sensor_msgs/msg/JointState'](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
                    sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id=''),
                name=names, position=np.array(pos, dtype=float),
                velocity=np.array(vel, dtype=float), effort=np.array(eff, dtype=float))
            w.write('/joint_states', ts.serialize_cdr(msg, 'sensor_msgs/msg/JointState'), stamp)
            if truth is not None:
                arr = T['std_msgs/msg/Float64MultiArray'](
                    layout=T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0),
                    data=np.array(truth[i], dtype=float))
                w.write('/plant/friction_truth',
                        ts.serialize_cdr(arr, 'std_msgs/msg/Float64MultiArray'), stamp)
    return path


def test_joints_by_name_in_any_order_sorted_by_stamp(tmp_path):
    rows = [(2_000_000, ['b', 'a', 'c'], [2.0, 1.0, 3.0], [20.0, 10.0, 30.0], [-2, -1, -3]),
            (1_000_000, ['a', 'b'], [0.1, 0.2], [1.0, 2.0], [5.0, 6.0]),
            (3_000_000, ['c', 'a', 'b'], [9.0, 7.0, 8.0], [0.0, 0.5, 0.25], [1, 2, 3])]
    rec = read_joint_states(_write(tmp_path / 'bag', rows))
    assert rec.names == ['a', 'b', 'c'] and rec.mode == 'realtime'   # as first logged
    np.testing.assert_array_equal(rec.stamps, [1_000_000, 2_000_000, 3_000_000])
    x, v, u = rec.select(['a', 'b'])
    np.testing.assert_array_equal(x, [[0.1, 0.2], [1.0, 2.0], [7.0, 8.0]])
    np.testing.assert_array_equal(v, [[1.0, 2.0], [10.0, 20.0], [0.5, 0.25]])
    np.testing.assert_array_equal(u, [[5.0, 6.0], [-1.0, -2.0], [2.0, 3.0]])
    assert rec.truth_of(['a']) is None
    with pytest.raises(BagError, match='c: no position in 1 of 3 states'):
        rec.select(['c'])
    with pytest.raises(BagError, match='joints z not in joint_states'):
        rec.select(['a', 'z'])


def test_a_bag_without_effort(tmp_path):
    rows = [(k * 1_000_000, ['a'], [0.0], [1.0], []) for k in range(3)]
    rec = read_joint_states(_write(tmp_path / 'bag', rows))
    with pytest.raises(BagError) as err:
        rec.select(['a'])
    assert 'no effort' in str(err.value) and '\n' not in str(err.value)


def test_truth_by_the_recorded_joint_order(tmp_path):
    rows = [(k * 1_000_000, ['b', 'a'], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0]) for k in range(4)]
    truth = [[10.0 + k, 20.0 + k] for k in range(4)]
    rec = read_joint_states(_write(tmp_path / 'bag', rows, truth=truth, joints_meta=['a', 'b']))
    np.testing.assert_array_equal(rec.truth_of(['b', 'a']),
                                  [[20.0 + k, 10.0 + k] for k in range(4)])
    # without the joints metadata the first state's name order is the graph's
    rec = read_joint_states(_write(tmp_path / 'bag2', rows, truth=truth))
    np.testing.assert_array_equal(rec.truth_of(['a']), [[20.0 + k] for k in range(4)])


def test_no_joint_states(tmp_path):
    with BagWriter(tmp_path / 'bag') as w:
        w.add_topic('/reference', DEFAULT_TOPICS['/reference'])
        w.write('/reference', typestore().serialize_cdr(
            typestore().types['trajectory_msgs/msg/JointTrajectory'](
                header=typestore().types['std_msgs/msg/Header'](
                    stamp=typestore().types['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                    frame_id=''), joint_names=[], points=[]),
            'trajectory_msgs/msg/JointTrajectory'), 0)
    with pytest.raises(BagError, match='no /joint_states'):
        read_joint_states(tmp_path / 'bag')
