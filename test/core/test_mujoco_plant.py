"""
The MuJoCo plant backend: Newton's law on the slider, the native arm, creep and its remedy.

Expected values come from outside the code under test: the slider's velocity after a step
from a = (u - frictionloss) / m; the arm's from the native plant (sim_plant.models, exact
stiction, its own integrator) while both joints slide fast, where MuJoCo's friction is
exactly frictionloss.  Without MuJoCo installed the package still runs (a subprocess with
the import blocked).
"""

from __future__ import annotations

import subprocess
import sys

from adaptive_friction_ros.core.scenarios import load_scenario
from adaptive_friction_ros.simulator import build_closed_loop
from afr_testing import REPO_ROOT
import numpy as np
import pytest
from sim_plant.models import make_plant
from sim_plant.mujoco_plant import MujocoPlant

MODELS = REPO_ROOT / 'config' / 'models'
MS = 1_000_000


def _slider(**options) -> MujocoPlant:
    return MujocoPlant(model_file=MODELS / 'slider.xml', joints=['joint1'], effort_limit=[0.0],
                       x0=[0.0], v0=[0.0], **options)


@pytest.mark.parametrize('u', [60.0, -75.0, 200.0])
def test_slider_above_frictionloss_follows_newton(u):
    plant = _slider()
    for k in range(1, 6):
        plant.step([u], MS)
        # a = (u - 50 sgn u) / 1 kg held from rest; v = a t
        assert plant.v[0] == pytest.approx((u - 50.0 * np.sign(u)) * k * 1e-3, rel=1e-9)
    assert plant.u_applied == [u] and plant.true_kc() == [50.0] and plant.t_ns == 5 * MS


def test_slider_creeps_below_frictionloss_unless_noslip():
    soft, hard = _slider(), _slider(noslip_iterations=10)
    for _ in range(1000):
        soft.step([40.0], MS)
        hard.step([40.0], MS)
    assert 0.02 < soft.v[0] < 0.08      # MuJoCo's soft dry friction: about 0.04 m/s
    assert abs(hard.v[0]) < 1e-12 and abs(hard.x[0]) < 1e-12


def test_a_tight_friction_constraint_stops_the_slider_like_coulomb():
    # from 0.05 m/s with no force, Coulomb friction 50 N stops 1 kg in exactly 1 ms
    soft = _slider(noslip_iterations=10)
    tight = _slider(noslip_iterations=10, friction_timeconst=2e-4)
    for plant in (soft, tight):
        plant.v = [0.05]
        plant.step([0.0], MS)
    assert soft.v[0] > 0.04                 # the MJCF's 0.02 s: friction about 5 N here
    assert abs(tight.v[0]) < 1e-9


def test_two_link_arm_steps_like_the_native_plant_while_sliding():
    scenario = load_scenario('fig5_mujoco')
    native = make_plant(load_scenario('fig5').params['plant'])
    mj = make_plant(scenario.params['plant'])
    rng = np.random.default_rng(3)
    for _ in range(20):
        th = rng.uniform(-np.pi, np.pi, 2).tolist()
        w = (rng.choice([-1.0, 1.0], 2) * rng.uniform(3.0, 8.0, 2)).tolist()
        u = rng.uniform(-800.0, 800.0, 2).tolist()
        for plant in (native, mj):
            plant.x, plant.v = list(th), list(w)
            plant.step(u, MS)
        dv_native = np.array(native.v) - w
        assert np.allclose(np.array(mj.v) - w, dv_native, rtol=2e-3, atol=2e-4)
        # MuJoCo's semi-implicit Euler at h = 0.1 ms: position error about |a| h dt / 2
        bound = 0.5 * np.abs(dv_native / 1e-3) * 1e-4 * 1e-3 * 1.5 + 1e-9
        assert np.all(np.abs(np.array(mj.x) - native.x) <= bound)
    assert mj.true_kc() == [500.0, 100.0]


def test_joints_without_a_motor_take_the_generalised_force(tmp_path):
    text = (MODELS / 'slider.xml').read_text()
    bare = tmp_path / 'bare.xml'
    bare.write_text(text.split('<actuator>')[0] + '</mujoco>\n')
    driven = _slider()
    plain = MujocoPlant(model_file=bare, joints=['joint1'], effort_limit=[70.0], x0=[0.0],
                        v0=[0.0])
    assert plain.joints.motors == [None]
    driven.step([70.0], MS)
    plain.step([90.0], MS)              # saturated to 70 first
    assert plain.saturated and plain.u_applied == [70.0]
    assert plain.v == pytest.approx(driven.v, rel=1e-12)


def test_reset_and_state_setters():
    plant = _slider()
    plant.step([80.0], MS)
    plant.reset()
    assert plant.x == [0.0] and plant.v == [0.0] and plant.t_ns == 0
    assert plant.u_applied == [0.0]


def test_the_closed_loop_takes_the_mujoco_plant():
    loop = build_closed_loop(load_scenario('fig3a_mujoco', duration=0.5))
    assert isinstance(loop.plant, MujocoPlant)
    trace = loop.run(500)
    assert trace.kc[-1, 0] == 50.0 and abs(trace.khat[-1, 0] - 50.0) < 2.5


BLOCKED = ("import sys; sys.modules['mujoco'] = None; "
           'from adaptive_friction_ros.cli.simulate import main; ')


@pytest.mark.parametrize('scenario, code', [('fig3a', 0), ('fig3a_mujoco', 2),
                                            ('fig5_mujoco', 2)])
def test_without_mujoco_native_runs_and_mujoco_is_a_one_line_error(tmp_path, scenario, code):
    args = ['--scenario', scenario, '--duration', '0.05', '--no-plots', '--quiet', '--out',
            str(tmp_path)]
    run = subprocess.run([sys.executable, '-c', BLOCKED + f'sys.exit(main({args!r}))'],
                         capture_output=True, text=True, cwd=REPO_ROOT, timeout=120)
    assert run.returncode == code, run.stderr
    if code:
        lines = run.stderr.strip().splitlines()
        assert len(lines) == 1 and 'MuJoCo is not installed: pip install mujoco' in lines[0]
