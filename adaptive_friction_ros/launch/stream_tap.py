"""
:class:`StreamTap`: the run's five streams read inside the composed container (lockstep).

The launcher's monitor reads every message of the five streams from its own process.  In
lockstep it must read them reliably (rows pair by sequence number), and a reliable reader in
another process costs each writer a shared-memory delivery, a wake-up and the reliable
protocol's bookkeeping per message: measured on fig3e composed, the graph ran 1380-1950
steps/s observed that way and 2100-2880 unobserved (bench/README.md, session 10).  With
``container --observe FILE`` (what ``launcher --compose`` passes in lockstep) the streams are
read in the container's own process, where Fast DDS hands a message to a reader directly,
and the launcher's monitor reads only this tap's progress:

* the node ``observer`` holds the raw subscriptions (the monitor's topics and QoS); they are
  never spun: ``observer_control``'s steady timer polls them every :data:`POLL_S` into a
  :class:`~.observed.StreamLog` (the monitor's own store), with each message's info
  (sequence number, source and reception times);
* ``observer/progress`` (std_msgs/Int64MultiArray): the messages taken per stream, in
  :data:`~.observed.TOPICS` order, after each poll;
* ``observer/dump`` (std_srvs/Trigger): writes every message taken so far to FILE
  (:func:`write_streams`, atomically) and answers with its path.

The launcher calls ``observer/dump`` once every stream holds a run's worth of messages,
reads the file back (:func:`read_streams`) and builds the trace from it as from its own
readers.  Realtime keeps the monitor's best-effort readers in the launcher: a poll here
takes its messages in a burst inside the container's only thread, which a 1 kHz cycle
would feel as jitter; lockstep has no deadline to miss.
"""

from __future__ import annotations

import os
from pathlib import Path
import zipfile

from adaptive_friction_ros.launch.observed import StreamLog, TOPICS
from adaptive_friction_ros.ros.qos import observer_qos
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile
from std_msgs.msg import Int64MultiArray
from std_srvs.srv import Trigger

__all__ = ['StreamTap', 'TAP_NAME', 'PROGRESS_TOPIC', 'DUMP_SERVICE', 'POLL_S',
           'write_streams', 'read_streams', 'StreamsError']

#: The tap's subscription node (the subscriber of the five streams on the graph).
TAP_NAME = 'observer'
PROGRESS_TOPIC = 'observer/progress'
DUMP_SERVICE = 'observer/dump'
#: Poll period of the subscriptions, s: up to ~60 messages a stream wait at 3000 steps/s,
#: far below the reader's depth.
POLL_S = 0.02


class StreamsError(RuntimeError):
    """A streams file that cannot be read."""


def write_streams(path: str | Path, log: StreamLog) -> Path:
    """
    Write the streams of ``log`` to ``path`` (.npz, replaced atomically); return the path.

    Per stream ``key``: ``key.bytes`` (the payloads, concatenated), ``key.sizes`` and the
    int64 columns ``key.seq``, ``key.recv``, ``key.sent`` (:attr:`.StreamLog.COLUMNS`).
    """
    path = Path(path)
    arrays = {}
    for key, payloads in log.data.items():
        arrays[f'{key}.bytes'] = np.frombuffer(b''.join(payloads), dtype=np.uint8)
        arrays[f'{key}.sizes'] = np.asarray([len(p) for p in payloads], dtype=np.int64)
        for column in log.COLUMNS:
            arrays[f'{key}.{column}'] = np.asarray(getattr(log, column)[key], dtype=np.int64)
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'wb') as out:
        np.savez(out, **arrays)
    os.replace(tmp, path)
    return path


def read_streams(path: str | Path) -> StreamLog:
    """Return the streams as :func:`write_streams` took them (raise StreamsError)."""
    log = StreamLog()
    try:
        with np.load(path) as npz:
            for key in TOPICS:
                raw = npz[f'{key}.bytes'].tobytes()
                ends = np.cumsum(npz[f'{key}.sizes']).tolist()
                log.data[key] = [raw[a:b] for a, b in zip([0] + ends[:-1], ends)]
                for column in log.COLUMNS:
                    values = getattr(log, column)[key] = npz[f'{key}.{column}'].tolist()
                    if len(values) != len(log.data[key]):
                        raise StreamsError(f'{path}: stream {key} has columns of unequal '
                                           'length')
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise StreamsError(f'{path}: {exc}') from None
    return log


class StreamTap:
    """The five streams, polled in this process; progress and dump for the launcher."""

    def __init__(self, output: str | Path) -> None:
        self.output = Path(output)
        self.log = StreamLog()
        # subscriptions on a node no executor spins: taken by the timer, with their info
        self.node = rclpy.create_node(TAP_NAME)
        self.control = rclpy.create_node(f'{TAP_NAME}_control')
        qos = observer_qos('lockstep')
        self.subs = {key: self.node.create_subscription(cls, topic, _unused, qos, raw=True)
                     for key, (topic, cls) in TOPICS.items()}
        self.progress = self.control.create_publisher(Int64MultiArray, PROGRESS_TOPIC,
                                                      QoSProfile(depth=1))
        self.control.create_service(Trigger, DUMP_SERVICE, self._on_dump)
        self.timer = self.control.create_timer(POLL_S, self.poll,
                                               clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._published: list[int] | None = None

    def poll(self) -> int:
        """Take every waiting message; publish the counts if they changed; return how many."""
        taken, add = 0, self.log.add
        for key, sub in self.subs.items():
            with sub.handle:
                while (got := sub.handle.take_message(sub.msg_type, True)) is not None:
                    add(key, got[0], got[1])
                    taken += 1
        counts = list(self.log.counts().values())
        if counts != self._published:
            self._published = counts
            self.progress.publish(Int64MultiArray(data=counts))
        return taken

    def _on_dump(self, request, response):
        self.poll()
        try:
            response.message = str(write_streams(self.output, self.log))
            response.success = True
        except OSError as exc:
            response.success, response.message = False, f'cannot write {self.output}: {exc}'
        return response

    def close(self) -> None:
        """Destroy both nodes (idempotent)."""
        for node in (self.control, self.node):
            try:
                node.destroy_node()
            except Exception:  # noqa: B902 - shutting down anyway
                pass


def _unused(_msg) -> None:   # the subscriptions are polled, never spun
    pass
