"""Loading scenario files (core.scenarios) on small hand-written files: defaults and errors."""

from __future__ import annotations

import copy
import os
from pathlib import Path
import re

from adaptive_friction_ros.core import scenario_files
from adaptive_friction_ros.core.scenarios import (
    list_scenarios, load_scenario, Scenario, scenario_dirs, scenario_file, ScenarioError)
import pytest
import yaml

SECTIONS = ('plant', 'reference', 'estimator', 'controller')
KNOWN = ('known: launcher, plant, reference, estimator, controller, recorder (also as /NAME or '
         '/**/NAME)')
SOURCE_DIR = Path(__file__).resolve().parents[2] / 'config' / 'scenarios'

# the smallest scenario: the gains its laws (lyapunov, feedback_linearization) require
BASE = {
    'launcher': {'ros__parameters': {'description': 'hand-built', 'duration': 2.0}},
    'plant': {'ros__parameters': {'kc': [50.0]}},
    'estimator': {'ros__parameters': {'shape': ['power'], 'k': [10.0], 'mu': [2.0]}},
    'controller': {'ros__parameters': {'g1': [200.0], 'g2': [20.0]}},
}
# the section-4 laws with the sliding-surface controller
SLIDING = {'law': 'sliding_surface', 'alpha': 10.0, 'lambda': 10.0}
SECTION4 = {'periodic': {'period_T': 2.0, 'gain_P': 100.0}, 'state_periodic': {'gain_P': 100.0},
            'gradient': {'gradient_gain': 100.0}}


def _data(**sections) -> dict:
    """Return BASE with the ros__parameters of ``sections`` updated (None: left out)."""
    data = copy.deepcopy(BASE)
    for name, values in sections.items():
        if values is None:
            data.pop(name, None)
        else:
            data.setdefault(name, {'ros__parameters': {}})['ros__parameters'].update(values)
    return data


def _write(tmp_path: Path, data, name: str = 'hand.yaml') -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _load(tmp_path: Path, data=None, *args, **kwargs) -> Scenario:
    return load_scenario(_write(tmp_path, _data() if data is None else data), *args, **kwargs)


def _refused(tmp_path: Path, data, message: str, *args, **kwargs) -> None:
    """Check that loading ``data`` fails with exactly ``message``."""
    with pytest.raises(ScenarioError, match=f'^{re.escape(message)}$'):
        _load(tmp_path, data, *args, **kwargs)


# -- Scenario --------------------------------------------------------------------------------

def test_scenario_step_and_step_count():
    s = Scenario(name='x', description='', duration=1e6, dt_ns=1_000_000,
                 params={'plant': {'joints': ['b', 'a']}, 'controller': {'joints': ['a', 'b']}})
    assert s.dt == 0.001 and s.steps == 1_000_000_000 and s.path is None
    # 2.9 steps round to 3
    assert Scenario('x', '', 0.0029, 1_000_000, {}).steps == 3
    assert s.joints == ['a', 'b']                  # the graph's order: the controller's
    s.joints.append('c')                           # a copy
    assert s.params['controller']['joints'] == ['a', 'b']


# -- defaults --------------------------------------------------------------------------------

def test_a_minimal_file_gets_the_defaults(tmp_path):
    path = _write(tmp_path, _data())
    s = load_scenario(path)
    assert (s.name, s.description, s.duration, s.path) == ('hand', 'hand-built', 2.0, path)
    assert s.dt_ns == 1_000_000 and s.steps == 2000 and s.joints == ['joint1']
    p = s.params
    assert list(p) == list(SECTIONS)               # launcher and recorder are not parameters
    for section in SECTIONS:
        assert p[section]['joints'] == ['joint1'] and p[section]['rate_hz'] == 1000.0
    assert p['plant']['kc'] == [50.0] and p['plant']['mass'] == 1.0
    assert p['reference']['shape'] == ['square'] and p['reference']['amplitude'] == [1.0]
    assert p['estimator']['law'] == 'lyapunov'
    assert (p['estimator']['shape'], p['estimator']['k'], p['estimator']['mu']) == \
        (['power'], [10.0], [2.0])
    assert p['controller']['law'] == 'feedback_linearization'
    assert p['estimator']['effort_limit'] == [0.0] and p['controller']['effort_limit'] == [0.0]


