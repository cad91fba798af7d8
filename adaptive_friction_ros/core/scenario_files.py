"""
Where scenario files are found and how they are read (the YAML of a ROS params file).

:func:`scenario_dirs` lists the directories searched, most specific first
(``$AFR_SCENARIO_DIR``, the source tree, the colcon or pip prefix, ``AMENT_PREFIX_PATH``);
:func:`read_yaml` parses a file once per version of it (a sweep loads one scenario
thousands of times) and hands out a fresh copy.  Every problem is a
:class:`ScenarioError` with a one-line message.
"""

from __future__ import annotations

import copy
import functools
import os
from pathlib import Path
from typing import Any

import yaml

__all__ = ['ScenarioError', 'list_scenarios', 'read_yaml', 'scenario_dirs', 'scenario_file']


class ScenarioError(ValueError):
    """A scenario cannot be found or is invalid; the message is one line."""


def scenario_dirs() -> list[Path]:
    """Directories searched for scenario files, most specific first."""
    dirs = []
    if os.environ.get('AFR_SCENARIO_DIR'):
        dirs.append(Path(os.environ['AFR_SCENARIO_DIR']))
    here = Path(__file__).resolve()
    dirs.append(here.parents[2] / 'config' / 'scenarios')            # source tree
    if len(here.parents) > 5:
        dirs.append(here.parents[5] / 'share' / 'adaptive_friction_ros' / 'config'
                    / 'scenarios')                                   # colcon/pip prefix
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / 'share' / 'adaptive_friction_ros' / 'config'
                        / 'scenarios')
    return [d for d in dirs if d.is_dir()]


def list_scenarios() -> list[str]:
    """Names of the scenarios that can be loaded by name."""
    names: set[str] = set()
    for d in scenario_dirs():
        names.update(p.stem for p in d.glob('*.yaml'))
    return sorted(names)


def scenario_file(name: str) -> Path:
    """Return the file of scenario ``name``; raise :class:`ScenarioError` if unknown."""
    for d in scenario_dirs():
        path = d / f'{name}.yaml'
        if path.is_file():
            return path
    known = ', '.join(list_scenarios()) or '(none found)'
    raise ScenarioError(f'unknown scenario {name!r}; known scenarios: {known}')


def read_yaml(path: Path) -> dict[str, Any]:
    """
    Return the parsed params file (a fresh copy: callers update it).

    Parsed once per file version (path, inode, size, mtime): a sweep loads one scenario thousands
    of times, and parsing its YAML was nine tenths of each load.
    """
    try:
        stat = path.stat()
        return copy.deepcopy(_parse_yaml(str(path), stat.st_ino, stat.st_size,
                                         stat.st_mtime_ns))
    except OSError:
        return _parse_yaml.__wrapped__(str(path), -1, -1, -1)


@functools.lru_cache(maxsize=64)
def _parse_yaml(name: str, inode: int, size: int, mtime_ns: int) -> dict[str, Any]:
    path = Path(name)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ScenarioError(f'{path}: cannot read: {first}') from None
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: expected a mapping of node sections')
    return data
