"""
Reading the messages of a rosbag2 bag (mcap): :func:`read_raw`, salvaging damaged files.

A bag closed cleanly is read with rosbags; a bag whose writer died (no metadata.yaml, a cut
file) is read record by record with the mcap stream reader, keeping every complete chunk
and this package's metadata records; what was salvaged is said in ``notes``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

from adaptive_friction_ros.bag.errors import BagError, one_line
from adaptive_friction_ros.bag.types import METADATA_NAME, normalize_type, typestore

__all__ = ['RawMessage', 'RawBag', 'read_raw', 'iter_decoded']


@dataclass
class RawMessage:
    """One message as stored: topic, type, log time (ns) and CDR bytes."""

    topic: str
    msgtype: str
    log_time: int
    data: bytes


@dataclass
class RawBag:
    """Everything read from a bag: messages by log time, types, custom data, salvage notes."""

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
             topics: Iterable[str] | None = None) -> RawBag:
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
            reason = one_line(exc)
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


def _read_rosbags(path: Path, progress, wanted) -> RawBag:
    from rosbags.rosbag2 import Reader
    raw = RawBag()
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


def _read_stream(files: Sequence[Path], progress, wanted) -> RawBag:
    """Non-seeking mcap read that keeps every complete chunk before a damaged tail."""
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    raw = RawBag()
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
                                 f'({one_line(exc)})')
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


def iter_decoded(bag: str | os.PathLike, topic: str) -> Iterator[tuple[int, Any]]:
    """Yield ``(log_time_ns, message)`` of one topic, decoded with the Jazzy type store."""
    raw = read_raw(bag, topics=[topic])
    ts = typestore()
    for m in raw.messages:
        yield m.log_time, ts.deserialize_cdr(m.data, normalize_type(m.msgtype))
