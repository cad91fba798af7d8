r"""
Rigid-body terms M(theta) and V + G from an MJCF model, for the model-based laws.

``model_source: mujoco`` gives the estimator (coupled Lyapunov form) and the controller
(computed torque) :math:`M(\theta)` and :math:`V(\theta, \dot\theta) + G(\theta)` of any
serial robot from its MJCF, for the joints the scenario selects, in its order:

* ``M`` is the selected rows and columns of MuJoCo's joint-space inertia
  (``mj_crb``, then ``mj_fullM``), kg m^2 (kg for a slide joint), armature included;
* ``V + G`` is ``qfrc_bias`` of the selected dofs (``mj_rne`` without acceleration:
  Coriolis, centrifugal and gravity torques), N m (N).

The model's other joints are held at their reference position ``qpos0`` and at rest.  Dry
friction, damping and springs are not part of these terms (the friction is what is
estimated).  :class:`~adaptive_friction_ros.core.dynamics.ArmDynamics` is the same
two-link arm written out, and the two agree (test/core/test_mujoco_dynamics.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from adaptive_friction_ros.core.mujoco_model import import_mujoco, JointMap, load_model
import numpy as np

__all__ = ['MujocoDynamics']


class MujocoDynamics:
    """M, M^-1 and V + G of the joints ``joints`` of the MJCF at ``model_file``."""

    def __init__(self, *, model_file: str | Path, joints: Sequence[str]) -> None:
        self._mj = import_mujoco()
        self.model = load_model(model_file)
        self.data = self._mj.MjData(self.model)
        self.joints = JointMap(self.model, joints, path=model_file)
        self.n = self.joints.n
        self._qpos = np.array(self.joints.qpos)
        self._dofs = np.array(self.joints.dofs)
        self._block = np.ix_(self._dofs, self._dofs)
        self._full = np.zeros((self.model.nv, self.model.nv))
        self._bias = np.zeros(self.model.nv)
        self._th: tuple[float, ...] | None = None
        self._mass = np.zeros((self.n, self.n))

    def _at(self, th: Sequence[float]) -> None:
        """Set the position and compute the position terms (once per distinct position)."""
        key = tuple(float(a) for a in th)
        if key == self._th:
            return
        mj, m, d = self._mj, self.model, self.data
        d.qpos[self._qpos] = key
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_crb(m, d)
        mj.mj_fullM(m, d, self._full)
        self._mass = self._full[self._block]
        self._th = key

    def inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return the mass matrix M(theta) of the selected joints (nested lists)."""
        self._at(th)
        return self._mass.tolist()

    def inverse_inertia(self, th: Sequence[float]) -> list[list[float]]:
        """Return M(theta)^-1 of the selected joints (the model's others held)."""
        self._at(th)
        return np.linalg.inv(self._mass).tolist()

    def bias(self, th: Sequence[float], w: Sequence[float]) -> list[float]:
        """Return V(theta, w) + G(theta) of the selected joints, N m (N)."""
        self._at(th)
        mj, m, d = self._mj, self.model, self.data
        d.qvel[:] = 0.0
        d.qvel[self._dofs] = [float(a) for a in w]
        mj.mj_comVel(m, d)
        mj.mj_rne(m, d, 0, self._bias)
        return self._bias[self._dofs].tolist()
