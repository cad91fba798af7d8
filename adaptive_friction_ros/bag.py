"""
rosbag2 (mcap) writing and reading for the recorder and ``analyze`` (pure Python, no rclpy).

:class:`BagWriter` wraps :class:`rosbags.rosbag2.Writer` (metadata version 9, mcap storage,
the Jazzy type store for message definitions and RIHS01 type hashes).  It is handed the CDR
bytes a ``raw=True`` subscription received, with the log time in integer nanoseconds, and
never re-serialises.  Each mcap channel also carries ``topic_type_hash`` (as rosbag2 Jazzy
writes it).  Chunks are closed and flushed as the run goes (by size and by wall time), and
the custom metadata is also written as mcap Metadata records between chunks (at the start
and whenever it grows), so a writer that dies (SIGKILL) leaves a file whose complete chunks
and metadata :func:`read_trace` can salvage.

:func:`read_trace` rebuilds a :class:`core.trace.Trace` from a bag: joints are matched by name
from ``/joint_states`` and ``/reference``; ``/friction_estimate``, ``/effort_commands`` and
``/plant/friction_truth`` are arrays in the bag's joint order.  Row k holds state k (stamp
t_k), reference k, estimate k, true kc k and the command u_k computed at step k, exactly like
the offline simulator's trace.  In lockstep runs (``/clock`` recorded) the array topics carry
exactly one message per step and are aligned by step index (the reference by its stamp);
in realtime runs each row takes the last message logged before the next state.  Only
complete steps are kept (what was dropped is listed in ``info['warnings']``).  Bad input
raises :class:`BagError` with a one-line message.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import struct
import time
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence
import warnings

import numpy as np

__all__ = [
    'BagError', 'BagWriter', 'BagWarning', 'DEFAULT_TOPICS', 'METADATA_NAME', 'RawMessage',
    'make_qos', 'qos_from_rclpy', 'read_raw', 'read_trace', 'typestore',
]

#: The topics and types of the DESIGN.md table, recorded by default.
DEFAULT_TOPICS: dict[str, str] = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/reference': 'trajectory_msgs/msg/JointTrajectory',
    '/friction_estimate': 'std_msgs/msg/Float64MultiArray',
    '/effort_commands': 'std_msgs/msg/Float64MultiArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/plant/friction_truth': 'std_msgs/msg/Float64MultiArray',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}

#: Name of the mcap Metadata record holding this package's custom data (also in
#: metadata.yaml ``custom_data``).
METADATA_NAME = 'adaptive_friction_ros'

_STATE, _REF, _EST, _CMD, _TRUTH, _CLOCK = (
    '/joint_states', '/reference', '/friction_estimate', '/effort_commands',
    '/plant/friction_truth', '/clock')


class BagError(Exception):
    """A bag cannot be written or read; the message is one line."""


class BagWarning(UserWarning):
    """A bag was read only partly (truncated file, missing topics)."""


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


# -------------------------------------------------------------------------------- writer
class BagWriter:
    """
    Write serialized (CDR) messages into a new rosbag2 directory with mcap storage.

    ``path`` must not exist or be an empty directory.  ``custom_data`` (str -> str) goes into
    metadata.yaml ``custom_data`` and an early mcap Metadata record.  A chunk is closed and
    flushed to disk when it holds ``chunk_bytes`` or ``flush_interval_s`` seconds (wall
    clock) passed since the last flush.  Use as a context manager or call open()/close().
    """

    def __init__(self, path: str | os.PathLike, *, custom_data: Mapping[str, str] | None = None,
                 chunk_bytes: int = 256 * 1024, flush_interval_s: float = 1.0) -> None:
        self.path = Path(path)
        # never empty: rosbag2 (yaml-cpp) refuses ``custom_data: null`` in metadata.yaml
        self.custom_data = {'writer': METADATA_NAME}
        self.custom_data.update({str(k): str(v) for k, v in (custom_data or {}).items()})
        self.chunk_bytes = int(chunk_bytes)
        self.flush_interval_s = float(flush_interval_s)
        self._writer = None
        self._conns: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._last_flush = 0.0
        self._bytes = 0
        self.closed = False

    # -- lifecycle
    def open(self) -> 'BagWriter':  # noqa: A003 -- the file-like name users expect
        """Create the bag directory and the mcap file; raise BagError if path is in use."""
        from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
        if self.path.exists():
            if not self.path.is_dir():
                raise BagError(f'{self.path}: exists and is not a directory')
            if any(self.path.iterdir()):
                raise BagError(f'{self.path}: output directory exists and is not empty')
            self.path.rmdir()
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            for key, value in self.custom_data.items():
                self._writer.set_custom_data(key, value)
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f'{self.path}: cannot create bag: {exc}') from None
        self._patch_channel_metadata()
        self._write_metadata_record(self.custom_data)
        self._last_flush = time.monotonic()
        return self

    def __enter__(self) -> 'BagWriter':
        """Open the bag."""
        return self.open()

    def __exit__(self, *exc: object) -> None:
        """Close the bag (also on an exception: what was written is kept)."""
        self.close()

    def update_custom_data(self, data: Mapping[str, str]) -> None:
        """Add custom metadata while recording (also written as an mcap Metadata record)."""
        if self._writer is None or self.closed:
            raise BagError('bag is not open')
        data = {str(k): str(v) for k, v in data.items()}
        self.custom_data.update(data)
        for key, value in data.items():
            self._writer.set_custom_data(key, value)
        self.flush()                 # a record between chunks, never inside the open one
        self._write_metadata_record(data)

    def close(self) -> None:
        """Write the summary, footer and metadata.yaml; idempotent."""
        if self._writer is None or self.closed:
            return
        self.closed = True
        self._writer.close()

    # -- topics and messages
    def add_topic(self, topic: str, msgtype: str, *, qos: Sequence[Any] = ()) -> None:
        """Register ``topic`` of ``msgtype`` (e.g. sensor_msgs/msg/JointState) with offered QoS."""
        if self._writer is None or self.closed:
            raise BagError('bag is not open')
        if topic in self._conns:
            return
        msgtype = normalize_type(msgtype)
        ts = typestore()
        if msgtype not in ts.fielddefs:
            raise BagError(f'{topic}: message type {msgtype} unknown to the Jazzy type store')
        self._conns[topic] = self._writer.add_connection(
            topic, msgtype, typestore=ts, offered_qos_profiles=list(qos) or [make_qos()])
        self._counts[topic] = 0

    def has_topic(self, topic: str) -> bool:
        """Return True when ``topic`` was added."""
        return topic in self._conns

    def write(self, topic: str, data: bytes | memoryview, log_time_ns: int) -> None:
        """Append one serialized message of an added topic, logged at ``log_time_ns``."""
        conn = self._conns.get(topic)
        if conn is None:
            raise BagError(f'{topic}: topic not added to the bag')
        self._writer.write(conn, int(log_time_ns), bytes(data))
        self._counts[topic] += 1
        self._bytes += len(data)
        self._maybe_flush()

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return dict(self._counts)

    @property
    def payload_bytes(self) -> int:
        """Total serialized payload written, bytes."""
        return self._bytes

    def flush(self) -> None:
        """Close the pending chunk (if it holds messages) and flush the file to the OS."""
        storage = getattr(self._writer, 'storage', None)
        chunk = getattr(storage, 'chunk', None)
        if chunk is not None and chunk.msgs:
            storage.close_chunk()
        bio = getattr(storage, 'bio', None)
        if bio is not None:
            bio.flush()
        self._last_flush = time.monotonic()

    # -- internals (rosbags' McapWriter keeps one pending chunk in memory; see flush())
    def _maybe_flush(self) -> None:
        storage = self._writer.storage
        chunk = getattr(storage, 'chunk', None)
        if chunk is None:
            return
        if (chunk.bio.tell() >= self.chunk_bytes
                or time.monotonic() - self._last_flush >= self.flush_interval_s):
            self.flush()

    def _patch_channel_metadata(self) -> None:
        """
        Also store ``topic_type_hash`` in each mcap channel, as rosbag2 Jazzy does.

        rosbag2's mcap plugin takes the topics' type hashes from the channels when it plays
        or inspects an .mcap file; rosbags (0.11) writes only ``offered_qos_profiles``.
        """
        storage = getattr(self._writer, 'storage', None)
        if storage is None or not hasattr(storage, 'channels'):
            return
        try:
            from rosbags.rosbag2.storage_mcap import Channel, write_channel, write_string
        except ImportError:       # a rosbags without these helpers: keep its channels
            return
        from io import BytesIO
        ts = typestore()

        def add_connection(connection: Any, offered_qos_profiles: str) -> None:
            meta = BytesIO()
            for key, value in (('offered_qos_profiles', offered_qos_profiles),
                               ('topic_type_hash', ts.hash_rihs01(connection.msgtype))):
                write_string(meta, key)
                write_string(meta, value)
            storage.channels.append(Channel(connection.id, connection.msgtype,
                                            connection.topic,
                                            connection.ext.serialization_format,
                                            meta.getvalue()))
            storage.channel_stats[connection.id] = 0
            write_channel(storage.chunk.bio, storage.channels[-1], storage.schemas)

        storage.add_connection = add_connection

    def _write_metadata_record(self, data: Mapping[str, str]) -> None:
        """Write ``data`` as an mcap Metadata record (between chunks) and flush it."""
        bio = getattr(self._writer.storage, 'bio', None)
        if bio is None or not data:
            return
        body = bytearray()

        def string(s: str, out: bytearray) -> None:
            raw = s.encode()
            out.extend(struct.pack('<I', len(raw)))
            out.extend(raw)

        string(METADATA_NAME, body)
        pairs = bytearray()
        for key, value in sorted(data.items()):
            string(key, pairs)
            string(value, pairs)
        body.extend(struct.pack('<I', len(pairs)))
        body.extend(pairs)
        bio.write(struct.pack('<BQ', 0x0C, len(body)))
        bio.write(bytes(body))
        bio.flush()


def normalize_type(msgtype: str) -> str:
    """Return the ROS 2 type name with ``/msg/`` (sensor_msgs/JointState -> .../msg/...)."""
    parts = msgtype.strip().split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    return msgtype.strip()


# -------------------------------------------------------------------------------- reader
@dataclass
class RawMessage:
    """One message as stored: topic, type, log time (ns) and CDR bytes."""

    topic: str
    msgtype: str
    log_time: int
    data: bytes


@dataclass
class _Raw:
    messages: list[RawMessage] = field(default_factory=list)
    types: dict[str, str] = field(default_factory=dict)
    custom_data: dict[str, str] = field(default_factory=dict)
    truncated: bool = False
    notes: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)


_MCAP_MAGIC = b'\x89MCAP0\r\n'


def _mcap_files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    return sorted(path.glob('*.mcap'))


def _check_magic(files: Sequence[Path]) -> None:
    for f in files:
        try:
            with open(f, 'rb') as fh:
                head = fh.read(len(_MCAP_MAGIC))
        except OSError as exc:
            raise BagError(f'{f}: cannot read: {exc.strerror or exc}') from None
        if head != _MCAP_MAGIC:
            what = 'empty file' if not head else 'no mcap magic at the start'
            raise BagError(f'{f}: not an mcap file ({what})')


def read_raw(bag: str | os.PathLike, *, progress: Callable[[float], None] | None = None,
             topics: Iterable[str] | None = None) -> _Raw:
    """Read every message of a bag (rosbags; a damaged mcap is salvaged chunk by chunk)."""
    path = Path(bag)
    if not path.exists():
        raise BagError(f'{path}: no such file or directory')
    wanted = set(topics) if topics is not None else None
    meta = path / 'metadata.yaml' if path.is_dir() else None
    mcaps = _mcap_files(path)
    if path.is_file() and path.suffix != '.mcap':
        raise BagError(f'{path}: not a rosbag2 bag (expected a bag directory or an .mcap file)')
    if path.is_dir() and not (meta and meta.exists()) and not mcaps:
        raise BagError(f'{path}: not a rosbag2 bag (no metadata.yaml and no .mcap file)')
    _check_magic(mcaps)
    if meta is not None and meta.exists():
        try:
            return _read_rosbags(path, progress, wanted)
        except BagError:
            raise
        except Exception as exc:  # noqa: B902 -- any reader failure: try to salvage
            reason = _one_line(exc)
            if not mcaps:
                raise BagError(f'{path}: cannot read bag: {reason}') from None
            raw = _read_stream(mcaps, progress, wanted)
            raw.notes.insert(0, f'rosbags could not open the bag ({reason}); '
                                'salvaged the complete chunks')
            return raw
    raw = _read_stream(mcaps, progress, wanted)
    if path.is_dir():
        raw.notes.insert(0, 'metadata.yaml missing (the writer did not close the bag)')
    return raw


def _one_line(exc: BaseException) -> str:
    text = ' '.join(str(exc).split()) or type(exc).__name__
    return text[:200]


def _read_rosbags(path: Path, progress, wanted) -> _Raw:
    from rosbags.rosbag2 import Reader
    raw = _Raw()
    with Reader(path) as reader:
        raw.custom_data = _custom_from_yaml(path / 'metadata.yaml')
        raw.files = [str(f) for f in _mcap_files(path)]
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for c in reader.connections:
            raw.types[c.topic] = c.msgtype
        total = max(1, sum(c.msgcount for c in conns))
        step = max(1, total // 100)
        for i, (conn, ts, data) in enumerate(reader.messages(connections=conns)):
            raw.messages.append(RawMessage(conn.topic, conn.msgtype, ts, bytes(data)))
            if progress is not None and i % step == 0:
                progress(min(1.0, i / total) * 0.5)
    if not raw.custom_data:
        raw.custom_data = _early_metadata(_mcap_files(path))
    return raw


def _early_metadata(files: Sequence[Path]) -> dict[str, str]:
    """Merge this package's Metadata records of the first mcap file (best effort)."""
    from mcap.records import Metadata
    from mcap.stream_reader import StreamReader
    out: dict[str, str] = {}
    for f in files[:1]:
        try:
            with open(f, 'rb') as fh:
                for rec in StreamReader(fh, emit_chunks=True).records:
                    if isinstance(rec, Metadata) and rec.name == METADATA_NAME:
                        out.update(rec.metadata)
        except Exception:  # noqa: B902 -- best effort
            pass
    return out


