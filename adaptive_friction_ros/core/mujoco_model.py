"""
MJCF models through MuJoCo: the one module that imports ``mujoco``, and only when asked.

The package imports and runs without MuJoCo; :func:`import_mujoco` is called only when a
scenario asks for ``backend: mujoco`` (plant) or ``model_source: mujoco`` (estimator,
controller), and without the package it raises a one-line :class:`MujocoModelError`.

``model_file`` is an MJCF path: absolute, or relative to the scenario file, the working
directory or a ``config/`` directory of the package (source tree, then the install's
``share/adaptive_friction_ros/config``), in that order (:func:`resolve_model_file`).

:class:`JointMap` names the model's hinge and slide joints a scenario selects, in the
scenario's order: their ``qpos`` and ``qvel`` addresses, their dry friction
(``dof_frictionloss``, N or N m) and the direct-drive motor on each, if any.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any, Sequence

from adaptive_friction_ros.core.paramspec import ParameterError
from adaptive_friction_ros.core.scenario_files import scenario_dirs

__all__ = ['JointMap', 'MujocoModelError', 'config_dirs', 'import_mujoco', 'load_model',
           'resolve_model_file']


class MujocoModelError(ParameterError):
    """An MJCF model cannot be used (MuJoCo missing, bad file, unknown joint); one line."""


def import_mujoco() -> Any:
    """Return the ``mujoco`` module; raise :class:`MujocoModelError` when it is missing."""
    try:
        import mujoco
    except ImportError:
        raise MujocoModelError('model_file', 'MuJoCo is not installed: pip install mujoco '
                               '(needed by backend mujoco / model_source mujoco)') from None
    return mujoco


def config_dirs() -> list[Path]:
    """Return the package's ``config/`` directories, most specific first."""
    dirs = []
    for d in scenario_dirs():
        if d.parent not in dirs:
            dirs.append(d.parent)
    return dirs


def resolve_model_file(text: str, *, base: Path | None = None) -> Path:
    """Return the absolute path of MJCF ``text`` (raise :class:`MujocoModelError`)."""
    if not text:
        raise MujocoModelError('model_file', 'empty: name an MJCF file (e.g. '
                               'models/two_link.xml)')
    path = Path(os.path.expanduser(text))
    candidates = [path] if path.is_absolute() else (
        ([base / path] if base is not None else []) + [Path.cwd() / path]
        + [d / path for d in config_dirs()])
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    raise MujocoModelError('model_file', f'{text}: no such MJCF file (looked in '
                           f'{", ".join(str(c.parent) for c in candidates)})')


_CACHE: dict[str, Any] = {}


def load_model(path: str | Path) -> Any:
    """
    Return a fresh ``MjModel`` of the MJCF ``path`` (parsed once per file and process).

    A relative ``path`` is looked up as :func:`resolve_model_file` does (a node started by
    hand with a scenario file gets its ``model_file`` as written there).
    """
    mujoco = import_mujoco()
    key = str(resolve_model_file(str(path)))
    if key not in _CACHE:
        try:
            _CACHE[key] = mujoco.MjModel.from_xml_path(key)
        except (ValueError, OSError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else repr(exc)
            raise MujocoModelError('model_file', f'{path}: {first}') from None
    # a copy: a plant may change its options (timestep, noslip) without touching others
    return copy.deepcopy(_CACHE[key])


class JointMap:
    """
    The scenario's joints in an MJCF model: addresses, friction and motors, in its order.

    Only 1-DoF joints (hinge, slide) can be selected; the model's other joints stay free
    and unactuated (their qpos0 at start).
    """

    def __init__(self, model: Any, joints: Sequence[str], *, path: str | Path = '') -> None:
        mujoco = import_mujoco()
        self.names = list(joints)
        self.n = len(self.names)
        kinds = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        known = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f'#{j}'
                 for j in range(model.njnt)]
        self.joint_ids: list[int] = []
        for name in self.names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise MujocoModelError('joints', f'{name!r} is not a joint of {path}; its '
                                       f'joints: {", ".join(known)}')
            if int(model.jnt_type[jid]) not in kinds:
                raise MujocoModelError('joints', f'{name!r} in {path} is not a hinge or '
                                       'slide joint')
            self.joint_ids.append(int(jid))
        self.qpos = [int(model.jnt_qposadr[j]) for j in self.joint_ids]
        self.dofs = [int(model.jnt_dofadr[j]) for j in self.joint_ids]
        self.motors = [self._motor(mujoco, model, j) for j in self.joint_ids]

    @staticmethod
    def _motor(mujoco: Any, model: Any, joint_id: int) -> tuple[int, float] | None:
        """Return (actuator id, force per unit ctrl) of a plain motor on the joint, or None."""
        for a in range(model.nu):
            if (int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
                    and int(model.actuator_trnid[a][0]) == joint_id
                    and int(model.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
                    and int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
                    and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE)):
                per_ctrl = float(model.actuator_gear[a][0] * model.actuator_gainprm[a][0])
                if per_ctrl != 0.0:
                    return a, per_ctrl
        return None

    def frictionloss(self, model: Any) -> list[float]:
        """Return each joint's dry friction ``dof_frictionloss`` (N or N m)."""
        return [float(model.dof_frictionloss[d]) for d in self.dofs]
