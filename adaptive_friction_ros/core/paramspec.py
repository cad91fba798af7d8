"""
One parameter's contract: :class:`ParamSpec` (name, type, default, range) and its check.

The tables of every node are in :mod:`adaptive_friction_ros.core.params`; this module holds
what one entry of a table is and how a value is checked against it, so the ROS layer (its
descriptors and ``ros2 param set`` validation), the scenario loader and ``simulate --set``
apply the same rule.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

__all__ = ['ParamSpec', 'ParameterError', 'validate_value', 'KINDS']

#: The value kinds a parameter can have (ROS parameter types: double, integer, bool,
#: string, double array, string array).
KINDS = ('float', 'int', 'bool', 'str', 'float[]', 'str[]')


class ParameterError(ValueError):
    """A parameter value is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f'{key}: {reason}')
        self.key = key
        self.reason = reason


@dataclass(frozen=True)
class ParamSpec:
    """
    One parameter: name, kind, default, description and admissible values.

    ``kind`` is one of :data:`KINDS`.  ``per_joint`` arrays are broadcast from a single value
    to the number of joints; ``length`` fixes the length of other arrays.
    ``minimum``/``maximum`` bound every element (inclusive); ``positive`` excludes zero from
    a range that starts at 0; ``choices`` lists the admissible strings.  ``read_only``
    parameters are fixed for the life of a node (declared read-only in ROS).
    """

    name: str
    kind: str
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None
    per_joint: bool = False
    positive: bool = False
    length: int | None = None
    read_only: bool = False

    def range_text(self) -> str:
        """Human-readable admissible range, for descriptors and error messages."""
        if self.choices:
            return 'one of ' + ', '.join(self.choices)
        if self.minimum is None and self.maximum is None:
            return ''
        lo = '(' if self.positive else '['
        lo_v = '-inf' if self.minimum is None else f'{self.minimum:g}'
        hi_v = 'inf' if self.maximum is None else f'{self.maximum:g}'
        return f'{lo}{lo_v}, {hi_v}]'


def _number(key: str, value: Any, spec: ParamSpec) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(key, f'expected a number, got {value!r}')
    x = float(value)
    if math.isnan(x):
        raise ParameterError(key, 'NaN is not allowed')
    if spec.minimum is not None and x < spec.minimum:
        raise ParameterError(key, f'{x:g} is below the range {spec.range_text()}')
    if spec.positive and x <= 0.0 and spec.minimum == 0.0:
        raise ParameterError(key, f'must be > 0 (range {spec.range_text()})')
    if spec.maximum is not None and x > spec.maximum:
        raise ParameterError(key, f'{x:g} is above the range {spec.range_text()}')
    return x


def _string(key: str, value: Any, spec: ParamSpec) -> str:
    if not isinstance(value, str):
        raise ParameterError(key, f'expected a string, got {value!r}')
    if spec.choices and value not in spec.choices:
        raise ParameterError(key, f'{value!r} is not {spec.range_text()}')
    return value


def validate_value(spec: ParamSpec, value: Any, *, key: str | None = None,
                   n_joints: int | None = None) -> Any:
    """
    Check and normalise one value against its spec; return the normalised value.

    Arrays come back as lists; per-joint arrays given as one value are broadcast to
    ``n_joints`` entries when it is known.  Raises :class:`ParameterError` naming ``key``.
    """
    key = key or spec.name
    if spec.kind == 'float':
        return _number(key, value, spec)
    if spec.kind == 'int':
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ParameterError(key, f'expected an integer, got {value!r}')
        return int(_number(key, value, spec))
    if spec.kind == 'bool':
        if not isinstance(value, bool):
            raise ParameterError(key, f'expected true or false, got {value!r}')
        return value
    if spec.kind == 'str':
        return _string(key, value, spec)
    if spec.kind in ('float[]', 'str[]'):
        items = list(value) if isinstance(value, (list, tuple)) else [value]
        if not items:
            raise ParameterError(key, 'must not be empty')
        check = _number if spec.kind == 'float[]' else _string
        out = [check(f'{key}[{i}]', v, spec) for i, v in enumerate(items)]
        if spec.per_joint and n_joints is not None:
            if len(out) == 1 and n_joints > 1:
                out = out * n_joints
            elif len(out) != n_joints:
                raise ParameterError(key, f'has {len(out)} entries for {n_joints} joints')
        elif spec.length is not None and len(out) != spec.length:
            raise ParameterError(key, f'needs exactly {spec.length} entries, got {len(out)}')
        return out
    raise AssertionError(f'unknown kind {spec.kind}')  # pragma: no cover