def test_the_launcher_section_is_optional(tmp_path):
    s = _load(tmp_path, _data(launcher=None))
    assert s.description == '' and s.duration == 10.0 and s.steps == 10_000
    s = _load(tmp_path, _data(launcher={'description': 123, 'duration': 3}))
    assert s.description == '123' and s.duration == 3.0 and isinstance(s.duration, float)


def test_the_estimator_takes_the_controllers_effort_limit(tmp_path):
    p = _load(tmp_path, _data(controller={'effort_limit': [30.0]})).params
    assert p['estimator']['effort_limit'] == [30.0] and p['controller']['effort_limit'] == [30.0]
    p = _load(tmp_path, _data(controller={'effort_limit': [30.0]},
                              estimator={'effort_limit': [10.0]})).params
    assert p['estimator']['effort_limit'] == [10.0] and p['controller']['effort_limit'] == [30.0]
    p = _load(tmp_path, _data(estimator={'effort_limit': [10.0]})).params
    assert p['estimator']['effort_limit'] == [10.0] and p['controller']['effort_limit'] == [0.0]


# -- joints ----------------------------------------------------------------------------------

def test_every_section_gets_the_plants_joints(tmp_path):
    s = _load(tmp_path, _data(plant={'joints': ['a', 'b']}))
    assert s.joints == ['a', 'b']
    for section in SECTIONS:
        assert s.params[section]['joints'] == ['a', 'b']
    assert s.params['plant']['kc'] == [50.0, 50.0]             # broadcast to both joints


def test_sections_share_the_graphs_joints_and_only_the_plant_may_reorder_them(tmp_path):
    # the graph's order is the controller's; other nodes must list it in that order
    _refused(tmp_path, _data(controller={'joints': ['a', 'b']},
                             reference={'joints': ['b', 'a']}),
             "hand.yaml: reference.joints: ['b', 'a'] differ from the graph's joints ['a', 'b']")
    _refused(tmp_path, _data(plant={'joints': ['joint1']}, controller={'joints': ['other']}),
             "hand.yaml: plant.joints: ['joint1'] must be the joints ['other'] of the other "
             'nodes, in any order')
    _refused(tmp_path, _data(plant={'joints': ['a', 'a']}),
             'hand.yaml: plant.joints: joint names must be unique')
    # the plant in another order: its commands come in the controller's
    scn = _load(tmp_path, _data(plant={'joints': ['b', 'a']}, controller={'joints': ['a', 'b']}))
    assert scn.joints == ['a', 'b'] and scn.params['plant']['joints'] == ['b', 'a']
    assert scn.params['plant']['command_joints'] == ['a', 'b']
    assert scn.params['estimator']['joints'] == scn.params['reference']['joints'] == ['a', 'b']


def test_section_rules_are_applied(tmp_path):
    _refused(tmp_path, _data(plant={'model': 'two_link'}),
             'hand.yaml: plant.model: two_link needs exactly 2 joints, got 1')
    _refused(tmp_path, _data(estimator={'law': 'state_periodic', 'gain_P': 100.0,
                                        'position_period': 0.0, 'position_max': -2.0}),
             'hand.yaml: estimator.position_max: -2 must be above position_min -2')


# -- files and names -------------------------------------------------------------------------

def test_a_scenario_is_a_name_or_a_path(tmp_path, monkeypatch):
    monkeypatch.setenv('AFR_SCENARIO_DIR', str(tmp_path))
    _write(tmp_path, _data(), 'mine.yaml')
    s = load_scenario('mine')
    assert s.name == 'mine' and s.path == tmp_path / 'mine.yaml'
    s = load_scenario(_write(tmp_path, _data(), 'other.yml'))
    assert s.name == 'other'
    bare = _write(tmp_path, _data(), 'bare')                 # a path: it holds a separator
    assert load_scenario(str(bare)).name == 'bare'
    monkeypatch.chdir(tmp_path)
    assert load_scenario('other.yml').name == 'other'         # relative paths
    assert load_scenario('mine.yaml').path == Path('mine.yaml')
    for text in (str(tmp_path / 'gone.yaml'), 'gone.yaml', 'gone.yml', str(tmp_path / 'gone')):
        with pytest.raises(ScenarioError, match=f'^{re.escape(text)}: no such scenario file$'):
            load_scenario(text)
    (tmp_path / 'dir.yaml').mkdir()
    with pytest.raises(ScenarioError, match='dir.yaml: no such scenario file$'):
        load_scenario(tmp_path / 'dir.yaml')


