"""
Decoding recorded messages: the Jazzy type store, with a fast path for the array topics.

:class:`Decoder` deserialises lists of :class:`~.reader.RawMessage` and reports progress
per message; per-joint std_msgs/Float64MultiArray payloads (one per topic and step) are read
straight from their CDR bytes (:func:`f64_array_data`, about 10x quicker).
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from adaptive_friction_ros.bag.errors import BagError, one_line
from adaptive_friction_ros.bag.types import normalize_type, typestore
from adaptive_friction_ros.core.cdr import CdrError, read_float64_multi_array
import numpy as np

__all__ = ['Decoder', 'f64_array_data', 'stamp_ns', 'fill_by_name']


def stamp_ns(header: Any) -> int:
    """Return a decoded header's stamp in integer nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def f64_array_data(data: bytes) -> np.ndarray | None:
    """
    Return the ``data`` of a CDR std_msgs/Float64MultiArray, or None.

    Anything :func:`~adaptive_friction_ros.core.cdr.read_float64_multi_array` does not read
    returns None, and the caller falls back to the generic decoder.
    """
    try:
        return np.array(read_float64_multi_array(data).data, dtype=np.float64)
    except CdrError:
        return None


def fill_by_name(k: int, joints: Sequence[str], names: Sequence[str],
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


class Decoder:
    """Deserialise recorded messages of one bag, counting them for ``progress(0.5..1)``."""

    def __init__(self, bag: str, total: int,
                 progress: Callable[[float], None] | None = None) -> None:
        self.bag = bag
        self.total = max(1, total)
        self.progress = progress
        self.done = 0
        self._every = max(1, self.total // 50)
        self._types = typestore()

    def _tick(self) -> None:
        self.done += 1
        if self.progress is not None and self.done % self._every == 0:
            self.progress(0.5 + 0.5 * min(1.0, self.done / self.total))

    def _one(self, m: Any) -> Any:
        try:
            return self._types.deserialize_cdr(m.data, normalize_type(m.msgtype))
        except Exception as exc:  # noqa: B902 -- any decoder failure is bad data
            raise BagError(f'{self.bag}: {m.topic}: cannot decode a {m.msgtype} message '
                           f'logged at {m.log_time} ns ({one_line(exc)})') from None

    def messages(self, msgs: Sequence[Any]) -> list[Any]:
        """Return the decoded messages."""
        out = []
        for m in msgs:
            out.append(self._one(m))
            self._tick()
        return out

    def arrays(self, msgs: Sequence[Any]) -> list[Any]:
        """Return the ``data`` of Float64MultiArray messages."""
        out = []
        for m in msgs:
            values = f64_array_data(m.data)
            out.append(self._one(m).data if values is None else values)
            self._tick()
        return out