def _read_stream(files: Sequence[Path], progress, wanted) -> _Raw:
    """Non-seeking mcap read that keeps every complete chunk before a damaged tail."""
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    raw = _Raw()
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    for f in files:
        raw.files.append(str(f))
        size = max(1, f.stat().st_size)
        footer = False
        with open(f, 'rb') as fh:
            reader = StreamReader(fh, record_size_limit=size)
            try:
                for rec in reader.records:
                    if isinstance(rec, Message):
                        topic, mtype = channels.get(rec.channel_id, (None, None))
                        if topic is None:
                            continue
                        if wanted is None or topic in wanted:
                            raw.messages.append(RawMessage(topic, mtype, rec.log_time,
                                                           bytes(rec.data)))
                    elif isinstance(rec, Schema):
                        schemas[rec.id] = rec.name
                    elif isinstance(rec, Channel):
                        mtype = schemas.get(rec.schema_id, '')
                        channels[rec.id] = (rec.topic, mtype)
                        raw.types[rec.topic] = mtype
                    elif isinstance(rec, Metadata):
                        if rec.name == METADATA_NAME:
                            raw.custom_data.update(rec.metadata)
                        elif rec.name == 'rosbag2':
                            raw.custom_data.update(_custom_from_rosbag2(rec.metadata))
                    elif isinstance(rec, Footer):
                        footer = True
                    if progress is not None:
                        progress(min(1.0, fh.tell() / size) * 0.5)
            except Exception as exc:  # noqa: B902 -- the damaged tail ends the salvage
                raw.truncated = True
                stream = getattr(reader, '_stream', None)
                good = getattr(stream, 'count', fh.tell())
                raw.notes.append(f'{f.name}: damaged or cut after byte {good} of {size} '
                                 f'({_one_line(exc)})')
        if not footer and not raw.truncated:
            raw.truncated = True
            raw.notes.append(f'{f.name}: no mcap footer (file ends early)')
    raw.messages.sort(key=lambda m: m.log_time)
    return raw


