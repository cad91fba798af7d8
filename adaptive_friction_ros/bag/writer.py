"""
Writing rosbag2 directories (mcap storage) from serialized messages: :class:`BagWriter`.

:class:`BagWriter` wraps :class:`rosbags.rosbag2.Writer` (metadata version 9, mcap storage,
the Jazzy type store for message definitions and RIHS01 type hashes).  It is handed the CDR
bytes a ``raw=True`` subscription received, with the log time in integer nanoseconds, and
never re-serialises.  Each mcap channel also carries ``topic_type_hash`` (as rosbag2 Jazzy
writes it).  Chunks are closed and flushed as the run goes (by size and by wall time), and
the custom metadata is also written as mcap Metadata records between chunks (at the start
and whenever it grows), so a writer that dies (SIGKILL) leaves a file whose complete chunks
and metadata the reader can salvage.
"""

from __future__ import annotations

import os
from pathlib import Path
import struct
import time
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.bag.errors import BagError
from adaptive_friction_ros.bag.types import make_qos, METADATA_NAME, normalize_type, typestore

__all__ = ['BagWriter']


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
