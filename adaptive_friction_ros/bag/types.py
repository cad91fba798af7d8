"""
Message types and QoS profiles of bag connections (rosbags, the ROS 2 Jazzy type store).

No rclpy here: :func:`qos_from_rclpy` converts a profile by its attributes, so the bag code
runs (and is tested) without a ROS graph.
"""

from __future__ import annotations

from typing import Any

from adaptive_friction_ros.core.topics import TOPIC_TYPES

__all__ = ['DEFAULT_TOPICS', 'METADATA_NAME', 'typestore', 'make_qos', 'qos_from_rclpy',
           'normalize_type']

#: The topics of the interface contract as a graph in the root namespace names them
#: (what the recorder records by default there).
DEFAULT_TOPICS: dict[str, str] = {
    (name if name.startswith('/') else '/' + name): msgtype
    for name, msgtype in TOPIC_TYPES.items()}

#: Name of the mcap Metadata record holding this package's custom data (also in
#: metadata.yaml ``custom_data``).
METADATA_NAME = 'adaptive_friction_ros'

_TYPESTORE = None


def typestore():
    """Return the rosbags type store of ROS 2 Jazzy (cached)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import get_typestore, Stores
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


# ----------------------------------------------------------------------------------- QoS
_INF_SEC, _INF_NSEC = 9223372036, 854775807     # rmw's "infinite" duration, as Jazzy writes it


def make_qos(*, reliability: str = 'reliable', durability: str = 'volatile',
             history: str = 'keep_last', depth: int = 10):
    """Return a rosbags ``Qos`` (offered profile); durations are left infinite."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    inf = QosTime(_INF_SEC, _INF_NSEC)
    return Qos(QosHistory[history.upper()], int(depth), QosReliability[reliability.upper()],
               QosDurability[durability.upper()], inf, inf, QosLiveliness.AUTOMATIC, inf,
               False)


def qos_from_rclpy(profile: Any):
    """Convert an rclpy ``QoSProfile`` (duck-typed, rclpy not imported) to a rosbags ``Qos``."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)

    def enum(cls, value):
        name = getattr(value, 'name', str(value)).upper()
        try:
            return cls[name]
        except KeyError:
            return cls.UNKNOWN

    def dur(value):
        ns = int(getattr(value, 'nanoseconds', 0))
        if ns <= 0 or ns >= _INF_SEC * 10**9:
            return QosTime(_INF_SEC, _INF_NSEC)
        return QosTime(ns // 10**9, ns % 10**9)

    return Qos(enum(QosHistory, profile.history), int(profile.depth),
               enum(QosReliability, profile.reliability),
               enum(QosDurability, profile.durability), dur(profile.deadline),
               dur(profile.lifespan), enum(QosLiveliness, profile.liveliness),
               dur(profile.liveliness_lease_duration),
               bool(getattr(profile, 'avoid_ros_namespace_conventions', False)))


def normalize_type(msgtype: str) -> str:
    """Return the ROS 2 type name with ``/msg/`` (sensor_msgs/JointState -> .../msg/...)."""
    parts = msgtype.strip().split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    return msgtype.strip()
