"""Fixtures of the bag tests: synthetic lockstep runs serialized with the rosbags typestore."""

from __future__ import annotations

import json
import math
from pathlib import Path

from adaptive_friction_ros.bag import BagWriter, DEFAULT_TOPICS, make_qos, typestore
import pytest

DT_NS = 1_000_000


def synth_messages(steps: int, joints=('joint1',), *, kc=50.0, clock=True,
                   start_ns: int = 0, state_order=None, ref_order=None):
    """
    Yield (topic, cdr bytes, log_time_ns, values) of a synthetic lockstep run.

    Per step k: /clock, /joint_states (stamp k*dt), /reference (same stamp),
    /plant/friction_truth, /friction_estimate, /effort_commands -- the lockstep order.
    ``values`` is the dict of what was encoded, for checking the read-back trace.
    ``state_order`` / ``ref_order`` permute the joints in /joint_states / /reference (every
    joint's values differ, so a reader that ignores the names reads the wrong joint).
    """
    ts = typestore()
    Time = ts.types['builtin_interfaces/msg/Time']
    Header = ts.types['std_msgs/msg/Header']
    JointState = ts.types['sensor_msgs/msg/JointState']
    JT = ts.types['trajectory_msgs/msg/JointTrajectory']
    JTP = ts.types['trajectory_msgs/msg/JointTrajectoryPoint']
    Duration = ts.types['builtin_interfaces/msg/Duration']
    F64 = ts.types['std_msgs/msg/Float64MultiArray']
    Layout = ts.types['std_msgs/msg/MultiArrayLayout']
    Dim = ts.types['std_msgs/msg/MultiArrayDimension']
    Clock = ts.types['rosgraph_msgs/msg/Clock']
    import numpy as np
    n = len(joints)

    def arr(values):
        return F64(layout=Layout(dim=[Dim(label='joints', size=n, stride=n)], data_offset=0),
                   data=np.asarray(values, dtype=np.float64))

    for k in range(steps):
        t_ns = start_ns + k * DT_NS
        t = (t_ns - start_ns) / 1e9
        stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        x = [math.sin(t + j) for j in range(n)]
        v = [math.cos(t + j) for j in range(n)]
        xd = [(1.0 + j) * (1.0 if (t % 2.0) < 1.0 else -1.0) for j in range(n)]
        khat = [kc * (1 - math.exp(-t)) + j for j in range(n)]
        u = [10.0 * (xd[j] - x[j]) + j for j in range(n)]
        values = {'t': t, 'x': x, 'v': v, 'xd': xd, 'khat': khat, 'kc': [kc] * n, 'u': u}
        log = t_ns
        if clock:
            yield '/clock', ts.serialize_cdr(Clock(clock=stamp), 'rosgraph_msgs/msg/Clock'), \
                log, values
        order = list(state_order) if state_order is not None else list(range(n))
        js = JointState(header=Header(stamp=stamp, frame_id=''),
                        name=[joints[i] for i in order],
                        position=np.asarray([x[i] for i in order]),
                        velocity=np.asarray([v[i] for i in order]), effort=np.zeros(n))
        yield '/joint_states', ts.serialize_cdr(js, 'sensor_msgs/msg/JointState'), log, values
        r_order = list(ref_order) if ref_order is not None else list(range(n))
        ref = JT(header=Header(stamp=stamp, frame_id=''),
                 joint_names=[joints[i] for i in r_order],
                 points=[JTP(positions=np.asarray([xd[i] for i in r_order]),
                             velocities=np.zeros(n),
                             accelerations=np.zeros(n), effort=np.zeros(0),
                             time_from_start=Duration(sec=0, nanosec=0))])
        yield '/reference', ts.serialize_cdr(ref, 'trajectory_msgs/msg/JointTrajectory'), \
            log, values
        yield '/plant/friction_truth', ts.serialize_cdr(arr([kc] * n),
                                                        'std_msgs/msg/Float64MultiArray'), \
            log, values
        yield '/friction_estimate', ts.serialize_cdr(arr(khat),
                                                     'std_msgs/msg/Float64MultiArray'), \
            log, values
        yield '/effort_commands', ts.serialize_cdr(arr(u), 'std_msgs/msg/Float64MultiArray'), \
            log, values


def write_synth_bag(path: Path, steps: int, *, joints=('joint1',), topics=None,
                    custom=None, clock=True, close=True, state_order=None, ref_order=None,
                    **kw) -> tuple[BagWriter, list]:
    """Write a synthetic run to a new bag; return (writer, per-step values)."""
    topics = set(topics or DEFAULT_TOPICS)
    custom = dict(custom if custom is not None else {
        'scenario': 'synthetic', 'joints': json.dumps(list(joints)), 'dt_ns': str(DT_NS)})
    writer = BagWriter(path, custom_data=custom, **kw).open()
    rows = []
    for topic, data, log, values in synth_messages(steps, joints, clock=clock,
                                                   state_order=state_order,
                                                   ref_order=ref_order):
        if topic not in topics:
            continue
        if not writer.has_topic(topic):
            writer.add_topic(topic, DEFAULT_TOPICS[topic],
                             qos=[make_qos(durability='transient_local', depth=1000)])
        writer.write(topic, data, log)
        if topic == '/joint_states':
            rows.append(values)
    if close:
        writer.close()
    return writer, rows


