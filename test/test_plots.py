"""The figures' units: from the plant's model, guessed by joint count for an MJCF plant."""

from __future__ import annotations

from types import SimpleNamespace

from adaptive_friction_ros.plots import units_for
import pytest


@pytest.mark.parametrize('plant, joints, units', [
    ({'model': 'single_mass'}, ['a', 'b'], ('m', 'N')),
    ({'model': 'two_link'}, ['a', 'b'], ('rad', 'N m')),
    # an MJCF plant keeps the default model single_mass, which says nothing about it
    ({'model': 'single_mass', 'backend': 'mujoco'}, ['a', 'b', 'c'], ('rad', 'N m')),
    ({'model': 'single_mass', 'backend': 'mujoco'}, ['a'], ('m', 'N')),
])
def test_units_follow_the_plant(plant, joints, units):
    assert units_for(SimpleNamespace(joints=joints, meta={'plant': plant})) == units
