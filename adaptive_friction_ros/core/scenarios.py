"""
Scenario files: ROS params files holding the parameters of every node for one run.

A scenario is ``config/scenarios/NAME.yaml``::

    launcher:   {ros__parameters: {description: "...", duration: 10.0}}
    plant:      {ros__parameters: {...}}
    reference:  {ros__parameters: {...}}
    estimator:  {ros__parameters: {...}}
    controller: {ros__parameters: {...}}

The same file is passed to every node with ``--ros-args --params-file`` (each node reads
its own section) and to the offline simulator.  The gains the chosen laws use must be
stated explicitly (:data:`REQUIRED`); everything else has the defaults of
:mod:`adaptive_friction_ros.core.params`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

from adaptive_friction_ros.core.params import (
    check_section, LOOP_SECTIONS, ParameterError, ParamSpec, parse_override, SECTIONS,
    spec_for, validate_section, validate_value)
from adaptive_friction_ros.core.scenario_files import (list_scenarios, read_yaml, scenario_dirs,
                                                       scenario_file, ScenarioError)
from adaptive_friction_ros.core.sensor_params import check_sensor_consistency
from adaptive_friction_ros.core.timebase import period_ns

__all__ = ['Scenario', 'ScenarioError', 'list_scenarios', 'scenario_file', 'load_scenario',
           'scenario_dirs', 'REQUIRED']

REQUIRED: dict[str, dict[str, tuple[str, ...]]] = {
    'plant': {'*': ('kc',)},
    'estimator': {'lyapunov': ('shape', 'k', 'mu'), 'periodic': ('period_T', 'gain_P'),
                  'state_periodic': ('gain_P',), 'gradient': ('gradient_gain',),
                  'fixed': ('khat_initial',)},
    'controller': {'feedback_linearization': ('g1', 'g2'),
                   'sliding_surface': ('alpha', 'lambda'), 'computed_torque': ('kp', 'kv')},
}

_DURATION = ParamSpec('duration', 'float', 10.0, 'Run length, s.', 0.0, 1e7, positive=True)


@dataclass
class Scenario:
    """A validated scenario: the parameters of every node plus run length and step."""

    name: str
    description: str
    duration: float
    dt_ns: int
    params: dict[str, dict[str, Any]]
    path: Path | None = None

    @property
    def dt(self) -> float:
        """Step in seconds."""
        return self.dt_ns / 1e9

    @property
    def joints(self) -> list[str]:
        """Joint names in the graph's order (every node's; the plant may list another)."""
        return list(self.params['controller']['joints'])

    @property
    def steps(self) -> int:
        """Return the number of control steps in ``duration``."""
        return int(round(self.duration * 1e9 / self.dt_ns))


#: The ways a params file can name the node of a section: ``plant``, ``/plant`` and
#: ``/**/plant`` (any namespace, what the shipped scenario files use).  ``/**`` applies to
#: every node.
def _section_keys(name: str) -> tuple[str, ...]:
    return (name, '/' + name, '/**/' + name, '/**')


def _sections(data: Mapping[str, Any], path: Path,
              names: Iterable[str]) -> dict[str, dict[str, Any]]:
    """Return section -> ros__parameters of a params file; refuse unknown keys, naming ``path``."""
    known = {key for name in names for key in _section_keys(name)} | \
        {key for name in ('launcher',) for key in _section_keys(name)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ScenarioError(f'{path}: unknown section(s) {", ".join(unknown)}; known: '
                            f'launcher, {", ".join(names)} (also as /NAME or /**/NAME)')
    out: dict[str, dict[str, Any]] = {}
    for name in list(names) + ['launcher']:
        values: dict[str, Any] = {}
        for key in _section_keys(name)[::-1]:       # the most specific key wins
            node = data.get(key)
            if node is None:
                continue
            if not isinstance(node, dict) or \
                    not isinstance(node.get('ros__parameters', {}), dict):
                raise ScenarioError(f'{path}: section {key!r} must hold ros__parameters')
            values.update(node.get('ros__parameters') or {})
        if name in SECTIONS:
            specs = {spec.name for spec in SECTIONS[name]}
            for key in values:
                if key not in specs:
                    try:
                        spec_for(name, key)
                    except ParameterError as exc:
                        raise ScenarioError(f'{path}: {exc}') from None
        out[name] = values
    return out


def _check_required(raw: Mapping[str, dict[str, Any]]) -> None:
    for section, by_law in REQUIRED.items():
        values = raw[section]
        law = values.get('law', spec_for(section, 'law').default if section != 'plant'
                         else '*')
        for key in by_law.get('*', ()) + by_law.get(law, ()):
            if key not in values and values.get('backend') != 'mujoco':   # kc: frictionloss
                why = f'required by law {law}' if law != '*' else 'required'
                raise ParameterError(f'{section}.{key}', f'missing ({why})')


def _check_consistency(params: Mapping[str, dict[str, Any]]) -> None:
    """
    Cross-section rules the core objects would otherwise reject at construction.

    The rules within one section (two_link joints, the state table's range) are
    :func:`check_section`'s, applied to each section before.
    """
    est = params['estimator']
    # the section-4 laws learn in the direction the sliding-surface controller compensates
    # in (its intent sign at rest): they need that controller, with its alpha, lambda and mass
    if est['law'] in ('periodic', 'state_periodic', 'gradient'):
        ctl = params['controller']
        if ctl['law'] != 'sliding_surface':
            raise ParameterError('controller.law',
                                 f"estimator law {est['law']} needs sliding_surface (it "
                                 f"learns in that law's direction s), got {ctl['law']}")
        for key in ('alpha', 'lambda', 'mass'):
            if est[key] != ctl[key]:
                raise ParameterError(f'estimator.{key}',
                                     f'{est[key]:g} differs from controller.{key} '
                                     f'{ctl[key]:g}; the {est["law"]} law needs the '
                                     "controller's")
    check_sensor_consistency(params['estimator'], params['controller'])


def _resolve_model_files(params: Mapping[str, dict[str, Any]], base: Path) -> None:
    """Make every MJCF ``model_file`` in use absolute (first: by the scenario's directory)."""
    from adaptive_friction_ros.core.mujoco_model import (JointMap, load_model,
                                                         resolve_model_file)

    for section, values in params.items():
        if values.get('backend') == 'mujoco' or values.get('model_source') == 'mujoco':
            try:
                values['model_file'] = str(resolve_model_file(values['model_file'], base=base))
                JointMap(load_model(values['model_file']), values['joints'],
                         path=values['model_file'])     # the joints are the model's
            except ParameterError as exc:
                raise ParameterError(f'{section}.{exc.key}', exc.reason) from None


def _graph_joints(raw: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """
    Return the graph's joint order: the controller's ``joints``, else the plant's.

    Every array on the graph (khat, efforts, the true kc) is in this order; the plant alone
    may list the same joints in another (its model's, and its /joint_states' order).
    """
    for section in ('controller', 'estimator', 'reference', 'plant'):
        if 'joints' in raw[section]:
            return raw[section]['joints']
    return spec_for('plant', 'joints').default


def _check_joints(section: str, values: Mapping[str, Any], joints: list[str]) -> None:
    """Refuse a section whose joints are not the graph's (the plant's: in any order)."""
    if section == 'plant':
        if sorted(values['joints']) != sorted(joints):
            raise ParameterError('plant.joints', f'{values["joints"]} must be the joints '
                                 f'{joints} of the other nodes, in any order')
        if values['command_joints'] != joints:
            raise ParameterError('plant.command_joints',
                                 f'{values["command_joints"]} must be the controller\'s '
                                 f'joints {joints}, in its order')
    elif values['joints'] != joints:
        raise ParameterError(f'{section}.joints',
                             f'{values["joints"]} differ from the graph\'s joints {joints}')


def load_scenario(name_or_path: str | Path, overrides: Iterable[str] = (), *,
                  dt: float | None = None, duration: float | None = None,
                  extra_files: Iterable[str | Path] = ()) -> Scenario:
    """
    Load, override and validate a scenario.

    ``name_or_path`` is a scenario name or a YAML path; ``overrides`` are
    ``node.param=value`` strings; ``dt`` (s) sets every node's ``rate_hz``;
    ``extra_files`` are further params files layered on top (like ``--params-file``).
    Every problem raises :class:`ScenarioError` with a one-line message naming the key.
    """
    text = str(name_or_path)
    path = Path(text) if (text.endswith(('.yaml', '.yml')) or os.sep in text) \
        else scenario_file(text)
    if not path.is_file():
        raise ScenarioError(f'{path}: no such scenario file')
    sections = LOOP_SECTIONS
    readable = sections + ('recorder',)   # a recorder section is checked, then left to it
    raw = _sections(read_yaml(path), path, readable)
    origin = {(name, key): path for name in raw for key in raw[name]}
    for extra in map(Path, extra_files):
        if not extra.is_file():
            raise ScenarioError(f'{extra}: no such params file')
        for name, values in _sections(read_yaml(extra), extra, readable).items():
            raw[name].update(values)
            origin.update({(name, key): extra for key in values})
    launcher = raw.pop('launcher')
    raw.pop('recorder')
    try:
        _check_required(raw)
        for item in overrides:
            try:
                section, key, value = parse_override(item)
            except ParameterError as exc:       # it names no key of the files
                raise ScenarioError(f'override: {exc}') from None
            if section not in sections:
                raise ScenarioError(f'override: {section}.{key}: not a parameter of a '
                                    f'scenario; sections: {", ".join(sections)}')
            raw[section][key] = value
            origin[(section, key)] = None
        if dt is not None:
            if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
                raise ScenarioError(f'override: dt: must be a positive number of seconds, got '
                                    f'{dt!r}')
            for section in sections:
                raw[section]['rate_hz'] = 1.0 / dt
                origin[(section, 'rate_hz')] = None
        # the estimator's anti-windup limit is the controller's unless the file says otherwise
        raw['estimator'].setdefault('effort_limit', raw['controller'].get(
            'effort_limit', spec_for('controller', 'effort_limit').default))
        joints = _graph_joints(raw)
        raw['plant'].setdefault('command_joints', joints)
        params = {}
        for section in sections:
            raw[section].setdefault('joints', joints)
            params[section] = validate_section(section, raw[section])
            _check_joints(section, params[section], joints)
            check_section(section, params[section])
        _check_consistency(params)
        _resolve_model_files(params, path.parent)
        dur = duration if duration is not None else launcher.get('duration', 10.0)
        dur = validate_value(_DURATION, dur, key='duration')
    except ParameterError as exc:
        section, _, key = exc.key.partition('.')
        source = origin.get((section, key.split('[')[0]), path)
        where = source.name if source is not None else 'override'
        raise ScenarioError(f'{where}: {exc}') from None
    rates = {s: params[s]['rate_hz'] for s in ('plant', 'controller', 'estimator', 'reference')}
    if len({period_ns(r) for r in rates.values()}) != 1:
        raise ScenarioError(f'{path.name}: rate_hz differs between nodes {rates}; a closed-loop '
                            'run needs one step')
    return Scenario(name=path.stem, description=str(launcher.get('description', '')),
                    duration=float(dur), dt_ns=period_ns(params['plant']['rate_hz']),
                    params=params, path=path)