def test_unreadable_files_give_one_line(tmp_path, monkeypatch):
    path = _write(tmp_path, 'plant: [1, 2\n')
    with pytest.raises(ScenarioError,
                       match=f'^{re.escape(str(path))}: cannot read: while parsing a flow '
                             'sequence$'):
        load_scenario(path)
    for text in ('[1, 2]\n', '', 'just text\n'):
        path = _write(tmp_path, text)
        with pytest.raises(ScenarioError, match=f'^{re.escape(str(path))}: expected a mapping '
                                                'of node sections$'):
            load_scenario(path)
    path = _write(tmp_path, _data())
    for error, first in ((OSError(5, 'Input/output error'), '[Errno 5] Input/output error'),
                         (OSError(), 'OSError')):
        def read_text(self, *args, error=error, **kwargs):
            raise error
        monkeypatch.setattr(Path, 'read_text', read_text)
        with pytest.raises(ScenarioError, match=f'^{re.escape(str(path))}: cannot read: '
                                                f'{re.escape(first)}$'):
            load_scenario(path)


# -- sections --------------------------------------------------------------------------------

def test_a_node_is_named_plainly_with_a_slash_or_any_namespace(tmp_path):
    data = {'/plant': BASE['plant'], '/**/estimator': BASE['estimator'],
            'controller': BASE['controller'], '/**/launcher': BASE['launcher']}
    s = _load(tmp_path, data)
    assert s.params['plant']['kc'] == [50.0] and s.params['estimator']['k'] == [10.0]
    assert s.duration == 2.0
    # /** applies to every node (the recorder too): keys every node has
    s = _load(tmp_path, _data(**{'/**': {'executor': 'single'}}))
    for section in SECTIONS:
        assert s.params[section]['executor'] == 'single'


def test_the_most_specific_node_key_wins(tmp_path):
    data = _data(controller=None)
    data.update({'/**': {'ros__parameters': {'executor': 'single'}},
                 '/**/controller': {'ros__parameters': {'g1': [1.0], 'g2': [2.0], 'kp': [3.0]}},
                 '/controller': {'ros__parameters': {'g1': [4.0], 'g2': [5.0]}},
                 'controller': {'ros__parameters': {'g1': [6.0]}}})
    ctl = _load(tmp_path, data).params['controller']
    assert (ctl['g1'], ctl['g2'], ctl['kp'], ctl['executor']) == ([6.0], [5.0], [3.0], 'single')
    data.pop('controller')
    ctl = _load(tmp_path, data).params['controller']
    assert (ctl['g1'], ctl['g2'], ctl['kp']) == ([4.0], [5.0], [3.0])


def test_unknown_sections_are_refused(tmp_path):
    path = _write(tmp_path, _data(robot={}, plant_={}, **{'/**/robot': {}}))
    with pytest.raises(ScenarioError, match=f'^{re.escape(str(path))}: unknown section\\(s\\) '
                                            f'/\\*\\*/robot, plant_, robot; {re.escape(KNOWN)}$'):
        load_scenario(path)


@pytest.mark.parametrize('node', [[1, 2], 'text', 5, {'ros__parameters': [1]},
                                  {'ros__parameters': 'k: 1'}, {'ros__parameters': None}])
def test_a_section_must_hold_ros_parameters(tmp_path, node):
    data = _data()
    data['/**/reference'] = node
    path = _write(tmp_path, data)
    message = f"{path}: section '/**/reference' must hold ros__parameters"
    with pytest.raises(ScenarioError, match=f'^{re.escape(message)}$'):
        load_scenario(path)


