"""
QoS profiles of the interface contract (docs/CONTRACTS.md, "QoS").

Publishers are RELIABLE, KEEP_LAST with a deep history, so a slow reader (the estimator,
the recorder, the launcher's monitor) loses nothing.  Every node reads every message
(KEEP_LAST 1000): the estimator integrates each state, a lockstep node needs each step's
input.  The exceptions are the readers that act on their newest input in realtime, the
controller's inputs and the plant's effort_commands (:func:`latest_qos`, KEEP_LAST 1, as
the design asks): a queue behind them would hand a controller that has fallen behind old
states to command from (a delay that can destabilise the loop), and a plant a dead
controller's commands, each "fresh" on arrival to its watchdog.  In lockstep every
profile but the recorder's is TRANSIENT_LOCAL: a reader matched a little late still gets the
message of the step the pipeline is waiting for (nothing older is ever waiting, so nothing
stale is replayed).  The launcher's monitor reads BEST_EFFORT in realtime
(:func:`observer_qos`): an observer must not load the loop it observes.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['publisher_qos', 'stream_qos', 'latest_qos', 'observer_qos', 'recorder_qos',
           'clock_qos',
           'PUBLISHER_DEPTH', 'STREAM_DEPTH', 'LATEST_DEPTH', 'RECORDER_DEPTH']

#: Writer history: deep enough that a slow sink (monitor, recorder) loses nothing.
PUBLISHER_DEPTH = 1000
#: Reader history of every node and sink (every message is processed).
STREAM_DEPTH = 1000
#: Reader history of the realtime controller's inputs and plant's commands: latest wins.
LATEST_DEPTH = 1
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


def latest_qos(mode: str = 'realtime') -> QoSProfile:
    """
    Return the QoS of a reader that acts on its newest input: the controller, the plant.

    Realtime: RELIABLE, KEEP_LAST 1 (latest wins).  A controller that has fallen behind
    commands from the newest state, not from a queue of old ones; a plant that has fallen
    behind takes at most one command the controller sent before it died, so its watchdog
    (``command_timeout``) zeroes the effort one timeout after that, not after a queue of up
    to STREAM_DEPTH periods.  Lockstep: every message is a step (:func:`stream_qos`).
    """
    return stream_qos(mode) if mode == 'lockstep' else _reliable(LATEST_DEPTH, mode)


def observer_qos(mode: str = 'realtime') -> QoSProfile:
    """
    Return the QoS of the launcher's monitor: realtime BEST_EFFORT (deep), lockstep as a node.

    A reliable reader in another process costs every writer the reliable protocol's
    bookkeeping beside the shared-memory send; measured on the composed fig3a graph
    (bench/README.md, session 8) that was 0.15 core of about 1, and the loop kept its rate
    (994-996 Hz against 956-978) once the monitor read best effort.  A message the monitor
    misses costs only a trace row; it is counted (``lost_messages`` in the trace's meta,
    from the sequence numbers).  Lockstep rows pair by sequence number and need every
    message: there it reads as every node does (:func:`stream_qos`).
    """
    if mode == 'lockstep':
        return stream_qos(mode)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=_durability(mode))


def recorder_qos() -> QoSProfile:
    """Return the recorder's QoS: RELIABLE, deep, volatile (compatible with any writer)."""
    return _reliable(RECORDER_DEPTH, 'realtime')


def clock_qos(mode: str = 'lockstep') -> QoSProfile:
    """Return the QoS of /clock (written by the lockstep plant, read by every node)."""
    return stream_qos(mode) if mode == 'lockstep' else publisher_qos(mode)
