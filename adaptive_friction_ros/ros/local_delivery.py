"""
In-process delivery between the realtime nodes of one process (a composed container).

rclpy has no intra-process communication: a message between two nodes of one process
goes through the middleware, which queues it as one executor event per reader, so a
composed cycle (plant timer, state, estimate, command) took three executor events after
the timer's (210-309 us from the plant's wake-up to the command, p50, of which the
callbacks were about 120; bench/README.md, session 13).  With :class:`LocalDelivery` on
for a process, as rclcpp's ``use_intra_process_comms``, each serialized message a node
publishes is also handed to the readers of its topic in the same process, in the
executor callback that published it, after that callback (a FIFO: a reader's own
publishes queue behind it), so the cycle's chain runs in one executor event.

Nothing else changes: every message is still published to the middleware, so other
processes (the launcher's monitor, a recorder, ``ros2 topic echo``) see the same streams,
and a message from another process (a fault injector) reaches the node as before.  The
middleware's copy of a locally delivered message is still delivered to the local reader
(rclpy cannot ask it to ignore local publications); the reader drops it as an echo: it
keeps the payloads it had locally (:class:`LocalReader`, at most ``ECHO_WINDOW``) and
drops an arrival equal to one of them, with the older ones (a latest-wins reader's queue
dropped those).  An outside message with exactly the bytes of a local one still pending
is dropped too: it says what the node already took.

Work that must not delay a cycle (a node's /diagnostics report: 130-530 us, up to half a
1 kHz period) waits for the cycle's slack (:meth:`LocalDelivery.defer`): it runs after
the drain of the next event that closed a cycle (a writer made with ``closes_cycle``, the
controller's command: the last message of the chain), one item per such event.

Only realtime nodes take part (:meth:`LoopNode.create_writer
<adaptive_friction_ros.ros.loop_node.LoopNode.create_writer>`): a lockstep chain never
ends (each command makes the next state), so one executor event would run the whole run.
"""

from __future__ import annotations

from collections import deque
from typing import Callable

__all__ = ['LocalDelivery', 'LocalReader', 'ECHO_WINDOW']

#: Payloads a reader keeps to recognise the middleware's copies of its local deliveries.
ECHO_WINDOW = 64

_DELIVERIES: dict[object, 'LocalDelivery'] = {}


class LocalReader:
    """One local reader of a topic: its callback and the payloads it took locally."""

    def __init__(self, topic: str, msg_type: type, on_bytes: Callable[[bytes], None]) -> None:
        self.topic = topic
        self.msg_type = msg_type
        self.on_bytes = on_bytes
        #: payloads delivered locally whose middleware copy has not arrived yet
        self.pending: deque[bytes] = deque(maxlen=ECHO_WINDOW)
        #: middleware copies dropped as echoes of local deliveries
        self.echoes = 0

    def is_echo(self, data: bytes) -> bool:
        """Return whether ``data`` from the middleware is the copy of a local delivery."""
        pending = self.pending
        if not pending:
            return False
        if pending[0] == data:          # the usual case: the oldest, in order
            pending.popleft()
        else:
            try:
                i = pending.index(data)
            except ValueError:
                return False
            for _ in range(i + 1):      # the ones before it were dropped on the way
                pending.popleft()
        self.echoes += 1
        return True


class LocalDelivery:
    """The in-process delivery of one process (one rclpy context); see the module docstring."""

    def __init__(self) -> None:
        self._readers: dict[str, list[LocalReader]] = {}
        self._queue: deque[tuple[LocalReader, bytes]] = deque()
        self._deferred: deque[Callable[[], None]] = deque()
        self._running = False
        self._closed = False        # the running event published a cycle's last message
        #: messages handed to local readers
        self.delivered = 0
        #: writers of this process whose message closes a cycle (the controller's command)
        self.closers = 0

    @classmethod
    def enable(cls, context) -> 'LocalDelivery':
        """Turn local delivery on for the nodes ``context`` creates from now on."""
        if context not in _DELIVERIES:
            _DELIVERIES[context] = cls()
        return _DELIVERIES[context]

    @classmethod
    def of(cls, context) -> 'LocalDelivery | None':
        """Return the local delivery of ``context``, or None if it is off."""
        return _DELIVERIES.get(context)

    @classmethod
    def disable(cls, context) -> None:
        """Turn it off for ``context`` (the process's nodes are gone)."""
        _DELIVERIES.pop(context, None)

    def reader(self, topic: str, msg_type: type,
               on_bytes: Callable[[bytes], None]) -> LocalReader:
        """Add a local reader of ``topic`` (resolved name) and return it."""
        entry = LocalReader(topic, msg_type, on_bytes)
        self._readers.setdefault(topic, []).append(entry)
        return entry

    def remove(self, entry: LocalReader) -> None:
        """Remove a reader (its subscription is destroyed); queued messages to it are dropped."""
        readers = self._readers.get(entry.topic, [])
        if entry in readers:
            readers.remove(entry)
        kept = [item for item in self._queue if item[0] is not entry]
        self._queue.clear()     # in place: a running delivery loop holds this deque
        self._queue.extend(kept)

    def publish(self, topic: str, msg_type: type, data: bytes, *,
                closes_cycle: bool = False) -> None:
        """
        Hand ``data`` (serialized, already published) to ``topic``'s local readers.

        ``closes_cycle``: it is the cycle's last message (its slack begins).
        """
        if closes_cycle:
            self._closed = True
        readers = self._readers.get(topic)
        if not readers:
            return
        for entry in readers:
            if entry.msg_type is msg_type:
                entry.pending.append(data)
                self._queue.append((entry, data))
        if not self._running:           # published outside a callback: deliver now
            self.run(None)

    def defer(self, work: Callable[[], None]) -> None:
        """
        Run ``work`` in the slack of the process's cycle.

        That is after the local deliveries of the next executor event that closes a cycle
        (one deferred item per such event, in order), or of the next event at all when no
        writer of the process closes cycles; called outside an event, ``work`` runs now.
        Work that waits for a cycle that never comes stays queued: its owner, which knows
        how long it may wait, does it itself and makes the queued call a no-op.
        """
        if not self._running:
            work()
            return
        self._deferred.append(work)

    def run(self, callback: Callable[..., None] | None, *args) -> None:
        """
        Run an executor callback, then the local deliveries it (and they) queued.

        Then one deferred item, if the event closed a cycle (:meth:`defer`).
        """
        if self._running:
            if callback is not None:
                callback(*args)
            return
        self._running = True
        self._closed = False
        try:
            if callback is not None:
                callback(*args)
            self._drain()
            if self._deferred and (self._closed or not self.closers):
                self._deferred.popleft()()
                self._drain()
        finally:
            self._running = False

    def _drain(self) -> None:
        queue = self._queue
        while queue:
            entry, data = queue.popleft()
            self.delivered += 1
            entry.on_bytes(data)
