"""
QoS profiles of the interface contract (docs/CONTRACTS.md, "QoS").

Publishers are RELIABLE, KEEP_LAST with a deep history, so a slow reader (the estimator,
the recorder, the launcher's monitor) loses nothing.  Every node reads every message
(KEEP_LAST 1000): the estimator integrates each state, a lockstep node needs each step's
input, and the controller, which acts on its newest good input, still checks (and counts)
each message, so a burst of bad ones cannot push a good one out unseen.  The one exception
is the realtime plant's effort_commands (:func:`command_qos`): an actuator applies the newest
command only, and a queue behind it would hold a dead controller's commands, each "fresh" on
arrival to the plant's watchdog.  In lockstep every
profile but the recorder's is TRANSIENT_LOCAL: a reader matched a little late still gets the
message of the step the pipeline is waiting for (nothing older is ever waiting, so nothing
stale is replayed).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['publisher_qos', 'stream_qos', 'command_qos', 'recorder_qos', 'clock_qos',
           'PUBLISHER_DEPTH', 'STREAM_DEPTH', 'COMMAND_DEPTH', 'RECORDER_DEPTH']

#: Writer history: deep enough that a slow sink (monitor, recorder) loses nothing.
PUBLISHER_DEPTH = 1000
#: Reader history of every node and sink (every message is processed).
STREAM_DEPTH = 1000
#: Reader history of the realtime plant's effort_commands: latest wins, as an actuator.
COMMAND_DEPTH = 1
#: Reader history of the recorder.
RECORDER_DEPTH = 10000


def _durability(mode: str) -> DurabilityPolicy:
    return DurabilityPolicy.TRANSIENT_LOCAL if mode == 'lockstep' else DurabilityPolicy.VOLATILE


def _reliable(depth: int, mode: str) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=_durability(mode))


def publisher_qos(mode: str = 'realtime') -> QoSProfile:
    """Return the publishers' QoS: RELIABLE, KEEP_LAST (deep)."""
    return _reliable(PUBLISHER_DEPTH, mode)


def stream_qos(mode: str = 'realtime') -> QoSProfile:
    """Return the QoS of the nodes' subscriptions: every message is seen (RELIABLE, deep)."""
    return _reliable(STREAM_DEPTH, mode)


def command_qos(mode: str = 'realtime') -> QoSProfile:
    """
    Return the QoS of the plant's effort_commands subscription.

    Realtime: RELIABLE, KEEP_LAST 1 (latest wins).  A plant that has fallen behind its input
    takes at most one command the controller sent before it died, so its watchdog
    (``command_timeout``) zeroes the effort one timeout after that, not after a queue of up
    to STREAM_DEPTH periods.  Lockstep: every command is a step (:func:`stream_qos`).
    """
    return stream_qos(mode) if mode == 'lockstep' else _reliable(COMMAND_DEPTH, mode)


def recorder_qos() -> QoSProfile:
    """Return the recorder's QoS: RELIABLE, deep, volatile (compatible with any writer)."""
    return _reliable(RECORDER_DEPTH, 'realtime')


def clock_qos(mode: str = 'lockstep') -> QoSProfile:
    """Return the QoS of /clock (written by the lockstep plant, read by every node)."""
    return stream_qos(mode) if mode == 'lockstep' else publisher_qos(mode)
