"""
Parameter tables of every node, shared by the ROS nodes and the offline simulator.

Each node section (``plant``, ``reference``, ``estimator``, ``controller``, ``recorder``) is
a tuple of :class:`~adaptive_friction_ros.core.paramspec.ParamSpec`.  The ROS nodes declare
exactly these parameters (with descriptions and ranges) and refuse any other; the scenario
loader validates YAML files against them; ``simulate --set`` parses overrides with them;
docs/PARAMETERS.md is generated from them.  Per-joint arrays broadcast a single value.  The
first four sections (:data:`LOOP_SECTIONS`, a scenario file's) hold the closed loop's laws
and models, then the running node's parameters (the recorder: only these).
"""

from __future__ import annotations

from dataclasses import replace
import math
from typing import Any, Mapping

from adaptive_friction_ros.core.friction_params import check_friction_rules
from adaptive_friction_ros.core.mujoco_params import (check_mujoco_rules, MODEL_SOURCE,
                                                      PLANT_BACKEND)
from adaptive_friction_ros.core.node_params import (CONTROLLER_NODE, ESTIMATOR_NODE,
                                                    PLANT_NODE, RECORDER, REFERENCE_NODE)
from adaptive_friction_ros.core.paramspec import ParameterError, ParamSpec, validate_value
from adaptive_friction_ros.core.sensor_params import (check_sensor_rules, CONTROLLER_SENSOR,
                                                      ESTIMATOR_SENSOR, SENSOR)

__all__ = ['ParamSpec', 'ParameterError', 'SECTIONS', 'LOOP_SECTIONS', 'validate_section',
           'validate_value', 'check_section', 'spec_for', 'parse_override']

_JOINTS = ParamSpec('joints', 'str[]', ['joint1'], 'Joint names, in the order of every array.',
                    read_only=True)
_RATE = ParamSpec('rate_hz', 'float', 1000.0,
                  'Step rate in Hz; the control period is 1/rate_hz.', 1.0, 100000.0,
                  read_only=True)
_MODEL = ParamSpec('model', 'str', 'single_mass', 'Plant model.',
                   choices=('single_mass', 'two_link'))
_MASS = ParamSpec('mass', 'float', 1.0, 'Moving mass m of the single-mass model, kg.',
                  0.0, 1e6, positive=True)
_LINK_MASSES = ParamSpec('link_masses', 'float[]', [2.0, 1.0],
                         'Two-link arm link masses m1, m2, kg.', 0.0, 1e6, positive=True,
                         length=2)
_LINK_LENGTHS = ParamSpec('link_lengths', 'float[]', [2.0, 1.0],
                          'Two-link arm link lengths l1, l2, m.', 0.0, 1e3, positive=True,
                          length=2)
_GRAVITY = ParamSpec('gravity', 'float', 9.81, 'Gravity acceleration, m/s^2.', 0.0, 100.0)
_SIGN = ParamSpec('sign_mode', 'str', 'intent',
                  'Compensation direction at rest: intent = sign of the feedback push '
                  "(frees a stuck mass), velocity = the paper's literal sgn(v) (0 at rest).",
                  choices=('intent', 'velocity'))
_LAMBDA = ParamSpec('lambda', 'float', 10.0,
                    'Sliding-surface slope lambda in E = e_v + lambda e_x, 1/s.', 0.0, 1e4,
                    positive=True)

_COMMAND_JOINTS = ParamSpec('command_joints', 'str[]', _JOINTS.default, "effort_commands' "
                            "joint order (the controller's `joints`); `joints` in any order. "
                            'Default: `joints`.', read_only=True)

