"""
The settings of a sweep: axes from ``--grid KEY=SPEC``, expanded to one override list a run.

``SPEC`` is a range ``a:b:step`` (a, a + step, ... up to b inclusive, to a relative 1e-9 of
the step), a list ``v1,v2,...`` (numbers, words such as ``exponential,power``, or per-joint
arrays in brackets such as ``[10, 100],[150, 100]``) or one value.
``KEY`` is any ``--set`` key (``node.param``).  :func:`grid_runs` takes the product of the
axes (the first axis varies slowest); :func:`random_runs` draws N settings with a seeded
generator (a range axis uniformly in ``[a, b]``, a list axis one of its values).  Every
problem is a :class:`GridError` with a one-line message naming the axis.
"""

from __future__ import annotations

from dataclasses import dataclass
import itertools
import math
from typing import Any, Sequence

from adaptive_friction_ros.core.params import ParameterError, parse_override
import numpy as np

__all__ = ['Axis', 'GridError', 'parse_axis', 'parse_axes', 'grid_runs', 'random_runs',
           'MAX_RUNS']

#: The largest sweep accepted (a typo in a step would otherwise ask for billions of runs).
MAX_RUNS = 1_000_000


class GridError(ValueError):
    """A ``--grid`` or ``--random`` argument that cannot be swept; the message is one line."""


@dataclass
class Axis:
    """One swept key: its values (numbers or words) and, for a range, its bounds."""

    key: str
    values: list[Any]
    low: float | None = None
    high: float | None = None

    @property
    def is_range(self) -> bool:
        """Return True for an ``a:b:step`` axis (sampled uniformly by ``--random``)."""
        return self.low is not None


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise GridError(f'{where}: {text!r} is not a number') from None
    if not math.isfinite(value):
        raise GridError(f'{where}: {text!r} is not a finite number')
    return value


def _word(text: str) -> Any:
    """Return ``text`` as a number when it is one (1 -> 1.0), else the word itself."""
    try:
        value = float(text)
    except ValueError:
        return text
    return value if math.isfinite(value) else text


def parse_axis(text: str) -> Axis:
    """Parse ``node.param=SPEC`` into an :class:`Axis` (the key checked to exist)."""
    where = f'--grid {text}'
    if '=' not in text:
        raise GridError(f'{where}: expected node.param=a:b:step or node.param=v1,v2,...')
    key, spec = (part.strip() for part in text.split('=', 1))
    try:
        parse_override(f'{key}=0')      # the key must be a parameter of a node
    except ParameterError as exc:
        raise GridError(f'{where}: {exc}') from None
    if not spec:
        raise GridError(f'{where}: empty grid (no values)')
    if ':' in spec:
        parts = spec.split(':')
        if len(parts) != 3:
            raise GridError(f'{where}: a range is a:b:step, got {spec!r}')
        low, high, step = (_number(p, where) for p in parts)
        if not step > 0.0:
            raise GridError(f'{where}: the step must be > 0, got {step:g}')
        if high < low:
            raise GridError(f'{where}: empty grid ({high:g} is below {low:g})')
        count = int(math.floor((high - low) / step * (1.0 + 1e-9) + 1e-9)) + 1
        if count > MAX_RUNS:
            raise GridError(f'{where}: {count} values, more than {MAX_RUNS}')
        values = [float(f'{low + i * step:.12g}') for i in range(count)]
        return Axis(key=key, values=values, low=low, high=high)
    words = [w.strip() for w in _split(spec)]
    if any(not w for w in words):
        raise GridError(f'{where}: empty value in the list {spec!r}')
    return Axis(key=key, values=[_word(w) for w in words])


def parse_axes(texts: Sequence[str]) -> list[Axis]:
    """Parse every ``--grid`` option (:func:`parse_axis`); refuse a key swept twice."""
    axes = [parse_axis(text) for text in texts]
    keys = [a.key for a in axes]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise GridError('--grid: a key is swept twice: ' + ', '.join(twice))
    return axes


def _split(spec: str) -> list[str]:
    """Split a list on the commas outside brackets (``[10, 100],[20, 100]``: two values)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(spec):
        depth += (ch == '[') - (ch == ']')
        if ch == ',' and depth == 0:
            parts.append(spec[start:i])
            start = i + 1
    parts.append(spec[start:])
    return parts


def _override(key: str, value: Any) -> str:
    return f'{key}={value!r}' if isinstance(value, float) else f'{key}={value}'


def grid_runs(axes: Sequence[Axis]) -> list[list[tuple[str, Any]]]:
    """Return the product of the axes: per run the (key, value) pairs, first axis slowest."""
    total = math.prod(len(a.values) for a in axes) if axes else 1
    if total > MAX_RUNS:
        raise GridError(f'the grid has {total} runs, more than {MAX_RUNS}')
    combos = itertools.product(*[a.values for a in axes])
    return [[(a.key, v) for a, v in zip(axes, combo)] for combo in combos]


def random_runs(axes: Sequence[Axis], count: int, seed: int) -> list[list[tuple[str, Any]]]:
    """Return ``count`` random settings of the axes (seeded, reproducible)."""
    if not axes:
        raise GridError('--random needs at least one --grid axis to draw from')
    if not 0 < count <= MAX_RUNS:
        raise GridError(f'--random {count}: the number of runs must be in [1, {MAX_RUNS}]')
    rng = np.random.default_rng(seed)
    runs = []
    for _ in range(count):
        run = []
        for a in axes:
            if a.is_range:
                run.append((a.key, float(rng.uniform(a.low, a.high))))
            else:
                run.append((a.key, a.values[int(rng.integers(len(a.values)))]))
        runs.append(run)
    return runs


def overrides(run: Sequence[tuple[str, Any]]) -> list[str]:
    """Return a run's settings as ``--set`` strings (``node.param=value``)."""
    return [_override(k, v) for k, v in run]
