"""
The package's structure: layers point one way, modules stay small (docs/ARCHITECTURE.md).

Read from the source's imports (ast), so a new import that breaks a layer fails here first.
"""

from __future__ import annotations

import ast
from pathlib import Path

from afr_testing import REPO_ROOT
import pytest

PACKAGES = ('adaptive_friction_ros', 'sim_plant')
#: A module longer than this is doing two jobs (the guide is ~300 lines).
MAX_LINES = 320


def _modules():
    for package in PACKAGES:
        for path in sorted((REPO_ROOT / package).rglob('*.py')):
            yield path


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


def _rel(path: Path) -> str:
    return str(path.relative_to(REPO_ROOT))


# which top-level imports each layer may not use
FORBIDDEN = {
    'adaptive_friction_ros/core/': ('rclpy', 'sim_plant', 'adaptive_friction_ros.ros',
                                    'adaptive_friction_ros.nodes',
                                    'adaptive_friction_ros.launch',
                                    'adaptive_friction_ros.simulator',
                                    'adaptive_friction_ros.bag', 'matplotlib'),
    'sim_plant/models.py': ('rclpy', 'adaptive_friction_ros.ros', 'adaptive_friction_ros.nodes'),
    'sim_plant/friction.py': ('rclpy', 'adaptive_friction_ros'),
    'sim_plant/batch_': ('rclpy', 'adaptive_friction_ros.ros', 'adaptive_friction_ros.nodes',
                         'adaptive_friction_ros.batch', 'adaptive_friction_ros.simulator'),
    'adaptive_friction_ros/batch/': ('rclpy', 'adaptive_friction_ros.ros',
                                     'adaptive_friction_ros.nodes',
                                     'adaptive_friction_ros.launch', 'matplotlib'),
    'adaptive_friction_ros/simulator.py': ('rclpy', 'adaptive_friction_ros.ros'),
    'adaptive_friction_ros/bag/': ('rclpy', 'adaptive_friction_ros.ros',
                                   'adaptive_friction_ros.nodes'),
    'adaptive_friction_ros/cli/': ('rclpy', 'adaptive_friction_ros.ros',
                                   'adaptive_friction_ros.nodes'),
    'adaptive_friction_ros/ros/': ('adaptive_friction_ros.nodes', 'adaptive_friction_ros.launch',
                                   'sim_plant'),
    'adaptive_friction_ros/nodes/': ('adaptive_friction_ros.launch', 'sim_plant'),
}


#: the one module that imports mujoco, and only inside a function (the package runs without it)
MUJOCO_HOME = 'adaptive_friction_ros/core/mujoco_model.py'


def _top_level_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


def test_only_one_module_imports_mujoco_and_only_when_asked():
    importers = [_rel(p) for p in _modules() if 'mujoco' in _imports(p)]
    assert importers == [MUJOCO_HOME], importers
    assert 'mujoco' not in _top_level_imports(REPO_ROOT / MUJOCO_HOME)


def test_every_layer_imports_only_below_it():
    problems = []
    for path in _modules():
        rel = _rel(path)
        for prefix, banned in FORBIDDEN.items():
            if not rel.startswith(prefix):
                continue
            for name in _imports(path):
                if any(name == b or name.startswith(b + '.') for b in banned):
                    problems.append(f'{rel} imports {name}')
    assert not problems, problems


def test_the_check_sees_imports():
    """The scan itself: the plant node does import rclpy and the ROS layer."""
    names = _imports(REPO_ROOT / 'sim_plant' / 'plant_node.py')
    assert 'adaptive_friction_ros.ros.loop_node' in names
    assert 'adaptive_friction_ros.core.timebase' in _imports(
        REPO_ROOT / 'adaptive_friction_ros' / 'core' / 'scenarios.py')


@pytest.mark.parametrize('path', list(_modules()), ids=_rel)
def test_no_module_is_over_the_size_guide(path):
    lines = len(path.read_text().splitlines())
    assert lines <= MAX_LINES, f'{_rel(path)} has {lines} lines'
