"""
Parameter tables of every node, shared by the ROS nodes and the offline simulator.

Each node section (``plant``, ``reference``, ``estimator``, ``controller``) is a tuple of
:class:`ParamSpec`.  The ROS nodes declare exactly these parameters (with descriptions and
ranges); the scenario loader validates YAML files against them; ``simulate --set`` uses
them to parse overrides.  Per-joint parameters are arrays with one entry per joint; a
single value is broadcast to every joint when a section is validated.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Mapping, Sequence

__all__ = [
    'ParamSpec', 'ParameterError', 'SECTIONS', 'validate_section', 'validate_value',
    'spec_for', 'parse_override',
]


class ParameterError(ValueError):
    """A parameter value is missing, of the wrong type or out of range."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f'{key}: {reason}')
        self.key = key
        self.reason = reason


@dataclass(frozen=True)
class ParamSpec:
    """
    One parameter: name, default, description and admissible values.

    ``kind`` is one of ``float``, ``int``, ``bool``, ``str``, ``float[]``, ``str[]``.
    ``per_joint`` arrays are broadcast from a single value to the number of joints.
    ``minimum``/``maximum`` bound every element (inclusive); ``choices`` lists the
    admissible strings.  ``positive`` excludes zero from a range that starts at 0.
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


_JOINTS = ParamSpec('joints', 'str[]', ['joint1'], 'Joint names, in the order of every array.')
_RATE = ParamSpec('rate_hz', 'float', 1000.0,
                  'Step rate in Hz; the control period is 1/rate_hz.', 1.0, 100000.0)
_MODEL = ParamSpec('model', 'str', 'single_mass', 'Plant model.',
                   choices=('single_mass', 'two_link'))
_MASS = ParamSpec('mass', 'float', 1.0, 'Moving mass m of the single-mass model, kg.',
                  0.0, 1e6, positive=True)
_LINK_MASSES = ParamSpec('link_masses', 'float[]', [2.0, 1.0],
                         'Two-link arm link masses m1, m2, kg.', 0.0, 1e6, positive=True)
_LINK_LENGTHS = ParamSpec('link_lengths', 'float[]', [2.0, 1.0],
                          'Two-link arm link lengths l1, l2, m.', 0.0, 1e3, positive=True)
_GRAVITY = ParamSpec('gravity', 'float', 9.81, 'Gravity acceleration, m/s^2.', 0.0, 100.0)
_SIGN = ParamSpec('sign_mode', 'str', 'intent',
                  'Compensation direction at rest: intent = sign of the feedback push '
                  "(frees a stuck mass), velocity = the paper's literal sgn(v) (0 at rest).",
                  choices=('intent', 'velocity'))
_LAMBDA = ParamSpec('lambda', 'float', 10.0,
                    'Sliding-surface slope lambda in E = e_v + lambda e_x, 1/s.', 0.0, 1e4,
                    positive=True)

PLANT: tuple[ParamSpec, ...] = (
    _JOINTS, _RATE, _MODEL, _MASS, _LINK_MASSES, _LINK_LENGTHS, _GRAVITY,
    ParamSpec('kc', 'float[]', [50.0], 'True Coulomb friction level kc per joint, N (N m).',
              0.0, 1e6, per_joint=True),
    ParamSpec('friction_law', 'str', 'constant',
              'How kc varies: constant, time_periodic (kc + a sin(w t), Fig. 6) or '
              'position_periodic (kc + sum b_i sin(2 pi i x / L), Fig. 8).',
              choices=('constant', 'time_periodic', 'position_periodic')),
    ParamSpec('kc_time_amplitudes', 'float[]', [5.0, 25.0],
              'time_periodic: amplitude a before and after kc_time_switch, N.', 0.0, 1e6),
    ParamSpec('kc_time_switch', 'float', 4.0,
              'time_periodic: time at which the second amplitude applies, s.', 0.0, 1e9),
    ParamSpec('kc_time_omega', 'float', math.pi,
              'time_periodic: angular frequency w of kc(t), rad/s.', 0.0, 1e6),
    ParamSpec('kc_position_harmonics', 'float[]', [5.0, 2.0, 1.0],
              'position_periodic: amplitudes b_1, b_2, ... of the harmonics, N.', -1e6, 1e6),
    ParamSpec('kc_position_period', 'float', 1.0,
              'position_periodic: spatial period L of kc(x), m.', 0.0, 1e6, positive=True),
    ParamSpec('viscous', 'float[]', [0.0], 'Viscous friction coefficient per joint, N s/m.',
              0.0, 1e6, per_joint=True),
    ParamSpec('stribeck_excess', 'float[]', [0.0],
              'Static minus Coulomb level fs - kc per joint (Stribeck peak), N.', 0.0, 1e6,
              per_joint=True),
    ParamSpec('stribeck_velocity', 'float', 0.01, 'Stribeck velocity vs, m/s.', 0.0, 1e3,
              positive=True),
    ParamSpec('effort_limit', 'float[]', [0.0],
              'Actuator saturation |u| <= limit per joint; 0 = no limit.', 0.0, 1e9,
              per_joint=True),
    ParamSpec('initial_position', 'float[]', [0.0], 'Initial position per joint.', -1e6, 1e6,
              per_joint=True),
    ParamSpec('initial_velocity', 'float[]', [0.0], 'Initial velocity per joint.', -1e6, 1e6,
              per_joint=True),
    ParamSpec('substeps', 'int', 10,
              'Integration substeps per step for the arm and the varying-friction laws '
              '(the constant-kc single mass is integrated in closed form).', 1, 10000),
)

REFERENCE: tuple[ParamSpec, ...] = (
    _JOINTS, _RATE,
    ParamSpec('shape', 'str[]', ['square'], 'Reference shape per joint.', per_joint=True,
              choices=('square', 'sine', 'constant')),
    ParamSpec('amplitude', 'float[]', [1.0], 'Amplitude A per joint.', -1e6, 1e6,
              per_joint=True),
    ParamSpec('period', 'float[]', [2.0], 'Period per joint, s.', 0.0, 1e6, per_joint=True,
              positive=True),
    ParamSpec('offset', 'float[]', [0.0], 'Constant offset per joint (constant: the value).',
              -1e6, 1e6, per_joint=True),
)

ESTIMATOR: tuple[ParamSpec, ...] = (
    _JOINTS, _RATE, _MODEL, _MASS, _LINK_MASSES, _LINK_LENGTHS, _GRAVITY, _SIGN, _LAMBDA,
    ParamSpec('law', 'str', 'lyapunov',
              'Estimator: lyapunov (khat = z - g(|v|)), periodic (khat(t) = khat(t-T) - P s E), '
              'state_periodic (memory over position), gradient (constant-parameter baseline), '
              'fixed (khat = khat_initial, for no-compensation and oracle runs).',
              choices=('lyapunov', 'periodic', 'state_periodic', 'gradient', 'fixed')),
    ParamSpec('shape', 'str[]', ['exponential'],
              'lyapunov: shaping function g per joint (power = Friedland-Park).',
              per_joint=True, choices=('power', 'exponential', 'log_sigmoid')),
    ParamSpec('k', 'float[]', [135.0], 'lyapunov: shaping gain k per joint.', 0.0, 1e9,
              per_joint=True, positive=True),
    ParamSpec('mu', 'float[]', [1.0], 'lyapunov: shaping exponent/rate mu per joint.', 0.0,
              1e3, per_joint=True, positive=True),
    ParamSpec('coupled', 'bool', True,
              "lyapunov, two_link: use the coupled form z' = D S (a0 - M^-1 S khat); false = "
              'naive per-joint scalar law (biased, for comparison).'),
    ParamSpec('stuck_learning', 'str', 'both',
              'lyapunov: the update while a joint is stuck, with the intent sign: both = '
              'EQUATIONS.md (khat moves towards the held effort either way); raise_only = only '
              'upwards (stuck says kc >= |held effort|, never less), which keeps khat from '
              'dipping at reversals when the command lags the state (realtime, hardware).',
              choices=('both', 'raise_only')),
    ParamSpec('khat_initial', 'float[]', [0.0], 'Initial (fixed: constant) estimate per joint.',
              0.0, 1e9, per_joint=True),
    ParamSpec('khat_max', 'float[]', [1e4], 'Projection bound: khat is kept in [0, khat_max].',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('period_T', 'float', 2.0, 'periodic: period T of kc(t), s.', 0.0, 1e6,
              positive=True),
    ParamSpec('gain_P', 'float', 100.0,
              'periodic, state_periodic: learning gain P (keep P dt small).', 0.0, 1e6,
              positive=True),
    ParamSpec('memory_filter', 'bool', False,
              'periodic: smooth the memory with a [1/4 1/2 1/4] filter (needed for large P dt).'),
    ParamSpec('cell_size', 'float', 0.005, 'state_periodic: width of a position cell, m.',
              0.0, 1e3, positive=True),
    ParamSpec('position_period', 'float', 1.0,
              'state_periodic: index cells by x mod this period (the period of kc(x)); 0 = '
              'plain table over [position_min, position_max].', 0.0, 1e6),
    ParamSpec('position_min', 'float', -2.0, 'state_periodic: lower end of the table, m.',
              -1e6, 1e6),
    ParamSpec('position_max', 'float', 2.0, 'state_periodic: upper end of the table, m.',
              -1e6, 1e6),
    ParamSpec('gradient_gain', 'float', 100.0,
              "gradient: adaptation gain gamma in khat' = -gamma s E.", 0.0, 1e6,
              positive=True),
)

CONTROLLER: tuple[ParamSpec, ...] = (
    _JOINTS, _RATE, _MODEL, _MASS, _LINK_MASSES, _LINK_LENGTHS, _GRAVITY, _SIGN, _LAMBDA,
    ParamSpec('law', 'str', 'feedback_linearization',
              'Control law: feedback_linearization (u = khat s - g1 (x - xd) - g2 v), '
              'sliding_surface (eq. 21), computed_torque (two-link, eq. 36).',
              choices=('feedback_linearization', 'sliding_surface', 'computed_torque')),
    ParamSpec('g1', 'float[]', [200.0], 'feedback_linearization: position gain per joint.',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('g2', 'float[]', [20.0], 'feedback_linearization: velocity gain per joint.',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('alpha', 'float', 10.0, 'sliding_surface: surface gain alpha, 1/s.', 0.0, 1e6,
              positive=True),
    ParamSpec('kp', 'float[]', [200.0], 'computed_torque: position gain Kp per joint.',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('kv', 'float[]', [20.0], 'computed_torque: velocity gain Kv per joint.',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('compensate', 'bool', True, 'Add the friction feed-forward khat s.'),
    ParamSpec('effort_limit', 'float[]', [0.0],
              'Command saturation |u| <= limit per joint; 0 = no limit.', 0.0, 1e9,
              per_joint=True),
)

SECTIONS: dict[str, tuple[ParamSpec, ...]] = {
    'plant': PLANT, 'reference': REFERENCE, 'estimator': ESTIMATOR, 'controller': CONTROLLER,
}

_FIXED_LENGTH = {'link_masses': 2, 'link_lengths': 2, 'kc_time_amplitudes': 2}


def spec_for(section: str, name: str) -> ParamSpec:
    """Return the spec of ``section.name``; raise :class:`ParameterError` if unknown."""
    if section not in SECTIONS:
        raise ParameterError(section, 'unknown section; known: ' + ', '.join(SECTIONS))
    for spec in SECTIONS[section]:
        if spec.name == name:
            return spec
    known = ', '.join(s.name for s in SECTIONS[section])
    raise ParameterError(f'{section}.{name}', f'unknown parameter; known: {known}')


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
    ``n_joints`` entries when it is known.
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
        want = _FIXED_LENGTH.get(spec.name)
        if spec.per_joint and n_joints is not None:
            if len(out) == 1 and n_joints > 1:
                out = out * n_joints
            elif len(out) != n_joints:
                raise ParameterError(key, f'has {len(out)} entries for {n_joints} joints')
        elif want is not None and len(out) != want:
            raise ParameterError(key, f'needs exactly {want} entries, got {len(out)}')
        return out
    raise AssertionError(f'unknown kind {spec.kind}')  # pragma: no cover


def validate_section(section: str, values: Mapping[str, Any], *,
                     n_joints: int | None = None) -> dict[str, Any]:
    """
    Validate a section's values, fill defaults, broadcast per-joint arrays.

    Unknown keys, wrong types, NaN and out-of-range values raise :class:`ParameterError`
    whose ``key`` is ``section.name``.
    """
    specs = SECTIONS[section]
    names = {s.name for s in specs}
    for key in values:
        if key not in names:
            spec_for(section, key)  # raises with the list of known names
    joints = validate_value(specs[0], values.get('joints', specs[0].default),
                            key=f'{section}.joints')
    if len(set(joints)) != len(joints):
        raise ParameterError(f'{section}.joints', 'joint names must be unique')
    n = len(joints) if n_joints is None else n_joints
    out: dict[str, Any] = {}
    for spec in specs:
        raw = values.get(spec.name, spec.default)
        out[spec.name] = validate_value(spec, raw, key=f'{section}.{spec.name}', n_joints=n)
    out['joints'] = joints
    return out


def parse_override(text: str) -> tuple[str, str, Any]:
    """Parse ``node.param=value`` (value in YAML syntax) into (section, name, value)."""
    import yaml

    if '=' not in text or '.' not in text.split('=', 1)[0]:
        raise ParameterError(text, 'expected node.param=value, e.g. estimator.k=100')
    lhs, rhs = text.split('=', 1)
    section, name = lhs.strip().split('.', 1)
    spec = spec_for(section, name)
    try:
        value = yaml.safe_load(rhs) if rhs.strip() else ''
    except yaml.YAMLError as exc:
        raise ParameterError(lhs, f'cannot parse {rhs!r}: {exc}') from None
    if spec.kind == 'str' and not isinstance(value, str):
        value = str(rhs).strip()
    if spec.kind == 'float' and isinstance(value, str):
        value = _float_or_text(value)
    if spec.kind == 'float[]':
        # YAML 1.1 reads nan / inf (without the dot) as text; take them as numbers so the
        # range check reports them ("NaN is not allowed") instead of "expected a number"
        if isinstance(value, str):
            value = _float_or_text(value)
        elif isinstance(value, list):
            value = [_float_or_text(v) if isinstance(v, str) else v for v in value]
    return section, name, value


def _float_or_text(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def as_sequence(values: Sequence[float] | float) -> list[float]:
    """Return ``values`` as a list of floats."""
    if isinstance(values, (int, float)):
        return [float(values)]
    return [float(v) for v in values]
