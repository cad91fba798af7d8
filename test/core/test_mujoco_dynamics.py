"""
M and V + G of the two-link arm from MuJoCo (its MJCF) against core/dynamics.py.

Two independent implementations: ``ArmDynamics`` is the paper's eqs. (31)-(33) written out
(and checked against them typed again in test_dynamics.py); MuJoCo computes the same
terms from the MJCF's bodies by its composite-rigid-body and recursive Newton-Euler
algorithms (``config/models/two_link.xml``: point masses at the link ends, gravity along
-y, hinges along z).  200 random states, 1e-6 relative.
"""

from __future__ import annotations

from adaptive_friction_ros.core.dynamics import ArmDynamics, make_dynamics
from adaptive_friction_ros.core.mujoco_dynamics import MujocoDynamics
from adaptive_friction_ros.core.mujoco_model import (JointMap, load_model, MujocoModelError,
                                                     resolve_model_file)
from afr_testing import REPO_ROOT
import numpy as np
import pytest

TWO_LINK = REPO_ROOT / 'config' / 'models' / 'two_link.xml'
RELATIVE = 1e-6


def _states(seed: int, n: int = 200):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-6.0, 6.0, 2)


def test_two_link_mjcf_terms_equal_the_analytic_arm():
    arm = ArmDynamics(masses=[2.0, 1.0], lengths=[2.0, 1.0], gravity=9.81)
    mj = MujocoDynamics(model_file=TWO_LINK, joints=['joint1', 'joint2'])
    worst_m = worst_b = 0.0
    for th, w in _states(7):
        m_ref, b_ref = np.array(arm.inertia(th)), np.array(arm.bias(th, w))
        m_mj, b_mj = np.array(mj.inertia(th)), np.array(mj.bias(th, w))
        worst_m = max(worst_m, np.max(np.abs(m_mj - m_ref)) / np.max(np.abs(m_ref)))
        worst_b = max(worst_b, np.max(np.abs(b_mj - b_ref)) / max(np.max(np.abs(b_ref)), 1.0))
        inv = np.array(mj.inverse_inertia(th))
        assert np.allclose(inv @ m_ref, np.eye(2), rtol=0.0, atol=1e-6)
    assert worst_m <= RELATIVE, worst_m
    assert worst_b <= RELATIVE, worst_b


def test_joints_are_taken_in_the_scenarios_order():
    mj = MujocoDynamics(model_file=TWO_LINK, joints=['joint2', 'joint1'])
    arm = ArmDynamics(masses=[2.0, 1.0], lengths=[2.0, 1.0], gravity=9.81)
    th, w = np.array([0.3, -1.1]), np.array([0.7, 2.0])
    m_ref = np.array(arm.inertia(th))[::-1, ::-1]
    assert np.allclose(mj.inertia(th[::-1]), m_ref, rtol=1e-9, atol=1e-9)
    assert np.allclose(mj.bias(th[::-1], w[::-1]), np.array(arm.bias(th, w))[::-1],
                       rtol=1e-9, atol=1e-9)


def test_model_source_mujoco_is_what_make_dynamics_builds():
    params = {'model_source': 'mujoco', 'model_file': str(TWO_LINK),
              'joints': ['joint1', 'joint2'], 'model': 'single_mass', 'mass': 1.0}
    dyn = make_dynamics(params, 2)
    assert isinstance(dyn, MujocoDynamics) and dyn.n == 2
    # gravity only at rest, links along x: G1 = (m1 + m2) l1 g + m2 l2 g, G2 = m2 l2 g
    assert dyn.bias([0.0, 0.0], [0.0, 0.0]) == pytest.approx([3 * 2 * 9.81 + 9.81, 9.81])


def test_the_joint_map_reads_friction_and_motors():
    model = load_model(TWO_LINK)
    joints = JointMap(model, ['joint2', 'joint1'])
    assert joints.frictionloss(model) == [100.0, 500.0]
    assert [m[1] for m in joints.motors] == [1.0, 1.0]


def test_an_unknown_joint_or_file_is_a_one_line_error(tmp_path):
    with pytest.raises(MujocoModelError, match="'elbow' is not a joint") as info:
        MujocoDynamics(model_file=TWO_LINK, joints=['joint1', 'elbow'])
    assert '\n' not in str(info.value) and 'joint1, joint2' in str(info.value)
    with pytest.raises(MujocoModelError, match='no such MJCF file'):
        resolve_model_file('models/none.xml', base=tmp_path)
    bad = tmp_path / 'bad.xml'
    bad.write_text('<mujoco><worldbody><body></mujoco>')
    with pytest.raises(MujocoModelError) as info:
        load_model(bad)
    assert '\n' not in str(info.value)


def test_model_files_resolve_against_the_package_config():
    assert resolve_model_file('models/two_link.xml') == TWO_LINK.resolve()
