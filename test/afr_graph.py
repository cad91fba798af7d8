"""
A test's own rclpy node on the live graph: publishers, recordings, service calls.

``GraphProbe(context, qos_mode=...)`` publishes states, references and estimates as a plant,
a reference or an estimator would (``qos_mode='lockstep'`` gives the transient-local QoS a
lockstep node expects), records what the nodes publish, and calls services and the
rcl_interfaces parameter services exactly as ``ros2 param set`` / ``ros2 service call`` do.
Import it in tests as ``from afr_graph import GraphProbe`` (``test/`` is on sys.path).
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from afr_testing import wait_for

DT_NS = 1_000_000


def double_array(name: str, values: Sequence[float]):
    """Return an rcl_interfaces Parameter holding a double array."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    return Parameter(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=list(values)))


def string_value(name: str, value: str):
    """Return an rcl_interfaces Parameter holding a string."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                     string_value=value))


def bool_value(name: str, value: bool):
    """Return an rcl_interfaces Parameter holding a bool."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                                     bool_value=value))


class GraphProbe:
    """The test's rclpy node: publishers, subscriptions, service calls."""

    def __init__(self, context, *, qos_mode: str = 'realtime', namespace: str = '/',
                 khat_topic: str = '/friction_estimate', name: str = 'graph_probe',
                 listen: tuple[str, ...] = ('friction_estimate', 'effort_commands',
                                            'diagnostics')) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from adaptive_friction_ros.ros.qos import publisher_qos

        self.node = rclpy.create_node(name, namespace=namespace, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        qos = publisher_qos(qos_mode)
        self.state_pub = self.node.create_publisher(JointState, 'joint_states', qos)
        self.ref_pub = self.node.create_publisher(JointTrajectory, 'reference', qos)
        self.khat_pub = self.node.create_publisher(Float64MultiArray, khat_topic, qos)
        self.estimates: list[list[float]] = []
        self.commands: list[list[float]] = []
        self.command_times: list[float] = []
        self.states: list[Any] = []
        self.state_times: list[float] = []
        self.diagnostics: dict[str, list[tuple[float, dict, int]]] = {}
        # only what the test listens to: a Python probe cannot keep up with everything
        if 'friction_estimate' in listen:
            self.node.create_subscription(Float64MultiArray, 'friction_estimate',
                                          lambda m: self.estimates.append(list(m.data)), qos)
        if 'effort_commands' in listen:
            self.node.create_subscription(Float64MultiArray, 'effort_commands',
                                          self._on_command, 1000)
        if 'joint_states' in listen:
            self.node.create_subscription(JointState, 'joint_states', self._on_state, 1000)
        if 'diagnostics' in listen:
            self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)

    def _on_command(self, msg) -> None:
        self.commands.append(list(msg.data))
        self.command_times.append(time.monotonic())

    def _on_state(self, msg) -> None:
        self.states.append(msg)
        self.state_times.append(time.monotonic())

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            name = status.name.split(':')[0]
            values = {kv.key: kv.value for kv in status.values}
            self.diagnostics.setdefault(name, []).append((time.monotonic(), values,
                                                          status.level))

    def spin(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for a callback, then run what else is ready (a batch)."""
        self.executor.spin_once(timeout_sec=timeout)
        for _ in range(100):    # one callback per spin_once: drain what queued meanwhile
            self.executor.spin_once(timeout_sec=0.0)

    def wait(self, condition, timeout_s: float = 20.0, what: str = '') -> None:
        """Spin until ``condition()`` holds; fail the test with ``what`` on a timeout."""
        assert wait_for(condition, timeout_s=timeout_s, interval_s=0.01, spin=self.spin), what

    def call(self, srv_type, name: str, request):
        """Call a service (waiting for it) and return the response."""
        client = self.node.create_client(srv_type, name)
        try:
            self.wait(client.service_is_ready, 30.0, f'service {name} not available')
            future = client.call_async(request)
            self.wait(future.done, 10.0, f'{name} did not answer')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def set_param(self, node: str, param):
        """Set one parameter through rcl_interfaces/SetParameters; return its result."""
        from rcl_interfaces.srv import SetParameters
        result = self.call(SetParameters, f'{node}/set_parameters',
                           SetParameters.Request(parameters=[param]))
        return result.results[0]

    def get_values(self, node: str, *names: str) -> list:
        """Return parameter values (as Python values) through GetParameters."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        result = self.call(GetParameters, f'{node}/get_parameters',
                           GetParameters.Request(names=list(names)))
        return [parameter_value_to_python(v) for v in result.values]

    def publish_state(self, stamp_ns: int, x: Sequence[float], v: Sequence[float],
                      u: Sequence[float], names: Sequence[str] = ('joint1',)) -> None:
        """Publish a JointState stamped ``stamp_ns``."""
        from sensor_msgs.msg import JointState
        msg = JointState(name=list(names), position=[float(a) for a in x],
                         velocity=[float(a) for a in v], effort=[float(a) for a in u])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 10**9)
        self.state_pub.publish(msg)

    def publish_reference(self, stamp_ns: int, pos: Sequence[float], vel: Sequence[float],
                          acc: Sequence[float], names: Sequence[str] = ('joint1',)) -> None:
        """Publish a one-point JointTrajectory stamped ``stamp_ns``."""
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
        msg = JointTrajectory(joint_names=list(names), points=[JointTrajectoryPoint(
            positions=[float(a) for a in pos], velocities=[float(a) for a in vel],
            accelerations=[float(a) for a in acc])])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 10**9)
        self.ref_pub.publish(msg)

    def publish_array(self, publisher, values: Sequence[float]) -> None:
        """Publish a Float64MultiArray of ``values`` on ``publisher``."""
        from std_msgs.msg import Float64MultiArray
        publisher.publish(Float64MultiArray(data=[float(v) for v in values]))

    def close(self) -> None:
        """Destroy the node and its executor."""
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()
