"""
ROS parameters declared from the core's ParamSpec tables, as validated snapshots.

:class:`NodeParameters` is the single place a node's parameters are declared, checked and
changed, as ros2_control's generated parameter listeners are:

* at start-up every override given to the node (``--params-file``, ``-p``) is read,
  coerced to the table's type (YAML ``1`` for a double), checked as a whole section
  (:func:`core.params.validate_section`, :func:`core.params.check_section` and the node's
  own check, which builds the core objects once) and declared with a descriptor
  (description, range, read-only); an override the table does not know is an error;
* at run time (``ros2 param set``, i.e. rcl_interfaces/SetParameters) the candidate section
  is checked the same way; a refusal keeps the old value and answers the reason; an
  accepted change is staged, and :meth:`NodeParameters.take_change` hands it to the node at
  its next cycle boundary, so a cycle never sees half a change.

The node reads one validated snapshot, :attr:`NodeParameters.values` (a dict).
"""

from __future__ import annotations

import array
import math
from typing import Any, Callable

from adaptive_friction_ros.core import params as core_params
from adaptive_friction_ros.core.paramspec import ParameterError, ParamSpec
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ['NodeParameters', 'descriptor', 'BUILTIN_PARAMETERS']

#: Parameters every rclpy node declares itself.
BUILTIN_PARAMETERS = ('use_sim_time', 'start_type_description_service')

_KIND_TYPES = {
    'float': Parameter.Type.DOUBLE, 'int': Parameter.Type.INTEGER, 'bool': Parameter.Type.BOOL,
    'str': Parameter.Type.STRING, 'float[]': Parameter.Type.DOUBLE_ARRAY,
    'str[]': Parameter.Type.STRING_ARRAY,
}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """Return the ROS descriptor of a spec: type, description with range, read-only."""
    rng = spec.range_text()
    text = spec.description + (f' Range: {rng}.' if rng else '')
    if spec.per_joint:
        text += ' One value per joint (a single value applies to every joint).'
    desc = ParameterDescriptor(
        name=spec.name, type=_KIND_TYPES[spec.kind].value, description=text,
        additional_constraints=rng, read_only=spec.read_only)
    lo = -math.inf if spec.minimum is None else spec.minimum
    hi = math.inf if spec.maximum is None else spec.maximum
    if spec.kind == 'float' and (spec.minimum is not None or spec.maximum is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(max(lo, -1.7e308)), to_value=float(min(hi, 1.7e308)), step=0.0)]
    elif spec.kind == 'int' and (spec.minimum is not None or spec.maximum is not None):
        desc.integer_range = [IntegerRange(
            from_value=int(max(lo, -2**62)), to_value=int(min(hi, 2**62)), step=1)]
    return desc


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, (array.array, tuple)) else value


def _as_declared(spec: ParamSpec, value: Any) -> Any:
    """Coerce a value to the spec's ROS type where that loses nothing (``1`` -> ``1.0``)."""
    value = _plain(value)
    number = (int, float)
    if spec.kind == 'float' and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if spec.kind == 'float[]':
        items = value if isinstance(value, list) else [value]
        if all(isinstance(v, number) and not isinstance(v, bool) for v in items):
            return [float(v) for v in items]
        return items
    if spec.kind == 'str[]':
        return value if isinstance(value, list) else [value]
    if spec.kind == 'int' and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


class NodeParameters:
    """
    The parameters of one node section (see the module docstring).

    ``check(candidate)`` is the node's own check of a complete candidate section (it
    raises ParameterError or ValueError to refuse); ``on_set`` optional extra validation of
    single parameters outside the table (e.g. ``use_sim_time``), returning a refusal reason
    or None.
    """

    def __init__(self, node: Node, section: str, *,
                 check: Callable[[dict], None] | None = None,
                 on_set: Callable[[Parameter], str | None] | None = None) -> None:
        self.node = node
        self.section = section
        self.specs = {s.name: s for s in core_params.SECTIONS[section]}
        self._check = check
        self._on_set = on_set
        raw = self._take_overrides()
        self.values = self._validated(raw, n_joints=None)
        for spec in self.specs.values():
            node.declare_parameter(spec.name, _as_declared(spec, self.values[spec.name]),
                                   descriptor(spec), ignore_override=True)
        self._staged: dict | None = None
        self._changed: set[str] = set()
        node.add_pre_set_parameters_callback(self._coerce)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._stage)

    def _take_overrides(self) -> dict[str, Any]:
        """
        Return the overrides of this section and refuse any the table does not know.

        The node is created with ``automatically_declare_parameters_from_overrides``, so
        every override is a declared parameter by now; each one of the table is undeclared
        here and declared again with its descriptor.
        """
        raw: dict[str, Any] = {}
        for name, param in self.node.get_parameters_by_prefix('').items():
            if name in self.specs:
                raw[name] = _as_declared(self.specs[name], param.value)
                self.node.undeclare_parameter(name)
            elif name not in BUILTIN_PARAMETERS:
                known = ', '.join(self.specs)
                raise ParameterError(name, f'unknown parameter of node '
                                     f'{self.node.get_fully_qualified_name()}; known: {known}')
        return raw

    def _validated(self, raw: dict[str, Any], *, n_joints: int | None) -> dict[str, Any]:
        values = core_params.validate_section(self.section, raw, n_joints=n_joints)
        core_params.check_section(self.section, values)
        if self._check is not None:
            try:
                self._check(values)
            except ParameterError:
                raise
            except ValueError as exc:
                raise ParameterError(self.section, str(exc).splitlines()[0]) from None
        return values

    # -- run-time changes (rcl_interfaces/SetParameters) -----------------------------------
    def _coerce(self, parameters: list[Parameter]) -> list[Parameter]:
        out = []
        for p in parameters:
            spec = self.specs.get(p.name)
            if spec is not None and p.type_ != Parameter.Type.NOT_SET:
                try:
                    p = Parameter(p.name, value=_as_declared(spec, p.value))
                except TypeError:
                    pass  # left to the type check, which gives the reason
            out.append(p)
        return out

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        for p in parameters:
            reason = self._on_set(p) if self._on_set is not None else None
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        mine = [p for p in parameters if p.name in self.specs]
        if not mine:
            return SetParametersResult(successful=True)
        raw = dict(self._staged or self.values)
        raw.update({p.name: _plain(p.value) for p in mine})
        n_joints = len(self.values['joints']) if 'joints' in self.values else None
        try:
            self._candidate = self._validated(raw, n_joints=n_joints)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _stage(self, parameters: list[Parameter]) -> None:
        names = [p.name for p in parameters if p.name in self.specs]
        if not names:
            return
        self._staged = self._candidate
        self._changed.update(names)
        self.node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{n}={self._staged[n]}' for n in names)
            + ' (from the next cycle)')

    def take_change(self) -> tuple[dict[str, Any], set[str]] | None:
        """Return (new snapshot, changed names) staged since the last call, or None."""
        if self._staged is None:
            return None
        values, changed = self._staged, self._changed
        self._staged, self._changed = None, set()
        self.values = values
        return values, changed
