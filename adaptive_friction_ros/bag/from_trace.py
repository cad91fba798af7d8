"""
A lockstep bag written straight from an offline trace (no ROS graph): :func:`write_trace_bag`.

Per step k it writes what a lockstep graph records (docs/CONTRACTS.md): ``/clock``,
``/joint_states`` (stamp t_k, position, velocity and the effort applied over the step that
ended at t_k: the command u_{k-1} clipped to the plant's ``effort_limit``, 0 at k = 0, as
the plant reports it), ``/reference``, ``/plant/friction_truth``, ``/friction_estimate`` and
``/effort_commands`` (arrays in the graph's joint order).  ``names`` renames the joints (a
robot's names), ``state_order`` lists the ``/joint_states`` names in the order they are
sent, and ``extra`` adds joints that are not the run's (a robot's other joints, with their
own made-up motion and effort).  A plant seen through a sensor model is refused: its
reported effort is not the clipped command.  Used by the tests; a bag recorded from the
lockstep ROS graph holds the same messages.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.bag.errors import BagError
from adaptive_friction_ros.bag.types import DEFAULT_TOPICS, make_qos, typestore
from adaptive_friction_ros.bag.writer import BagWriter
import numpy as np

__all__ = ['write_trace_bag', 'applied_effort']


def applied_effort(u: np.ndarray, effort_limit: Sequence[float]) -> np.ndarray:
    """Return the effort applied over the step ending at each row: u_{k-1} clipped, 0 first."""
    u = np.asarray(u, dtype=float)
    applied = np.zeros_like(u)
    applied[1:] = u[:-1]
    for j, lim in enumerate(effort_limit):
        if lim > 0.0:
            applied[:, j] = np.clip(applied[:, j], -lim, lim)
    return applied


class _Messages:
    """The message types of the Jazzy type store and their serialisation."""

    def __init__(self) -> None:
        self.ts = typestore()
        self.types = self.ts.types

    def stamp(self, t_ns: int) -> Any:
        return self.types['builtin_interfaces/msg/Time'](sec=t_ns // 10**9,
                                                         nanosec=t_ns % 10**9)

    def header(self, t_ns: int) -> Any:
        return self.types['std_msgs/msg/Header'](stamp=self.stamp(t_ns), frame_id='')

    def array(self, values: Sequence[float]) -> bytes:
        t = self.types
        n = len(values)
        dim = t['std_msgs/msg/MultiArrayDimension'](label='joints', size=n, stride=n)
        msg = t['std_msgs/msg/Float64MultiArray'](
            layout=t['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0),
            data=np.asarray(values, dtype=np.float64))
        return self.ts.serialize_cdr(msg, 'std_msgs/msg/Float64MultiArray')

    def serialize(self, msg: Any, msgtype: str) -> bytes:
        return self.ts.serialize_cdr(msg, msgtype)


def write_trace_bag(trace: Any, path: str | os.PathLike, *, effort_limit: Sequence[float],
                    names: Mapping[str, str] | None = None,
                    state_order: Sequence[str] | None = None,
                    extra: Sequence[str] = (), sensor: bool = False) -> Any:
    """
    Write ``trace`` (a closed-loop :class:`~adaptive_friction_ros.core.trace.Trace`) as a bag.

    ``effort_limit`` is the plant's, in the trace's joint order.  Returns the path.
    """
    if sensor:
        raise BagError('a plant with a sensor model reports another effort; record it from '
                       'the ROS graph instead')
    msgs = _Messages()
    graph = [(names or {}).get(j, j) for j in trace.joints]
    order = list(state_order) if state_order is not None else graph + list(extra)
    if sorted(order) != sorted(graph + list(extra)):
        raise BagError(f'state_order {order} must list the joints {graph + list(extra)}')
    x, v = np.asarray(trace.x, dtype=float), np.asarray(trace.v, dtype=float)
    u = np.asarray(trace.u, dtype=float)
    applied = applied_effort(u, effort_limit)
    dt_ns = int(round(trace.dt * 1e9))
    custom = {'scenario': trace.scenario, 'joints': json.dumps(graph), 'dt_ns': str(dt_ns),
              'mode': 'lockstep', 'source': 'offline trace'}
    qos = [make_qos(durability='transient_local', depth=1000)]
    t = msgs.types
    with BagWriter(path, custom_data=custom) as writer:
        for topic in ('/clock', '/joint_states', '/reference', '/plant/friction_truth',
                      '/friction_estimate', '/effort_commands'):
            writer.add_topic(topic, DEFAULT_TOPICS[topic], qos=qos)
        col = {name: j for j, name in enumerate(graph)}
        for k in range(len(trace.t)):
            t_ns = k * dt_ns
            values = []
            for name in order:
                if name in col:
                    j = col[name]
                    values.append((x[k, j], v[k, j], applied[k, j]))
                else:       # another joint of the robot: a slow swing of its own
                    phase = 0.5 * t_ns / 1e9 + len(name)
                    values.append((math.sin(phase), 0.5 * math.cos(phase), 3.0 + len(name)))
            js = t['sensor_msgs/msg/JointState'](
                header=msgs.header(t_ns), name=list(order),
                position=np.array([a for a, _, _ in values]),
                velocity=np.array([b for _, b, _ in values]),
                effort=np.array([c for _, _, c in values]))
            ref = t['trajectory_msgs/msg/JointTrajectory'](
                header=msgs.header(t_ns), joint_names=graph,
                points=[t['trajectory_msgs/msg/JointTrajectoryPoint'](
                    positions=np.asarray(trace.xd[k], dtype=float),
                    velocities=np.asarray(trace.vd[k], dtype=float),
                    accelerations=np.asarray(trace.ad[k], dtype=float),
                    effort=np.zeros(0),
                    time_from_start=t['builtin_interfaces/msg/Duration'](sec=0, nanosec=0))])
            clock = t['rosgraph_msgs/msg/Clock'](clock=msgs.stamp(t_ns))
            writer.write('/clock', msgs.serialize(clock, 'rosgraph_msgs/msg/Clock'), t_ns)
            writer.write('/joint_states', msgs.serialize(js, 'sensor_msgs/msg/JointState'), t_ns)
            writer.write('/reference', msgs.serialize(
                ref, 'trajectory_msgs/msg/JointTrajectory'), t_ns)
            writer.write('/plant/friction_truth', msgs.array(trace.kc[k]), t_ns)
            writer.write('/friction_estimate', msgs.array(trace.khat[k]), t_ns)
            writer.write('/effort_commands', msgs.array(u[k]), t_ns)
    return path
