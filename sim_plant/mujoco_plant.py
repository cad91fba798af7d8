r"""
The plant on MuJoCo: any MJCF robot, stepped at the control period with the command held.

:class:`MujocoPlant` has the interface of :class:`sim_plant.models.Plant` (``n``, ``x``,
``v``, ``t_ns``, ``u_applied``, ``saturated``, ``true_kc()``, ``step(u, dt_ns)``,
``reset()``), so the offline loop, the sensor model and the plant node take it unchanged.
One step of ``dt`` seconds is ``substeps`` calls of ``mj_step`` with
``opt.timestep = dt / substeps`` and the command ``u`` (saturated to ``effort_limit``)
held (zero-order hold):

* on a joint driven by a plain motor actuator (``<motor joint=...>``) as its control,
  ``ctrl = u / (gear gain)``, so the joint gets the generalised force ``u`` (N m, N);
  MuJoCo's own ``ctrlrange`` clamp then applies and ``u_applied`` reports what it let
  through;
* on any other selected joint, as the generalised force ``qfrc_applied``.

``x`` and ``v`` are the selected joints' ``qpos`` and ``qvel``; the true friction level
(``true_kc``) is each joint's ``frictionloss``.  MuJoCo's dry friction is a soft
constraint: below frictionloss a joint creeps (``noslip_iterations`` > 0 stops that), and
a slow joint feels less than frictionloss (``friction_timeconst`` narrows that zone); see
docs/MUJOCO.md.  The model's gravity, damping, springs and contacts act as written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from adaptive_friction_ros.core.mujoco_model import import_mujoco, JointMap, load_model
from adaptive_friction_ros.core.signs import saturate
from adaptive_friction_ros.core.timebase import seconds

__all__ = ['MujocoPlant', 'make_mujoco_plant']


class MujocoPlant:
    """The joints ``joints`` of the MJCF at ``model_file``, stepped by MuJoCo."""

    def __init__(self, *, model_file: str | Path, joints: Sequence[str],
                 effort_limit: Sequence[float], x0: Sequence[float], v0: Sequence[float],
                 substeps: int = 10, noslip_iterations: int = -1,
                 friction_timeconst: float = 0.0) -> None:
        self._mj = import_mujoco()
        self.model = load_model(model_file)
        if noslip_iterations >= 0:
            self.model.opt.noslip_iterations = int(noslip_iterations)
        self.data = self._mj.MjData(self.model)
        self.joints = JointMap(self.model, joints, path=model_file)
        self.n = self.joints.n
        if friction_timeconst > 0.0:
            for dof in self.joints.dofs:
                self.model.dof_solref[dof] = (float(friction_timeconst), 1.0)
        self.effort_limit = [float(e) for e in effort_limit]
        self.substeps = int(substeps)
        self._x0, self._v0 = [float(a) for a in x0], [float(b) for b in v0]
        self._kc = self.joints.frictionloss(self.model)
        # per joint: (actuator, force per unit ctrl) or (-1, dof) for qfrc_applied
        self._drive = [motor if motor is not None else (-1, float(dof))
                       for motor, dof in zip(self.joints.motors, self.joints.dofs)]
        self.reset()

    # -- state -----------------------------------------------------------------------------
    @property
    def x(self) -> list[float]:
        """Positions of the selected joints (m or rad)."""
        return self._x

    @x.setter
    def x(self, values: Sequence[float]) -> None:
        for adr, value in zip(self.joints.qpos, values):
            self.data.qpos[adr] = float(value)
        self._x = [float(a) for a in values]

    @property
    def v(self) -> list[float]:
        """Velocities of the selected joints (m/s or rad/s)."""
        return self._v

    @v.setter
    def v(self, values: Sequence[float]) -> None:
        for dof, value in zip(self.joints.dofs, values):
            self.data.qvel[dof] = float(value)
        self._v = [float(a) for a in values]

    def reset(self) -> None:
        """Return to the initial state at t = 0 (the model's other joints at qpos0)."""
        self._mj.mj_resetData(self.model, self.data)
        self.x, self.v = self._x0, self._v0
        self._mj.mj_forward(self.model, self.data)
        self.t_ns = 0
        self.u_applied = [0.0] * self.n
        self.saturated = False

    def true_kc(self) -> list[float]:
        """Return every joint's dry friction level: the MJCF's ``frictionloss`` (N, N m)."""
        return list(self._kc)

    # -- stepping --------------------------------------------------------------------------
    def step(self, u: Sequence[float], dt_ns: int) -> None:
        """Advance ``dt_ns`` nanoseconds with the command ``u`` held (``substeps`` mj_step)."""
        applied = [float(c) for c in u]
        self.saturated = saturate(applied, self.effort_limit)
        d = self.data
        for (actuator, scale), value in zip(self._drive, applied):
            if actuator >= 0:
                d.ctrl[actuator] = value / scale
            else:
                d.qfrc_applied[int(scale)] = value
        if dt_ns > 0:
            self.model.opt.timestep = seconds(dt_ns) / self.substeps
            step, m = self._mj.mj_step, self.model
            for _ in range(self.substeps):
                step(m, d)
        self.t_ns += dt_ns
        gears = self.model.actuator_gear
        self.u_applied = [float(d.actuator_force[a] * gears[a][0]) if a >= 0 else applied[i]
                          for i, (a, _) in enumerate(self._drive)]
        self._x = [float(d.qpos[a]) for a in self.joints.qpos]
        self._v = [float(d.qvel[a]) for a in self.joints.dofs]


def make_mujoco_plant(params: Mapping[str, Any]) -> MujocoPlant:
    """Build a :class:`MujocoPlant` from a validated ``plant`` section (backend mujoco)."""
    return MujocoPlant(model_file=params['model_file'], joints=params['joints'],
                       effort_limit=params['effort_limit'], x0=params['initial_position'],
                       v0=params['initial_velocity'], substeps=params['substeps'],
                       noslip_iterations=params['noslip_iterations'],
                       friction_timeconst=params['friction_timeconst'])