def test_empty_sections_are_no_parameters(tmp_path):
    data = _data()
    data['reference'] = None                     # "reference:" with nothing under it
    data['/reference'] = {}
    data['/**/reference'] = {'ros__parameters': {}}
    assert _load(tmp_path, data).params['reference']['shape'] == ['square']


def test_unknown_parameters_are_refused_naming_the_file(tmp_path):
    path = _write(tmp_path, _data(plant={'foo': 1.0}))
    with pytest.raises(ScenarioError, match=f'^{re.escape(str(path))}: plant.foo: unknown '
                                            'parameter; known: joints, command_joints, '
                                            'rate_hz, model, '):
        load_scenario(path)
    # a recorder section is checked for its names, its values are the recorder's
    path = _write(tmp_path, _data(recorder={'bogus': 1}))
    with pytest.raises(ScenarioError, match=f'^{re.escape(str(path))}: recorder.bogus: unknown '
                                            'parameter; known: mode, output, '):
        load_scenario(path)
    s = _load(tmp_path, _data(recorder={'output': 'bags/run', 'flush_interval': 'soon'},
                              launcher={'anything': 'goes'}))
    assert 'recorder' not in s.params and 'launcher' not in s.params


# -- the gains a law needs -------------------------------------------------------------------

LAW_GAINS = [
    ('estimator', 'lyapunov', {'shape': ['power'], 'k': [10.0], 'mu': [2.0]}),
    ('estimator', 'periodic', {'period_T': 2.0, 'gain_P': 100.0}),
    ('estimator', 'state_periodic', {'gain_P': 100.0}),
    ('estimator', 'gradient', {'gradient_gain': 100.0}),
    ('estimator', 'fixed', {'khat_initial': [5.0]}),
    ('controller', 'feedback_linearization', {'g1': [200.0], 'g2': [20.0]}),
    ('controller', 'sliding_surface', {'alpha': 10.0, 'lambda': 10.0}),
    ('controller', 'computed_torque', {'kp': [200.0], 'kv': [20.0]}),
]


@pytest.mark.parametrize('section,law,gains', LAW_GAINS)
def test_a_law_needs_its_gains_stated(tmp_path, section, law, gains):
    for missing in gains:
        data = copy.deepcopy(BASE)
        data[section]['ros__parameters'] = {'law': law, **{k: v for k, v in gains.items()
                                                           if k != missing}}
        _refused(tmp_path, data, f'hand.yaml: {section}.{missing}: missing (required by law '
                                 f'{law})')


def test_the_default_laws_need_their_gains(tmp_path):
    _refused(tmp_path, _data(estimator=None),
             'hand.yaml: estimator.shape: missing (required by law lyapunov)')
    data = _data()
    del data['estimator']['ros__parameters']['mu']
    _refused(tmp_path, data, 'hand.yaml: estimator.mu: missing (required by law lyapunov)')
    data = _data()
    del data['controller']['ros__parameters']['g2']
    _refused(tmp_path, data,
             'hand.yaml: controller.g2: missing (required by law feedback_linearization)')
    _refused(tmp_path, _data(plant=None), 'hand.yaml: plant.kc: missing (required)')


def test_a_gain_may_be_stated_in_a_further_file(tmp_path):
    data = _data()
    del data['estimator']['ros__parameters']['k']
    extra = _write(tmp_path, {'/**/estimator': {'ros__parameters': {'k': [7.0]}}}, 'extra.yaml')
    s = load_scenario(_write(tmp_path, data), extra_files=[extra])
    assert s.params['estimator']['k'] == [7.0]


def test_an_unknown_law_is_refused_as_a_value(tmp_path):
    _refused(tmp_path, _data(estimator={'law': 'bogus'}),
             "hand.yaml: estimator.law: 'bogus' is not one of lyapunov, periodic, "
             'state_periodic, gradient, fixed')
    _refused(tmp_path, _data(controller={'law': 'pid'}),
             "hand.yaml: controller.law: 'pid' is not one of feedback_linearization, "
             'sliding_surface, computed_torque')


# -- the section-4 laws and the sliding-surface controller -----------------------------------

