"""
MuJoCo parameters: the plant's physics backend and the model-based laws' model source.

:data:`PLANT_BACKEND` (plant): ``backend`` native (``sim_plant.models``, exact stiction) or
mujoco (``sim_plant.mujoco_plant``, the MJCF ``model_file``), and MuJoCo's noslip solver
iterations.  :data:`MODEL_SOURCE` (estimator, controller): where M and V + G come from,
the analytic ``model`` or the MJCF.  The tables of :mod:`adaptive_friction_ros.core.params`
end with these; :func:`check_mujoco_rules` is part of its ``check_section``.
"""

from __future__ import annotations

from typing import Any, Mapping

from adaptive_friction_ros.core.paramspec import ParameterError, ParamSpec

__all__ = ['MODEL_SOURCE', 'PLANT_BACKEND', 'check_mujoco_rules']

_MODEL_FILE = ParamSpec('model_file', 'str', '',
                        'MJCF file (backend / model_source mujoco): absolute, or relative to '
                        'the scenario file, the working directory or the package config/ '
                        '(e.g. models/two_link.xml). Joints are selected by name.',
                        read_only=True)

PLANT_BACKEND: tuple[ParamSpec, ...] = (
    ParamSpec('backend', 'str', 'native',
              'Physics: native (model, kc, friction_law: exact stiction) or mujoco (the '
              'MJCF model_file stepped by MuJoCo; friction = its frictionloss, which '
              'MuJoCo makes a soft constraint: see noslip_iterations).',
              choices=('native', 'mujoco'), read_only=True),
    _MODEL_FILE,
    ParamSpec('noslip_iterations', 'int', -1,
              "mujoco: MuJoCo's noslip solver iterations (opt.noslip_iterations); > 0 "
              'removes the creep of dry friction under a force below frictionloss '
              '(docs/MUJOCO.md); -1 = the setting of the MJCF.', -1, 10000, read_only=True),
    ParamSpec('friction_timeconst', 'float', 0.0,
              "mujoco: time constant of the selected joints' dry-friction constraint "
              '(solreffriction, damping ratio 1), s: the soft zone where friction is below '
              'frictionloss is about frictionloss / (M 2 / timeconst) wide; MuJoCo raises it '
              'to 2 timesteps (2 / (rate_hz substeps)); 0 = that of the MJCF (default 0.02).',
              0.0, 10.0, read_only=True),
)

MODEL_SOURCE: tuple[ParamSpec, ...] = (
    ParamSpec('model_source', 'str', 'analytic',
              'Where M and V + G come from: analytic (`model`) or mujoco (the MJCF '
              'model_file, any number of joints; `model` is then not used).',
              choices=('analytic', 'mujoco')),
    _MODEL_FILE,
)

#: Native-plant friction parameters MuJoCo has no counterpart for (set them in the MJCF).
_NATIVE_ONLY = {'viscous': 'damping', 'stribeck_excess': 'frictionloss'}


def check_mujoco_rules(section: str, values: Mapping[str, Any]) -> None:
    """Refuse what the MuJoCo parameters cannot do (raise :class:`ParameterError`)."""
    uses_mujoco = values.get('backend') == 'mujoco' or values.get('model_source') == 'mujoco'
    if uses_mujoco and not values.get('model_file'):
        which = 'backend' if 'backend' in values else 'model_source'
        raise ParameterError(f'{section}.model_file', f'{which} mujoco needs an MJCF '
                             'model_file')
    if values.get('backend') != 'mujoco':
        return
    if values['friction_law'] != 'constant':
        raise ParameterError(f'{section}.friction_law', f'{values["friction_law"]} needs '
                             'backend native (MuJoCo friction is the MJCF frictionloss)')
    for name, instead in _NATIVE_ONLY.items():
        if any(values[name]):
            raise ParameterError(f'{section}.{name}', f'backend mujoco: set the MJCF '
                                 f'{instead} instead')
