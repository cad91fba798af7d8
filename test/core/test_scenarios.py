"""Scenario files and the paper's claims at 1 ms and at 1e-4 s (issue 2 "Must show")."""

from __future__ import annotations

import math
from pathlib import Path

from adaptive_friction_ros.core.scenarios import (
    list_scenarios, load_scenario, REQUIRED, ScenarioError)
import pytest
import scenario_claims as sc
import yaml

DESIGN_NAMES = ['fig2_nocomp', 'fig2_nofriction', 'fig3a', 'fig3c', 'fig3e', 'fig4a', 'fig4c',
                'fig4e', 'fig5', 'fig5_nocomp', 'fig5_fast', 'fig6', 'fig6_gradient', 'fig8',
                'fig8_gradient']


# -- loading -------------------------------------------------------------------------------

def test_every_design_scenario_exists_and_loads():
    assert set(DESIGN_NAMES) <= set(list_scenarios())
    for name in DESIGN_NAMES:
        s = load_scenario(name)
        assert s.name == name and s.dt_ns == 1_000_000 and s.description
        assert s.steps == int(round(s.duration * 1000))
        for section in ('plant', 'reference', 'estimator', 'controller'):
            assert s.params[section]['joints'] == s.joints


def test_scenarios_state_the_paper_parameters():
    p = load_scenario('fig3e').params
    assert p['plant']['kc'] == [500.0] and p['reference']['amplitude'] == [1.0]
    assert (p['estimator']['shape'], p['estimator']['k'], p['estimator']['mu']) == \
        (['exponential'], [135.0], [1.0])
    assert (p['controller']['g1'], p['controller']['g2']) == ([200.0], [20.0])
    p = load_scenario('fig4c').params
    assert (p['estimator']['shape'], p['estimator']['k'], p['estimator']['mu']) == \
        (['power'], [10.0], [2.0])
    assert p['plant']['kc'] == [50.0] and p['reference']['amplitude'] == [0.1]
    p = load_scenario('fig5').params
    assert p['estimator']['k'] == [10.0, 100.0] and p['estimator']['coupled']
    assert p['plant']['kc'] == [500.0, 100.0] and p['controller']['kp'] == [200.0, 200.0]
    assert load_scenario('fig5_fast').params['estimator']['k'][0] == 150.0
    p = load_scenario('fig6').params
    assert (p['estimator']['gain_P'], p['estimator']['period_T']) == (100.0, 2.0)
    assert load_scenario('fig6').duration == 30.0 and load_scenario('fig8').duration == 30.0


def test_overrides_dt_and_duration():
    s = load_scenario('fig3a', ['estimator.k=100', 'estimator.shape=power'], dt=1e-4,
                      duration=2.5)
    assert s.params['estimator']['k'] == [100.0]
    assert s.params['estimator']['shape'] == ['power']
    assert s.dt_ns == 100_000 and s.steps == 25_000
    for section in ('plant', 'reference', 'estimator', 'controller'):
        assert s.params[section]['rate_hz'] == pytest.approx(1e4)


def _node_name(key: str) -> str:
    """Return the node a params-file key addresses: plant, /plant and /**/plant are plant."""
    return key.rsplit('/', 1)[-1] if key.startswith('/') and key != '/**' else key


def _copy(tmp_path: Path, name: str, edit) -> Path:
    # the edits address sections by node name, whichever form the file uses
    data = {_node_name(k): v for k, v in
            yaml.safe_load(load_scenario(name).path.read_text()).items()}
    edit(data)
    path = tmp_path / f'{name}_edited.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize('edit,key', [
    (lambda d: d['estimator']['ros__parameters'].pop('k'), 'estimator.k: missing'),
    (lambda d: d['controller']['ros__parameters'].pop('g2'), 'controller.g2: missing'),
    (lambda d: d['plant']['ros__parameters'].pop('kc'), 'plant.kc: missing'),
    (lambda d: d['estimator']['ros__parameters'].update(k=[-135.0]), 'estimator.k[0]'),
    (lambda d: d['controller']['ros__parameters'].update(g1=[-200.0]), 'controller.g1[0]'),
    (lambda d: d['estimator']['ros__parameters'].update(shape=['cubic']),
     'estimator.shape[0]'),
    (lambda d: d['estimator']['ros__parameters'].update(mu=[math.nan]), 'estimator.mu[0]'),
    (lambda d: d['plant']['ros__parameters'].update(mass=math.nan), 'plant.mass'),
    (lambda d: d['plant']['ros__parameters'].update(rate_hz=500.0), 'rate_hz differs'),
    (lambda d: d['reference']['ros__parameters'].update(joints=['other']), 'reference.joints'),
    (lambda d: d.update(robot={'ros__parameters': {}}), 'unknown section'),
])
def test_bad_scenario_files_give_one_line_errors(tmp_path, edit, key):
    path = _copy(tmp_path, 'fig3a', edit)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert key in message and '\n' not in message


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ScenarioError) as info:
        load_scenario('fig99')
    assert "unknown scenario 'fig99'" in str(info.value)
    for name in DESIGN_NAMES:
        assert name in str(info.value)