@pytest.fixture
def synth_bag(tmp_path):
    """
    Return a factory of synthetic bags: call it with the step count and options.

    The factory returns ``(bag_path, rows)``.
    """
    counter = [0]

    def make(steps: int = 200, **kw):
        counter[0] += 1
        path = tmp_path / f'bag{counter[0]}'
        _, rows = write_synth_bag(path, steps, **kw)
        return path, rows
    return make


# ------------------------------------------------------------------ a live graph + recorder
RUN_NODES = ('plant', 'reference', 'estimator', 'controller')
DATA_TOPICS = ('/joint_states', '/reference', '/friction_estimate', '/effort_commands',
               '/plant/friction_truth')


class GraphRun:
    """
    The four run nodes and the recorder as installed executables, plus an observer node.

    The recorder is started exactly as the launcher does it (``recorder --ros-args -p
    output:=DIR [-p use_sim_time:=true]``).  The observer waits on graph conditions and the
    recorder's /diagnostics (message counts per topic), never on fixed sleeps.
    """

    def __init__(self, guard, env, context, repo_root: Path) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from diagnostic_msgs.msg import DiagnosticArray
        self.guard, self.env, self.repo_root = guard, env, repo_root
        self.node = rclpy.create_node('bag_test_observer', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.recorder_status: dict[str, str] = {}
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)
        self.procs: dict[str, object] = {}
        self.mode = 'lockstep'

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            if status.name.startswith('/recorder:'):
                self.recorder_status = {kv.key: kv.value for kv in status.values}

    def spin(self, timeout_s: float = 0.02) -> None:
        """Run the observer's callbacks for up to ``timeout_s``."""
        self.executor.spin_once(timeout_sec=timeout_s)

    def wait(self, condition, timeout_s: float, what: str) -> None:
        """Spin until ``condition()`` holds; fail the test naming ``what`` on time-out."""
        from afr_testing import wait_for
        if not wait_for(condition, timeout_s=timeout_s, spin=self.spin):
            logs = {name: self.guard.output(p)[-1500:] for name, p in self.procs.items()}
            pytest.fail(f'timed out waiting for {what}; logs: {logs}')

    def start_recorder(self, bag: Path, *extra: str):
        """Start the recorder as the launcher does."""
        cmd = ['recorder', '--ros-args', '-p', f'output:={bag}']
        if self.mode == 'lockstep':
            cmd += ['-p', 'use_sim_time:=true']
        cmd += list(extra)
        self.procs['recorder'] = self.guard.popen(cmd, env=self.env)
        return self.procs['recorder']

    def start_nodes(self, scenario: str = 'fig3a', *, steps: int = 0) -> None:
        """Start plant, reference, estimator, controller of a scenario (plant not started)."""
        params = self.repo_root / 'config' / 'scenarios' / f'{scenario}.yaml'
        for name in RUN_NODES:
            cmd = [name, '--ros-args', '--params-file', str(params),
                   '-p', f'mode:={self.mode}']
            if self.mode == 'lockstep':
                cmd += ['-p', 'use_sim_time:=true']
            if name == 'plant':
                cmd += ['-p', 'autostart:=false']
                if steps:
                    cmd += ['-p', f'max_steps:={steps}']
            self.procs[name] = self.guard.popen(cmd, env=self.env)

    def _recorder_subscribed(self, topic: str) -> bool:
        return any(i.node_name == 'recorder'
                   for i in self.node.get_subscriptions_info_by_topic(topic))

    def connected(self) -> bool:
        """Return True once the recorder listens to every data topic and all nodes publish."""
        node = self.node
        topics = DATA_TOPICS + (('/clock',) if self.mode == 'lockstep' else ())
        return (all(node.count_publishers(t) >= 1 for t in topics)
                and all(self._recorder_subscribed(t) for t in topics)
                and node.count_subscribers('/joint_states') >= 3
                and node.count_subscribers('/reference') >= 2
                and node.count_subscribers('/friction_estimate') >= 2
                and node.count_subscribers('/effort_commands') >= 2
                and self.recorder_status.get('metadata_pending') == '0')

    def start_plant(self) -> None:
        """Call plant/start (std_srvs/Trigger) and check it was accepted."""
        from std_srvs.srv import Trigger
        client = self.node.create_client(Trigger, '/plant/start')
        self.wait(client.service_is_ready, 30.0, 'the plant/start service')
        future = client.call_async(Trigger.Request())
        self.wait(future.done, 30.0, 'the plant/start response')
        assert future.result().success, future.result().message

    def count(self, topic: str) -> int:
        """Return the recorder's last reported message count of ``topic``."""
        return int(self.recorder_status.get(f'count {topic}', '0'))

    def stop(self, name: str, sig=None) -> int:
        """Stop one process (SIGINT by default); return its exit code."""
        import signal as _signal
        return self.guard.stop(self.procs[name], timeout_s=25.0,
                               sig=_signal.SIGINT if sig is None else sig)

    def close(self) -> None:
        """Destroy the observer node."""
        self.executor.remove_node(self.node)
        self.node.destroy_node()


@pytest.fixture
def graph(process_guard, node_env, ros_context, repo_root):
    """Return a :class:`GraphRun` on the test's domain id."""
    run = GraphRun(process_guard, node_env, ros_context, repo_root)
    try:
        yield run
    finally:
        run.close()