@pytest.mark.parametrize('law', sorted(SECTION4))
def test_section4_laws_need_the_sliding_surface_controllers_gains(tmp_path, law):
    estimator = {'law': law, **SECTION4[law]}
    p = _load(tmp_path, _data(estimator=estimator, controller=SLIDING)).params
    assert p['estimator']['law'] == law and p['controller']['law'] == 'sliding_surface'
    _refused(tmp_path, _data(estimator=estimator),
             f'hand.yaml: controller.law: estimator law {law} needs sliding_surface (it learns '
             "in that law's direction s), got feedback_linearization")
    for key, value, stated in (('alpha', 12.0, '12'), ('lambda', 5.5, '5.5'), ('mass', 2.0, '2')):
        _refused(tmp_path, _data(estimator={**estimator, key: value}, controller=SLIDING),
                 f'hand.yaml: estimator.{key}: {stated} differs from controller.{key} '
                 f"{10 if key != 'mass' else 1}; the {law} law needs the controller's")
    # the same values in both sections are fine, whatever they are
    p = _load(tmp_path, _data(estimator={**estimator, 'alpha': 3.0, 'mass': 2.5},
                              controller={**SLIDING, 'alpha': 3.0, 'mass': 2.5})).params
    assert p['estimator']['alpha'] == p['controller']['alpha'] == 3.0


def test_other_laws_are_not_coupled_to_the_controller(tmp_path):
    p = _load(tmp_path, _data(estimator={'alpha': 12.0, 'mass': 3.0})).params
    assert p['estimator']['alpha'] == 12.0 and p['controller']['alpha'] == 10.0
    _load(tmp_path, _data(estimator={'law': 'fixed', 'khat_initial': [1.0]},
                          controller={**SLIDING, 'alpha': 4.0}))


# -- one step for the whole loop -------------------------------------------------------------

def test_every_node_must_run_at_one_rate(tmp_path):
    _refused(tmp_path, _data(reference={'rate_hz': 500.0}),
             "hand.yaml: rate_hz differs between nodes {'plant': 1000.0, 'controller': 1000.0, "
             "'estimator': 1000.0, 'reference': 500.0}; a closed-loop run needs one step")
    # rates whose periods round to the same nanosecond are one step; the plant's sets it
    s = _load(tmp_path, _data(plant={'rate_hz': 400.0},
                              reference={'rate_hz': 400.0000001}, estimator={'rate_hz': 400.0},
                              controller={'rate_hz': 400.0}))
    assert s.dt_ns == 2_500_000 and s.dt == 0.0025 and s.steps == 800


# -- overrides, dt and duration --------------------------------------------------------------

def test_overrides_set_any_loop_parameter(tmp_path):
    s = _load(tmp_path, None, ['reference.amplitude=[0.5]', 'plant.kc=80',
                               'controller.compensate=false'])
    assert s.params['reference']['amplitude'] == [0.5] and s.params['plant']['kc'] == [80.0]
    assert s.params['controller']['compensate'] is False
    with pytest.raises(ScenarioError, match=r': recorder\.output: not a parameter of a scenario; '
                                            'sections: plant, reference, estimator, '
                                            'controller$'):
        _load(tmp_path, None, ['recorder.output=bags'])


def test_errors_name_where_the_value_came_from(tmp_path):
    extra = _write(tmp_path, {'plant': {'ros__parameters': {'mass': -1.0}}}, 'extra.yaml')
    with pytest.raises(ScenarioError, match='^extra.yaml: plant.mass: -1 is below the range '
                                            r'\(0, 1e\+06\]$'):
        _load(tmp_path, None, extra_files=[extra])
    _refused(tmp_path, _data(plant={'kc': [-5.0]}),
             'hand.yaml: plant.kc[0]: -5 is below the range [0, 1e+06]')
    _refused(tmp_path, None, 'override: plant.kc[0]: -5 is below the range [0, 1e+06]',
             ['plant.kc=[-5]'])
    # a later override of a bad file value is the one named
    _refused(tmp_path, _data(plant={'kc': [-5.0]}),
             'override: plant.kc[0]: -7 is below the range [0, 1e+06]', ['plant.kc=[-7]'])
    _refused(tmp_path, None, 'override: estimator.k[0]: -1 is below the range (0, 1e+09]',
             ['estimator.k=-1'])
    # a malformed override of a key an override set before: that override is named
    _refused(tmp_path, None, 'override: plant.kc[0.5]: expected node.param=value, e.g. '
             'estimator.k=100', ['plant.kc=60', 'plant.kc[0.5]'])