def test_required_gains_of_the_law_in_use():
    assert REQUIRED['estimator']['lyapunov'] == ('shape', 'k', 'mu')
    s = load_scenario('fig3a', ['estimator.law=fixed', 'controller.compensate=false'])
    assert s.params['estimator']['law'] == 'fixed'


def test_extra_params_files_are_layered(tmp_path):
    extra = tmp_path / 'extra.yaml'
    extra.write_text(yaml.safe_dump({'estimator': {'ros__parameters': {'k': [77.0]}},
                                     'launcher': {'ros__parameters': {'duration': 3.0}}}))
    s = load_scenario('fig3a', extra_files=[extra])
    assert s.params['estimator']['k'] == [77.0] and s.duration == 3.0


def test_bad_dt_and_duration():
    for dt in (0.0, -1e-3, math.nan, math.inf):
        with pytest.raises(ScenarioError, match='dt'):
            load_scenario('fig3a', dt=dt)
    with pytest.raises(ScenarioError, match='duration'):
        load_scenario('fig3a', duration=-1.0)


# -- the paper's claims --------------------------------------------------------------------

@pytest.mark.parametrize('claim', sorted(sc.CLAIMS))
def test_claim_at_1ms(claim):
    values, ok = sc.CLAIMS[claim](sc.DT_DEFAULT)
    assert ok, f'{claim} at dt = 1 ms: {values}'


@pytest.mark.slow
@pytest.mark.parametrize('claim', sorted(sc.CLAIMS))
def test_claim_at_1e4_agrees_with_1ms(claim):
    fine, ok = sc.CLAIMS[claim](sc.DT_FINE)
    assert ok, f'{claim} at dt = 1e-4 s: {fine}'
    coarse, _ = sc.CLAIMS[claim](sc.DT_DEFAULT)
    # beyond the thresholds: settling times, steady-state errors and the arm's RMS errors
    # agree within 10 % (+ one 1 ms step); fig6/fig8 only need the thresholds (their RMS
    # error is at the discretisation floor, ~halved at the finer step)
    for key in ('t5', 'sse', 'rms_nocomp') + (('rms',) if claim == 'fig5' else ()):
        if key not in fine:
            continue
        a = fine[key] if isinstance(fine[key], list) else [fine[key]]
        b = coarse[key] if isinstance(coarse[key], list) else [coarse[key]]
        for x, y in zip(a, b):
            assert x == pytest.approx(y, rel=0.1, abs=1e-3 if key == 't5' else 1e-7), \
                f'{claim} {key}: {a} (1e-4) vs {b} (1e-3)'


# -- the section-4 laws need the sliding-surface controller's alpha, lambda and mass ------

def test_section4_scenarios_state_the_controllers_alpha():
    for name in ('fig6', 'fig6_gradient', 'fig8', 'fig8_gradient'):
        s = load_scenario(name)
        data = {_node_name(k): v for k, v in yaml.safe_load(s.path.read_text()).items()}
        raw = data['estimator']['ros__parameters']
        assert raw['alpha'] == 10.0, name            # stated in the file, not a default
        est, ctl = s.params['estimator'], s.params['controller']
        assert ctl['law'] == 'sliding_surface'
        assert (est['alpha'], est['lambda'], est['mass']) == \
            (ctl['alpha'], ctl['lambda'], ctl['mass'])


@pytest.mark.parametrize('name', ['fig6', 'fig8_gradient'])
@pytest.mark.parametrize('overrides,key', [
    (['estimator.alpha=12'], 'estimator.alpha: 12 differs from controller.alpha 10'),
    (['estimator.lambda=5'], 'estimator.lambda: 5 differs from controller.lambda 10'),
    (['estimator.mass=2'], 'estimator.mass: 2 differs from controller.mass 1'),
    (['controller.law=feedback_linearization', 'controller.g1=[200]', 'controller.g2=[20]'],
     'controller.law'),
])
def test_section4_laws_refuse_a_controller_they_do_not_match(name, overrides, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario(name, overrides)
    message = str(info.value)
    assert key in message and '\n' not in message
    # the Lyapunov law has no such coupling
    load_scenario('fig3a', ['estimator.alpha=12', 'estimator.lambda=5'])


def test_fig6_reaches_the_rms_error_of_a_correct_implementation():
    """EQUATIONS.md section 5: the periodic law on kc(t) reaches RMS e [15, 30] ~ 1.5e-4."""
    rms = sc.window_rms(sc.run('fig6')[0], 15.0, 30.0)[0]
    assert rms == pytest.approx(1.50e-4, rel=0.05)