PLANT: tuple[ParamSpec, ...] = (
    _JOINTS, _COMMAND_JOINTS, _RATE, _MODEL, _MASS, _LINK_MASSES, _LINK_LENGTHS, _GRAVITY,
    ParamSpec('kc', 'float[]', [50.0], 'True Coulomb friction level kc per joint, N (N m).',
              0.0, 1e6, per_joint=True),
    ParamSpec('friction_law', 'str', 'constant',
              'How kc varies: constant, time_periodic (kc + a sin(w t), Fig. 6) or '
              'position_periodic (kc + sum b_i sin(2 pi i x / L), Fig. 8).',
              choices=('constant', 'time_periodic', 'position_periodic')),
    ParamSpec('kc_time_amplitudes', 'float[]', [5.0, 25.0],
              'time_periodic: amplitude a before and after kc_time_switch, N (<= kc).', 0.0, 1e6,
              length=2),
    ParamSpec('kc_time_switch', 'float', 4.0,
              'time_periodic: time at which the second amplitude applies, s.', 0.0, 1e9),
    ParamSpec('kc_time_omega', 'float', math.pi,
              'time_periodic: angular frequency w of kc(t), rad/s.', 0.0, 1e6),
    ParamSpec('kc_position_harmonics', 'float[]', [5.0, 2.0, 1.0], 'position_periodic: '
              'amplitudes b_1, b_2, ... of the harmonics, N (kc(x) >= 0).', -1e6, 1e6),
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
              '(midpoint rule, second order in kc(t) and kc(x); the constant-kc single mass '
              'is integrated in closed form; mujoco: MuJoCo steps per step).', 1, 10000),
) + SENSOR + PLANT_BACKEND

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

_COMMAND_LIMIT = ParamSpec('effort_limit', 'float[]', [0.0],
                           'Command saturation |u| <= limit per joint; 0 = no limit.', 0.0, 1e9,
                           per_joint=True)
# the estimator knows the controller's limit for anti-windup (a scenario that does not set
# it in the estimator section gives it the controller's)
_ESTIMATOR_LIMIT = replace(
    _COMMAND_LIMIT, description='The command saturation of the controller (its effort_limit): '
    'while the applied effort is at it, the periodic, state_periodic and gradient laws do not '
    'learn (anti-windup); 0 = no limit.')
# the controller's alpha: the section-4 estimators take their intent sign from the
# sliding-surface push, so they need the controller's alpha, lambda and mass
_ALPHA = ParamSpec('alpha', 'float', 10.0, 'sliding_surface: surface gain alpha, 1/s.', 0.0, 1e6,
                   positive=True)

