"""
The shipped MuJoCo scenarios: khat within 5 % of each joint's MJCF frictionloss.

The expected friction is read from the MJCF files here with an XML parser (not through
MuJoCo or the plant); the native plant's settling times are the comparison the issue asks
for (docs/MUJOCO.md has the numbers).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import simulate
from afr_testing import REPO_ROOT
import numpy as np
import pytest

MODELS = REPO_ROOT / 'config' / 'models'


def _frictionloss(model: str, joints: list[str]) -> list[float]:
    found = {j.get('name'): float(j.get('frictionloss', '0'))
             for j in ET.parse(MODELS / model).getroot().iter('joint')}
    return [found[name] for name in joints]


def _run(name: str, duration: float, sets=()):
    trace = simulate(load_scenario(name, sets, duration=duration))
    return trace, compute_metrics(trace, source='offline', mode='offline')


def test_the_plant_publishes_the_mjcf_friction_as_truth():
    trace, _ = _run('arm3_mujoco', 0.01)
    assert trace.kc[-1].tolist() == _frictionloss('arm3.xml', trace.joints)


def test_slider_khat_within_5_percent_and_as_fast_as_native():
    trace, metrics = _run('fig3a_mujoco', 10.0)
    kc = _frictionloss('slider.xml', ['joint1'])[0]
    assert kc == 50.0
    late = trace.t >= 1.0
    assert np.max(np.abs(trace.khat[late, 0] - kc)) <= 0.05 * kc
    _, native = _run('fig3a', 10.0)
    assert metrics['khat_settling_time_s'][0] <= 1.5 * native['khat_settling_time_s'][0]


@pytest.mark.slow
def test_two_link_khat_within_5_percent_of_frictionloss():
    trace, metrics = _run('fig5_mujoco', 30.0)
    kc = _frictionloss('two_link.xml', trace.joints)
    assert kc == [500.0, 100.0]
    assert all(t is not None and t < 25.0 for t in metrics['khat_settling_time_s'])
    late = trace.t >= 25.0
    for j in range(2):
        assert np.max(np.abs(trace.khat[late, j] - kc[j])) <= 0.05 * kc[j]


def test_larger_arm_every_joint_within_5_percent_within_5_s():
    trace, metrics = _run('arm3_mujoco', 8.0)
    kc = _frictionloss('arm3.xml', trace.joints)
    assert len(kc) == 3
    settled = metrics['khat_settling_time_s']
    assert all(t is not None and t <= 5.0 for t in settled), settled
    late = trace.t >= 5.0
    for j in range(3):
        assert np.max(np.abs(trace.khat[late, j] - kc[j])) <= 0.05 * kc[j]
    # and the compensation is what tracks: the uncompensated run is far worse on every joint
    _, bare = _run('arm3_mujoco', 8.0, ['controller.compensate=false'])
    for j in range(3):
        assert metrics['rms_error_second_half'][j] < 0.1 * bare['rms_error_second_half'][j]


def test_model_source_mujoco_runs_the_native_arm_like_the_analytic_model():
    """fig5 on the native plant, its laws' M and V + G from the MJCF or from eqs. 31-33."""
    mjcf = ['estimator.model_source=mujoco', 'estimator.model_file=models/two_link.xml',
            'controller.model_source=mujoco', 'controller.model_file=models/two_link.xml']
    analytic, _ = _run('fig5', 2.0)
    from_mjcf, _ = _run('fig5', 2.0, mjcf)
    assert from_mjcf.meta['controller'] == analytic.meta['controller']
    assert np.max(np.abs(from_mjcf.khat - analytic.khat)) <= 1e-6 * 500.0
    assert np.max(np.abs(from_mjcf.u - analytic.u)) <= 1e-6 * np.max(np.abs(analytic.u))
