"""
Parameter grids of the command line: ``--grid key=start:stop:step`` and ``--grid key=a,b,c``.

Pure parsing (no parameter tables, no I/O), shared by the tools that run many settings:

* ``estimator.k=10:300:30`` is the range start, start + step, ... up to stop, stop included
  when it falls on the grid (within 1e-9 of a step); the values are
  ``start + i * step`` (no accumulated rounding);
* ``estimator.mu=0.5,1,2`` and ``estimator.shape=power,exponential`` are lists (a value
  that reads as a number is a float, else it stays a word); a per-joint value is a
  bracketed list, ``estimator.k=[10,100],[150,100]`` (numbers, one per joint);
* several ``--grid`` options span their product, in the order given (the last key varies
  fastest); a key given twice is an error.

Whether a value is allowed for its key (a negative gain, an unknown key) is the caller's
check: :func:`settings` only builds the combinations.  Every problem raises
:class:`GridError` with a one-line message that names the option.
"""

from __future__ import annotations

from dataclasses import dataclass
import itertools
import math
from typing import Any, Sequence

__all__ = ['GridAxis', 'GridError', 'parse_axis', 'parse_axes', 'settings', 'MAX_RANGE']

#: The most values one range may have (a typo such as 1:1e9:1 is refused, not expanded).
MAX_RANGE = 100_000


class GridError(ValueError):
    """A ``--grid`` option cannot be parsed or is empty; the message is one line."""


@dataclass(frozen=True)
class GridAxis:
    """One swept key: ``key`` (``section.param``) and its values, in order."""

    key: str
    values: tuple[Any, ...]


def _number(text: str, option: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise GridError(f'--grid {option}: {text!r} is not a number') from None
    if not math.isfinite(value):
        raise GridError(f'--grid {option}: {text!r} is not a finite number')
    return value


def _value(text: str) -> Any:
    """Return a list item: a float when it reads as a finite number, else the word."""
    try:
        value = float(text)
    except ValueError:
        return text
    return value if math.isfinite(value) else text


def _items(spec: str, option: str) -> list[str]:
    """Split a list at the commas outside brackets."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(spec):
        if ch == '[':
            depth += 1
        elif ch == ']':
            depth -= 1
            if depth < 0:
                break
        elif ch == ',' and depth == 0:
            items.append(spec[start:i].strip())
            start = i + 1
    if depth != 0:
        raise GridError(f'--grid {option}: unbalanced brackets in {spec!r}')
    items.append(spec[start:].strip())
    return items


def _item(text: str, option: str) -> Any:
    """Return one list item: a per-joint list of numbers, a float or a word."""
    if not text.startswith('['):
        return _value(text)
    inner = text[1:-1] if text.endswith(']') else None
    if inner is None or '[' in inner or not inner.strip():
        raise GridError(f'--grid {option}: a per-joint value is [v1,v2,...], got {text!r}')
    return [_number(part.strip(), option) for part in inner.split(',')]


def _range(spec: str, option: str) -> tuple[float, ...]:
    parts = spec.split(':')
    if len(parts) != 3 or not all(p.strip() for p in parts):
        raise GridError(f'--grid {option}: a range is start:stop:step, got {spec!r}')
    start, stop, step = (_number(p.strip(), option) for p in parts)
    if step <= 0.0:
        raise GridError(f'--grid {option}: the step must be > 0, got {step:g}')
    if stop < start:
        raise GridError(f'--grid {option}: empty range (stop {stop:g} < start {start:g})')
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    if count > MAX_RANGE:
        raise GridError(f'--grid {option}: {count} values, more than {MAX_RANGE}')
    return tuple(start + i * step for i in range(count))


def parse_axis(option: str) -> GridAxis:
    """Parse one ``key=start:stop:step`` or ``key=v1,v2,...`` option."""
    if '=' not in option:
        raise GridError(f'--grid {option}: expected key=start:stop:step or key=v1,v2,...')
    key, spec = (part.strip() for part in option.split('=', 1))
    if not key or '.' not in key:
        raise GridError(f'--grid {option}: the key must be section.param, e.g. estimator.k')
    if not spec:
        raise GridError(f'--grid {option}: empty grid (no values)')
    if ':' in spec and '[' not in spec:
        values: tuple[Any, ...] = _range(spec, option)
    else:
        items = _items(spec, option)
        if not all(items):
            raise GridError(f'--grid {option}: an empty value in the list {spec!r}')
        values = tuple(_item(item, option) for item in items)
    return GridAxis(key, values)


def parse_axes(options: Sequence[str]) -> list[GridAxis]:
    """Parse every ``--grid`` option; refuse a key swept twice."""
    axes = [parse_axis(option) for option in options]
    seen: set[str] = set()
    for axis in axes:
        if axis.key in seen:
            raise GridError(f'--grid {axis.key}: the key is swept twice')
        seen.add(axis.key)
    return axes


def settings(axes: Sequence[GridAxis]) -> list[dict[str, Any]]:
    """Return every combination of the axes as ``{key: value}`` (one empty one for none)."""
    keys = [axis.key for axis in axes]
    return [dict(zip(keys, combo)) for combo in itertools.product(*(a.values for a in axes))]