ESTIMATOR: tuple[ParamSpec, ...] = (
    _JOINTS, _RATE, _MODEL, _MASS, _LINK_MASSES, _LINK_LENGTHS, _GRAVITY, _SIGN, _LAMBDA,
    _ALPHA, _ESTIMATOR_LIMIT,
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
    ParamSpec('stuck_learning', 'str', 'raise_only', 'lyapunov: the update while a joint is '
              'stuck, with the intent sign: raise_only = only upwards (sticking proves kc >= '
              '|held effort|, never less), which keeps khat from dipping at reversals when the '
              'command lags the state (realtime, hardware) and is bit-identical to both on the '
              'single-mass paper scenarios in lockstep; both = EQUATIONS.md section 2 literally '
              '(khat moves towards the held effort either way); hold = no learning at rest '
              '(with v_eps: inside the dead zone).', choices=('both', 'raise_only', 'hold')),
    ParamSpec('khat_initial', 'float[]', [0.0], 'Initial (fixed: constant) estimate per joint.',
              0.0, 1e9, per_joint=True),
    ParamSpec('khat_max', 'float[]', [1e4],
              'Projection bound: lyapunov and gradient keep khat in [0, khat_max]; the periodic '
              'laws only with memory_projection.', 0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('period_T', 'float', 2.0, 'periodic: period T of kc(t), s.', 0.0, 1e6,
              positive=True),
    ParamSpec('gain_P', 'float', 100.0,
              'periodic, state_periodic: learning gain P (keep P dt small).', 0.0, 1e6,
              positive=True),
    ParamSpec('memory_filter', 'bool', False, 'periodic: smooth the memory with a [1/4 1/2 '
              '1/4] filter (needed for large P dt, and for long runs: it damps the cell-to-cell '
              'errors E cannot see, which the plain law lets drift; fig6 over 300 s: RMS e '
              '[285, 300] 3e-6 with, 2.5e-2 without).'),
    ParamSpec('memory_projection', 'bool', False, 'periodic, state_periodic: clip the stored '
              'estimate to [0, khat_max]. Off (the default) is the exact law of EQUATIONS.md '
              'section 4, whose Delta V argument needs the exact update (khat may dip below 0 '
              'at reversals). On bounds a drifting memory in long runs without memory_filter '
              '(fig6 over 300 s: RMS e [285, 300] 9e-4 vs 2.5e-2) at a cost in short ones (fig6 '
              'RMS e [15, 30] 1.8e-4 vs 1.5e-4).'),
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
) + ESTIMATOR_SENSOR + MODEL_SOURCE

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
    _ALPHA,
    ParamSpec('kp', 'float[]', [200.0], 'computed_torque: position gain Kp per joint.',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('kv', 'float[]', [20.0], 'computed_torque: velocity gain Kv per joint.',
              0.0, 1e9, per_joint=True, positive=True),
    ParamSpec('compensate', 'bool', True, 'Add the friction feed-forward khat s.'),
    _COMMAND_LIMIT,
) + CONTROLLER_SENSOR + MODEL_SOURCE


def _fixed(specs: tuple[ParamSpec, ...], *names: str) -> tuple[ParamSpec, ...]:
    """Return ``specs`` with the parameters ``names`` read-only (fixed for the node's life)."""
    return tuple(replace(s, read_only=True) if s.name in names else s for s in specs)


#: The sections of a scenario file: the closed loop's laws and models.
LOOP_SECTIONS = ('plant', 'reference', 'estimator', 'controller')

#: Every node's parameters.  The plant's model is its physics, fixed for a run; the
#: estimator and controller may switch models at run time (checked by check_section).
SECTIONS: dict[str, tuple[ParamSpec, ...]] = {
    'plant': _fixed(PLANT, 'model') + PLANT_NODE,
    'reference': REFERENCE + REFERENCE_NODE,
    'estimator': ESTIMATOR + ESTIMATOR_NODE,
    'controller': CONTROLLER + CONTROLLER_NODE,
    'recorder': RECORDER,
}


def spec_for(section: str, name: str) -> ParamSpec:
    """Return the spec of ``section.name``; raise :class:`ParameterError` if unknown."""
    if section not in SECTIONS:
        raise ParameterError(section, 'unknown section; known: ' + ', '.join(SECTIONS))
    for spec in SECTIONS[section]:
        if spec.name == name:
            return spec
    known = ', '.join(s.name for s in SECTIONS[section])
    raise ParameterError(f'{section}.{name}', f'unknown parameter; known: {known}')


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
    n = n_joints
    if 'joints' in names:
        joints = validate_value(_JOINTS, values.get('joints', _JOINTS.default),
                                key=f'{section}.joints')
        if len(set(joints)) != len(joints):
            raise ParameterError(f'{section}.joints', 'joint names must be unique')
        n = len(joints) if n_joints is None else n_joints
    out: dict[str, Any] = {}
    for spec in specs:
        raw = values.get(spec.name, spec.default)
        out[spec.name] = validate_value(spec, raw, key=f'{section}.{spec.name}', n_joints=n)
    if 'command_joints' in names and 'command_joints' not in values:
        out['command_joints'] = list(out['joints'])
    return out


def check_section(section: str, values: Mapping[str, Any]) -> None:
    """
    Apply the cross-parameter rules of one validated section (raise :class:`ParameterError`).

    These are the rules the core objects would otherwise refuse at construction (or run
    with no meaning); the scenario loader and a node's parameter change apply the same ones.
    """
    if values.get('model') == 'two_link' and len(values['joints']) != 2:
        raise ParameterError(f'{section}.model',
                             f'two_link needs exactly 2 joints, got {len(values["joints"])}')
    if section == 'estimator' and values['law'] == 'state_periodic' \
            and values['position_period'] <= 0.0 \
            and values['position_max'] <= values['position_min']:
        raise ParameterError('estimator.position_max',
                             f'{values["position_max"]:g} must be above position_min '
                             f'{values["position_min"]:g}')
    command_joints = values.get('command_joints')
    if command_joints is not None and sorted(command_joints) != sorted(values['joints']):
        raise ParameterError(f'{section}.command_joints', f'{command_joints} must name the '
                             f'joints of {section}.joints {values["joints"]}')
    check_sensor_rules(section, values)
    check_mujoco_rules(section, values)
    check_friction_rules(section, values)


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
        # one line, like every error a command-line tool prints
        raise ParameterError(lhs, f'cannot parse {rhs!r}: {" ".join(str(exc).split())}') \
            from None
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