def test_further_files_are_layered_in_order(tmp_path):
    one = _write(tmp_path, {'plant': {'ros__parameters': {'kc': [60.0], 'mass': 2.0}}},
                 'one.yaml')
    two = _write(tmp_path, {'/**/plant': {'ros__parameters': {'kc': [70.0]}},
                            'launcher': {'ros__parameters': {'duration': 4.0}}}, 'two.yaml')
    s = _load(tmp_path, None, ['plant.mass=3'], extra_files=[one, two])
    assert s.params['plant']['kc'] == [70.0] and s.params['plant']['mass'] == 3.0
    assert s.duration == 4.0 and s.name == 'hand'
    missing = tmp_path / 'missing.yaml'
    with pytest.raises(ScenarioError, match=f'^{re.escape(str(missing))}: no such params file$'):
        _load(tmp_path, None, extra_files=[one, missing])
    bad = _write(tmp_path, {'robot': {}}, 'bad.yaml')
    with pytest.raises(ScenarioError, match=f'^{re.escape(str(bad))}: unknown section'):
        _load(tmp_path, None, extra_files=[bad])
    bad = _write(tmp_path, {'estimator': {'ros__parameters': {'kk': 1}}}, 'bad.yaml')
    with pytest.raises(ScenarioError, match=f'^{re.escape(str(bad))}: estimator.kk: unknown'):
        _load(tmp_path, None, extra_files=[bad])


def test_dt_sets_every_nodes_rate(tmp_path):
    s = _load(tmp_path, _data(reference={'rate_hz': 250.0}), dt=2e-3)
    assert s.dt_ns == 2_000_000 and s.steps == 1000
    for section in SECTIONS:
        assert s.params[section]['rate_hz'] == 500.0
    assert _load(tmp_path, None, dt=1).dt_ns == 1_000_000_000       # an int is seconds too
    _refused(tmp_path, None, 'override: plant.rate_hz: 0.5 is below the range [1, 100000]',
             dt=2.0)


@pytest.mark.parametrize('dt,shown', [(0.0, '0.0'), (-1e-3, '-0.001'), (float('nan'), 'nan'),
                                      (float('inf'), 'inf'), ('0.001', "'0.001'")])
def test_a_bad_dt_is_refused(tmp_path, dt, shown):
    with pytest.raises(ScenarioError, match=f'^override: dt: must be a positive number of '
                                            f'seconds, got '
                                            f'{re.escape(shown)}$'):
        _load(tmp_path, None, dt=dt)


def test_duration_from_the_argument_the_launcher_or_the_default(tmp_path):
    assert _load(tmp_path, None, duration=0.5).duration == 0.5
    assert _load(tmp_path, None, duration=0.5).steps == 500
    _refused(tmp_path, None, 'hand.yaml: duration: must be > 0 (range (0, 1e+07])',
             duration=0.0)
    _refused(tmp_path, _data(launcher={'duration': 2e7}),
             'hand.yaml: duration: 2e+07 is above the range (0, 1e+07]')
    _refused(tmp_path, _data(launcher={'duration': 'long'}),
             "hand.yaml: duration: expected a number, got 'long'")


# -- where scenarios are found ---------------------------------------------------------------

def _prefix(root: Path) -> Path:
    path = root / 'share' / 'adaptive_friction_ros' / 'config' / 'scenarios'
    path.mkdir(parents=True)
    return path