def _custom_from_yaml(path: Path) -> dict[str, str]:
    import yaml
    try:
        info = yaml.safe_load(path.read_text()) or {}
        info = info.get('rosbag2_bagfile_information') or {}
        return {str(k): str(v) for k, v in (info.get('custom_data') or {}).items()}
    except Exception:  # noqa: B902 -- rosbags already validated the file
        return {}


def _custom_from_rosbag2(meta: Mapping[str, str]) -> dict[str, str]:
    try:
        import yaml
        info = yaml.safe_load(meta.get('serialized_metadata', '')) or {}
        return dict(info.get('custom_data') or {})
    except Exception:  # noqa: B902
        return {}


# ------------------------------------------------------------------------- trace rebuild
def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _json(custom: Mapping[str, str], key: str) -> Any:
    text = custom.get(key)
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


def _f64_array_data(data: bytes) -> np.ndarray | None:
    """
    Return the ``data`` of a little-endian CDR std_msgs/Float64MultiArray, or None.

    A fast path for the per-step array topics (about 10x quicker than a generic decode);
    anything unexpected returns None and the caller falls back to the rosbags decoder.
    """
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        return None
    try:
        pos = 8
        (ndim,) = struct.unpack_from('<I', data, 4)
        for _ in range(ndim):
            (length,) = struct.unpack_from('<I', data, pos)
            pos = 4 + ((pos + 4 + length - 4 + 3) & ~3) + 8    # label, size, stride
        (count,) = struct.unpack_from('<I', data, pos + 4)     # after data_offset
        pos += 8
        if count:
            pos = 4 + ((pos - 4 + 7) & ~7)
        end = pos + 8 * count
        if end > len(data) or len(data) - end > 7:
            return None
        return np.frombuffer(data, '<f8', count, pos)
    except struct.error:
        return None


