"""
Publishers that count what they send and never send a non-finite number.

A node publishes through these wrappers (composition, no patched ``publish``): the counts
feed the "sent on exit" log line (the recorder tests compare it with the bag) and
/diagnostics; :class:`ArrayWriter` packs the values into one preallocated serialized
Float64MultiArray (:mod:`~adaptive_friction_ros.core.cdr_writer`: rclpy's conversion of a
message object costs more than the publish's own work) and refuses a command or estimate
with a NaN or an infinity (counted as ``refused``), so no node ever publishes one.
"""

from __future__ import annotations

from typing import Any, Sequence

from adaptive_friction_ros.core.cdr_writer import Float64MultiArrayWriter
from adaptive_friction_ros.ros.messages import finite

__all__ = ['Writer', 'ArrayWriter']


class Writer:
    """A publisher and the number of messages sent through it."""

    def __init__(self, publisher: Any, *, local: Any = None, closes_cycle: bool = False) -> None:
        self.publisher = publisher
        self.sent = 0
        #: the process's LocalDelivery when this realtime writer's readers may be local
        self.local = local
        #: its message is the last of a cycle (local delivery: the cycle's slack follows)
        self.closes_cycle = closes_cycle
        self._topic = publisher.topic_name
        self._msg_type = publisher.msg_type

    @property
    def topic_name(self) -> str:
        """Return the resolved topic name."""
        return self.publisher.topic_name

    def publish(self, msg: Any) -> None:
        """
        Publish ``msg`` (a message, or its serialized bytes) and count it.

        Serialized bytes also go to the readers of the topic in this process when local
        delivery is on (:mod:`~.local_delivery`); a message object reaches them through
        the middleware only.
        """
        self.publisher.publish(msg)
        self.sent += 1
        if self.local is not None and isinstance(msg, bytes):
            self.local.publish(self._topic, self._msg_type, msg, closes_cycle=self.closes_cycle)

    def subscription_count(self) -> int:
        """Return the number of matched subscriptions."""
        return self.publisher.get_subscription_count()


class ArrayWriter(Writer):
    """Per-joint values as std_msgs/Float64MultiArray with ``layout.dim[0].label = 'joints'``."""

    def __init__(self, publisher: Any, n: int, *, local: Any = None,
                 closes_cycle: bool = False) -> None:
        super().__init__(publisher, local=local, closes_cycle=closes_cycle)
        self._cdr = Float64MultiArrayWriter(n, 'joints')
        self.n = n
        self.refused = 0

    def publish_values(self, values: Sequence[float]) -> bool:
        """Publish ``values`` (one per joint); return False (and count) if not all finite."""
        if len(values) != self.n or not finite(values):
            self.refused += 1
            return False
        self.publish(self._cdr.pack(values))
        return True