def test_scenario_dirs_most_specific_first(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    own = tmp_path / 'own'
    own.mkdir()
    a, b = _prefix(tmp_path / 'a'), _prefix(tmp_path / 'b')
    _prefix(tmp_path)                  # share/... under the working directory: not searched
    _prefix(tmp_path / 'XXXX')
    monkeypatch.setenv('AFR_SCENARIO_DIR', str(own))
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(
        ['', str(tmp_path / 'a'), str(tmp_path / 'none'), '', str(tmp_path / 'b')]))
    assert scenario_dirs() == [own, SOURCE_DIR, a, b]
    monkeypatch.setenv('AFR_SCENARIO_DIR', '')
    monkeypatch.delenv('AMENT_PREFIX_PATH')
    assert scenario_dirs() == [SOURCE_DIR]
    monkeypatch.setenv('AFR_SCENARIO_DIR', str(tmp_path / 'none'))
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path / 'b'))
    assert scenario_dirs() == [SOURCE_DIR, b]


def test_scenario_dirs_of_an_installed_package(tmp_path, monkeypatch):
    # PREFIX/lib/pythonX/site-packages/adaptive_friction_ros/core/scenario_files.py
    # finds PREFIX/share/adaptive_friction_ros/config/scenarios
    monkeypatch.delenv('AFR_SCENARIO_DIR', raising=False)
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    prefix = tmp_path / 'prefix'
    site = prefix / 'lib' / 'python3' / 'site-packages'
    monkeypatch.setattr(scenario_files, '__file__',
                        str(site / 'adaptive_friction_ros' / 'core' / 'scenario_files.py'))
    assert scenario_dirs() == []
    _prefix(tmp_path)
    installed = _prefix(prefix)
    assert scenario_dirs() == [installed]
    (site / 'config' / 'scenarios').mkdir(parents=True)
    assert scenario_dirs() == [site / 'config' / 'scenarios', installed]
    # a module too close to the root for a prefix: no prefix, no error
    monkeypatch.setattr(scenario_files, '__file__', '/afr/core/x/y/scenario_files.py')
    assert scenario_dirs() == []


def test_list_and_find_scenarios(tmp_path, monkeypatch):
    monkeypatch.setenv('AFR_SCENARIO_DIR', str(tmp_path))
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    for name in ('zeta.yaml', 'alpha.yaml', 'fig3a.yaml', 'notes.txt', 'short.yml'):
        (tmp_path / name).write_text('{}')
    names = list_scenarios()
    shipped = sorted(p.stem for p in SOURCE_DIR.glob('*.yaml'))
    assert names == sorted(set(shipped) | {'alpha', 'zeta'})
    assert 'notes' not in names and 'short' not in names
    # the most specific directory first
    assert scenario_file('fig3a') == tmp_path / 'fig3a.yaml'
    assert scenario_file('fig3c') == SOURCE_DIR / 'fig3c.yaml'
    with pytest.raises(ScenarioError, match=f"^unknown scenario 'short'; known scenarios: "
                                            f"{re.escape(', '.join(names))}$"):
        scenario_file('short')


def test_no_scenario_found_anywhere(tmp_path, monkeypatch):
    monkeypatch.delenv('AFR_SCENARIO_DIR', raising=False)
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    monkeypatch.setattr(scenario_files, '__file__',
                        str(tmp_path / 'a' / 'b' / 'c' / 'scenario_files.py'))
    assert list_scenarios() == []
    with pytest.raises(ScenarioError,
                       match=r"^unknown scenario 'fig3a'; known scenarios: \(none found\)$"):
        load_scenario('fig3a')


@pytest.mark.parametrize('override, start', [
    ('estimator.k=[1, 2', "override: estimator.k: cannot parse '[1, 2'"),
    ('estimator.foo=1', 'override: estimator.foo: unknown parameter; known: joints'),
    ('estimator.k', 'override: estimator.k: expected node.param=value'),
])
def test_errors_of_overrides_name_the_override_not_the_file(tmp_path, override, start):
    with pytest.raises(ScenarioError, match=f'^{re.escape(start)}'):
        _load(tmp_path, None, [override])


def test_a_file_that_is_not_utf8_is_one_line(tmp_path):
    path = tmp_path / 'latin1.yaml'
    path.write_bytes('plant: {ros__parameters: {kc: [5\xe9]}}\n'.encode('latin-1'))
    with pytest.raises(ScenarioError, match=rf"^{re.escape(str(path))}: cannot read: 'utf-8' "
                                            'codec'):
        load_scenario(path)