def _fill_by_name(k: int, joints: Sequence[str], names: Sequence[str],
                  columns: Sequence[tuple[np.ndarray, Sequence[float]]]) -> None:
    """Copy row ``k`` of each (out, values) pair, matching ``joints`` to ``names``."""
    index = {name: i for i, name in enumerate(names)}
    for j, name in enumerate(joints):
        i = index.get(name)
        if i is None:
            continue
        for out, values in columns:
            if i < len(values):
                out[k, j] = values[i]


def read_trace(bag: str | os.PathLike, *, progress: Callable[[float], None] | None = None):
    """
    Rebuild the closed-loop Trace of a recorded run; return ``(trace, info)``.

    ``progress(fraction)`` is called with 0..1 while reading.  ``info`` holds ``path``,
    ``mode`` ("lockstep" | "realtime"), ``truncated``, ``messages`` (count per topic),
    ``rows``, ``custom_data``, ``warnings`` (what was missing, salvaged or dropped).  A damaged
    bag gives a :class:`BagWarning` with what was salvaged; unusable input raises BagError.
    """
    from adaptive_friction_ros.core.timebase import seconds
    from adaptive_friction_ros.core.trace import Trace

    raw = read_raw(bag, progress=progress)
    ts = typestore()
    info: dict[str, Any] = {
        'path': str(bag), 'truncated': raw.truncated, 'warnings': list(raw.notes),
        'custom_data': dict(raw.custom_data), 'files': raw.files,
    }
    by_topic: dict[str, list[RawMessage]] = {}
    for m in raw.messages:
        by_topic.setdefault(m.topic, []).append(m)
    info['messages'] = {k: len(v) for k, v in sorted(by_topic.items())}
    if not raw.messages:
        raise BagError(f'{bag}: bag holds no messages'
                       + (' (truncated before the first complete chunk)'
                          if raw.truncated else ''))
    states = by_topic.get(_STATE, [])
    if not states:
        raise BagError(f'{bag}: no /joint_states messages (topics: '
                       + ', '.join(sorted(by_topic)) + ')')

    custom = raw.custom_data
    mode = custom.get('mode') or ('lockstep' if by_topic.get(_CLOCK) else 'realtime')
    info['mode'] = mode
    total = max(1, len(raw.messages))
    done = [0]

    step = max(1, total // 50)

    def tick() -> None:
        done[0] += 1
        if progress is not None and done[0] % step == 0:
            progress(0.5 + 0.5 * min(1.0, done[0] / total))

    def decode(msgs: list[RawMessage]) -> list[Any]:
        out = []
        for m in msgs:
            try:
                out.append(ts.deserialize_cdr(m.data, normalize_type(m.msgtype)))
            except Exception as exc:  # noqa: B902 -- any decoder failure is bad data
                raise BagError(f'{bag}: {m.topic}: cannot decode a {m.msgtype} message '
                               f'logged at {m.log_time} ns ({_one_line(exc)})') from None
            tick()
        return out

    def decode_arrays(msgs: list[RawMessage]) -> list[Any]:
        out = []
        for m in msgs:
            values = _f64_array_data(m.data)
            if values is None:
                values = decode([m])[0].data
                done[0] -= 1
            out.append(values)
            tick()
        return out

    for topic, expected in DEFAULT_TOPICS.items():
        found = raw.types.get(topic)
        if found and by_topic.get(topic) and normalize_type(found) != expected:
            if topic == _STATE:
                raise BagError(f'{bag}: {topic} has type {found}, expected {expected}')
            info['warnings'].append(f'{topic}: type {found}, expected {expected}; ignored')
            by_topic.pop(topic)

    js = decode(states)
    joints = _json(custom, 'joints')
    if not isinstance(joints, list) or not joints:
        joints = list(js[0].name)
    joints = [str(j) for j in joints]
    n = len(joints)
    if n == 0:
        raise BagError(f'{bag}: /joint_states carries no joint names')
    # order states by stamp (the log order can differ from the step order in realtime)
    stamps = np.array([_stamp_ns(m.header) for m in js], dtype=np.int64)
    order = np.argsort(stamps, kind='stable')
    js = [js[i] for i in order]
    states = [states[i] for i in order]
    stamps = stamps[order]
    K = len(js)
    x = np.full((K, n), np.nan)
    v = np.full((K, n), np.nan)
    for k, m in enumerate(js):
        _fill_by_name(k, joints, m.name, ((x, m.position), (v, m.velocity)))
    missing_joints = [name for j, name in enumerate(joints) if np.all(np.isnan(x[:, j]))]
    if missing_joints:
        raise BagError(f'{bag}: joints {", ".join(missing_joints)} not in /joint_states')
    state_log = np.array([m.log_time for m in states], dtype=np.int64)

    def align_index(msgs: list[RawMessage]) -> np.ndarray:
        idx = np.full(K, -1, dtype=np.int64)
        m = min(K, len(msgs))
        idx[:m] = np.arange(m)
        return idx

    def align_log(msgs: list[RawMessage]) -> np.ndarray:
        logs = np.array([m.log_time for m in msgs], dtype=np.int64)
        nxt = np.empty(K, dtype=np.int64)
        nxt[:-1] = state_log[1:]
        nxt[-1] = np.iinfo(np.int64).max
        return np.searchsorted(logs, nxt, side='left') - 1

    def arrays(topic: str) -> tuple[np.ndarray, np.ndarray]:
        msgs = by_topic.get(topic, [])
        out = np.full((K, n), np.nan)
        if not msgs:
            info['warnings'].append(f'{topic}: not in the bag (NaN)')
            return out, np.zeros(K, dtype=bool)
        vals = decode_arrays(msgs)
        idx = align_index(msgs) if mode == 'lockstep' else align_log(msgs)
        bad = 0
        for k in range(K):
            i = idx[k]
            if i < 0:
                continue
            data = vals[i]
            if len(data) != n:
                bad += 1
                continue
            out[k] = data
        if bad:
            info['warnings'].append(f'{topic}: {bad} messages with a wrong length (NaN)')
        return out, idx >= 0

    khat, has_est = arrays(_EST)
    u, has_cmd = arrays(_CMD)
    kc, _ = arrays(_TRUTH)

    xd = np.full((K, n), np.nan)
    vd = np.full((K, n), np.nan)
    ad = np.full((K, n), np.nan)
    ref_msgs = by_topic.get(_REF, [])
    has_ref = np.zeros(K, dtype=bool)
    if ref_msgs:
        refs = decode(ref_msgs)
        if mode == 'lockstep':
            by_stamp = {_stamp_ns(r.header): i for i, r in enumerate(refs)}
            ridx = np.array([by_stamp.get(int(s), -1) for s in stamps], dtype=np.int64)
        else:
            ridx = align_log(ref_msgs)
        for k in range(K):
            i = ridx[k]
            if i < 0 or not refs[i].points:
                continue
            r = refs[i]
            pt = r.points[0]
            has_ref[k] = True
            _fill_by_name(k, joints, r.joint_names, ((xd, pt.positions), (vd, pt.velocities),
                                                     (ad, pt.accelerations)))
    else:
        info['warnings'].append('/reference: not in the bag (NaN)')

    # keep complete steps only (state, reference, estimate and command): lockstep keeps
    # the steps before the first incomplete one (a cut bag, a run stopped mid-step),
    # realtime the span from the first to the last complete step
    keep, first = K, 0
    inputs = [(has, topic) for has, topic in ((has_est, _EST), (has_cmd, _CMD),
                                              (has_ref, _REF)) if by_topic.get(topic)]
    if inputs:
        complete = np.ones(K, dtype=bool)
        for has, _ in inputs:
            complete &= has
        if not complete.any():
            raise BagError(f'{bag}: no step has all of its inputs ('
                           + ', '.join(topic for _, topic in inputs) + ')')
        if mode == 'lockstep':
            keep = int(np.argmin(complete)) if not complete.all() else K
        else:
            rows = np.nonzero(complete)[0]
            first, keep = int(rows[0]), int(rows[-1]) + 1
    if keep < K:
        info['warnings'].append(f'dropped the last {K - keep} states (incomplete step)')
    if first:
        info['warnings'].append(f'dropped the first {first} states (before the first '
                                'complete step)')
    sl = slice(first, keep)
    gaps = {topic: int(np.count_nonzero(~has[sl])) for has, topic in inputs}
    for topic, count in gaps.items():
        if count:
            info['warnings'].append(f'{topic}: {count} kept steps without a message (NaN)')
    t0 = int(stamps[first])
    t = np.array([seconds(int(s) - t0) for s in stamps[sl]], dtype=float)
    diffs = np.diff(stamps[sl])
    dt_ns = int(custom.get('dt_ns') or (int(np.median(diffs)) if diffs.size else 0))
    meta: dict[str, Any] = {
        'source': 'bag', 'mode': mode, 't0_ns': t0, 'bag': str(bag),
    }
    for key in ('reference', 'plant', 'estimator', 'controller', 'timing'):
        val = _json(custom, key)
        if val is not None:
            meta[key] = val
    for key in ('estimator_label', 'controller_label'):
        if custom.get(key):
            meta[key.split('_')[0]] = custom[key]
    if custom.get('duration'):
        meta['duration'] = float(custom['duration'])
    scenario = custom.get('scenario') or Path(bag).name
    trace = Trace(scenario=scenario, joints=joints, dt=seconds(dt_ns), t=t,
                  x=x[sl], v=v[sl], xd=xd[sl], vd=vd[sl], ad=ad[sl], khat=khat[sl],
                  kc=kc[sl], u=u[sl], meta=meta)
    info['rows'] = keep - first
    info['dt_ns'] = dt_ns
    if raw.truncated:
        msg = (f'{bag}: bag truncated; salvaged {keep} steps '
               f'({sum(info["messages"].values())} messages): ' + '; '.join(raw.notes))
        warnings.warn(msg, BagWarning, stacklevel=2)
    if progress is not None:
        progress(1.0)
    return trace, info


def iter_decoded(bag: str | os.PathLike, topic: str) -> Iterator[tuple[int, Any]]:
    """Yield ``(log_time_ns, message)`` of one topic, decoded with the Jazzy type store."""
    raw = read_raw(bag, topics=[topic])
    ts = typestore()
    for m in raw.messages:
        yield m.log_time, ts.deserialize_cdr(m.data, normalize_type(m.msgtype))
