"""
rosbag2 (mcap) bags for the recorder and ``analyze`` (pure Python, no rclpy).

:mod:`.writer` (:class:`BagWriter`), :mod:`.reader` (:func:`read_raw`: messages, with
salvage of damaged files), :mod:`.trace` (:func:`read_trace`: the run's per-step trace),
:mod:`.types` (message types and QoS of connections), :mod:`.errors`.
"""

from adaptive_friction_ros.bag.errors import BagError, BagWarning
from adaptive_friction_ros.bag.reader import iter_decoded, RawMessage, read_raw
from adaptive_friction_ros.bag.trace import read_trace
from adaptive_friction_ros.bag.types import (DEFAULT_TOPICS, make_qos, METADATA_NAME,
                                             normalize_type, qos_from_rclpy, typestore)
from adaptive_friction_ros.bag.writer import BagWriter

__all__ = [
    'BagError', 'BagWarning', 'BagWriter', 'DEFAULT_TOPICS', 'METADATA_NAME', 'RawMessage',
    'make_qos', 'normalize_type', 'qos_from_rclpy', 'read_raw', 'read_trace', 'typestore',
    'iter_decoded',
]
