"""
The plant's joints in another order than the graph's: commands by name, results unchanged.

test/data/two_masses.yaml holds two independent masses whose Coulomb levels and references
differ; plant_joints_reversed.yaml lists the plant's joints the other way round.  The same
robot must give the same trace, column by column, whichever order the plant lists.
"""

from __future__ import annotations

import re

from adaptive_friction_ros.core.params import check_section, ParameterError, validate_section
from adaptive_friction_ros.core.scenarios import load_scenario, ScenarioError
from adaptive_friction_ros.simulator import simulate
from afr_testing import REPO_ROOT
import numpy as np
import pytest
from sim_plant.command_order import CommandOrder

DATA = REPO_ROOT / 'test' / 'data'
TWO_MASSES = DATA / 'two_masses.yaml'
REVERSED = DATA / 'plant_joints_reversed.yaml'


def test_command_order_permutes_both_ways():
    order = CommandOrder(['a', 'b', 'c'], ['c', 'a', 'b'])
    assert not order.identity
    # graph order c, a, b: the plant's a takes entry 1, b entry 2, c entry 0
    assert order.plant_values([1.0, 2.0, 3.0]) == [2.0, 3.0, 1.0]
    # plant values a=10, b=20, c=30 in the graph's order c, a, b
    assert order.graph_values([10.0, 20.0, 30.0]) == [30.0, 10.0, 20.0]
    same = CommandOrder(['a', 'b'], ['a', 'b'])
    values = [4.0, 5.0]
    assert same.identity and same.plant_values(values) is values
    assert same.graph_values(values) is values


@pytest.mark.parametrize('command_joints', [['a', 'c'], ['a'], ['a', 'a']])
def test_command_order_refuses_other_joints(command_joints):
    with pytest.raises(ValueError, match=rf'^command_joints {re.escape(str(command_joints))} '
                                         r"are not the joints \['a', 'b'\] in another order$"):
        CommandOrder(['a', 'b'], command_joints)


def test_plant_joints_in_another_order_give_the_same_trace():
    base = load_scenario(TWO_MASSES, duration=1.0)
    other = load_scenario(TWO_MASSES, duration=1.0, extra_files=[REVERSED])
    assert other.params['plant']['joints'] == ['elbow', 'wrist']
    assert base.joints == other.joints == ['wrist', 'elbow']
    a, b = simulate(base), simulate(other)
    assert a.joints == b.joints == ['wrist', 'elbow']
    for column in ('x', 'v', 'khat', 'kc', 'u'):
        assert np.array_equal(getattr(a, column), getattr(b, column)), column
    # the two joints differ in every column, so a swap anywhere would show
    assert a.kc[0].tolist() == [50.0, 20.0]
    for column in ('x', 'v', 'khat', 'u'):
        assert np.max(np.abs(getattr(a, column)[:, 0] - getattr(a, column)[:, 1])) > 0.1


def test_plant_command_joints_default_to_the_controllers_order():
    scn = load_scenario(TWO_MASSES, ['plant.joints=[elbow, wrist]', 'plant.kc=[20, 50]'],
                        duration=1.0)
    assert scn.params['plant']['command_joints'] == ['wrist', 'elbow']
    reference = simulate(load_scenario(TWO_MASSES, duration=1.0))
    assert np.array_equal(simulate(scn).x, reference.x)


@pytest.mark.parametrize('override, message', [
    ('plant.joints=[elbow, knee]', r"plant\.joints: \['elbow', 'knee'\] must be the joints "
                                   r"\['wrist', 'elbow'\] of the other nodes, in any order"),
    ('plant.command_joints=[elbow, wrist]',
     r"plant\.command_joints: \['elbow', 'wrist'\] must be the controller's joints "
     r"\['wrist', 'elbow'\], in its order"),
    ('estimator.joints=[elbow, wrist]', r"estimator\.joints: \['elbow', 'wrist'\] differ from "
                                        r"the graph's joints \['wrist', 'elbow'\]"),
])
def test_joints_that_do_not_match_are_refused(override, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(TWO_MASSES, [override])


def test_plant_section_fills_and_checks_command_joints():
    values = validate_section('plant', {'joints': ['a', 'b']})
    assert values['command_joints'] == ['a', 'b']
    given = validate_section('plant', {'joints': ['a', 'b'], 'command_joints': ['b', 'a']})
    assert given['command_joints'] == ['b', 'a']
    check_section('plant', given)
    bad = validate_section('plant', {'joints': ['a', 'b'], 'command_joints': ['a', 'c']})
    with pytest.raises(ParameterError, match=r"^plant\.command_joints: \['a', 'c'\] must name "
                                             r"the joints of plant\.joints \['a', 'b'\]$"):
        check_section('plant', bad)


def test_the_wrappers_keep_the_joint_count():
    from sim_plant.command_order import GraphOrderPlant
    from sim_plant.models import make_plant
    from sim_plant.sensed_plant import SensedPlant
    from sim_plant.sensor import Sensor
    plant = make_plant(validate_section('plant', {'joints': ['a', 'b']}))
    assert GraphOrderPlant(plant, CommandOrder(['a', 'b'], ['b', 'a'])).n == 2
    assert SensedPlant(plant, Sensor(n=2, resolution=[0.0])).n == 2
