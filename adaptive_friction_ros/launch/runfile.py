"""
The files of one run: its params file, and the lock that keeps two runs out of one graph.

:func:`write_run_params` writes the scenario as the launcher validated it (scenario file,
``--params`` files and the timing mode layered and checked by
:func:`core.scenarios.load_scenario`) as one ROS params file whose node keys are the nodes'
fully qualified names (``/robot1/plant:``), so the values apply whatever the namespace and
every node gets exactly what was checked.

:class:`RunLock` is an exclusive lock per ROS domain id and namespace on this machine: a
second launcher in the same domain and namespace is refused at once, before it starts a
node (the launcher's graph check covers graphs started by hand or on other machines).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
import tempfile
from typing import Any, Sequence

from adaptive_friction_ros.core.params import LOOP_SECTIONS
from adaptive_friction_ros.core.scenarios import Scenario, ScenarioError
import yaml

__all__ = ['external_nodes', 'normalize_namespace', 'node_name', 'write_run_params', 'RunLock']


def normalize_namespace(text: str | None) -> str:
    """Return '' (the root) or '/a/b' for a namespace given as 'a/b', '/a/b/' or '/'."""
    text = (text or '').strip().strip('/')
    return '/' + text if text else ''


def external_nodes(names: Sequence[str], nodes: Sequence[str]) -> tuple[str, ...]:
    """
    Return the ``--external`` nodes in graph order (raise ScenarioError for a bad one).

    Any node but the plant may run elsewhere: the launcher starts the plant, calls its
    ``start`` and counts the run from there.
    """
    unknown = sorted(set(names) - set(nodes))
    if unknown:
        raise ScenarioError(f'--external: unknown node(s) {", ".join(unknown)}; known: '
                            f'{", ".join(nodes)}')
    if 'plant' in names:
        raise ScenarioError('--external: the plant must be started by the launcher (it '
                            'calls plant/start and counts the run from there)')
    return tuple(n for n in nodes if n in names)


def node_name(namespace: str, name: str) -> str:
    """Return the fully qualified name of node ``name`` in ``namespace`` ('' = root)."""
    return f'{namespace}/{name}'


class _Dumper(yaml.SafeDumper):
    def ignore_aliases(self, data: Any) -> bool:  # noqa: D102 -- rcl refuses YAML aliases
        return True


def write_run_params(scenario: Scenario, *, mode: str, namespace: str, path: Path,
                     executor: str | None = None) -> Path:
    """
    Write the run's params file (see the module docstring); return its path.

    ``executor`` (events or single) is written into every node's section; None keeps
    the scenario's (default: the nodes' own default).
    """
    lockstep = mode == 'lockstep'
    data: dict[str, Any] = {}
    for section in LOOP_SECTIONS:
        values = dict(scenario.params[section])
        values['mode'] = mode
        if executor is not None:
            values['executor'] = executor
        if section == 'plant':
            values['autostart'] = False              # the launcher calls plant/start
            values['max_steps'] = scenario.steps if lockstep else 0
        else:
            values['use_sim_time'] = lockstep        # the lockstep plant is the clock
        data[node_name(namespace, section)] = {'ros__parameters': values}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('# written by the launcher: the validated parameters of this run\n'
                    + yaml.dump(data, Dumper=_Dumper, sort_keys=False))
    return path


class RunLock:
    """An exclusive lock on (ROS domain id, namespace) on this machine."""

    def __init__(self, namespace: str, *, directory: Path | None = None) -> None:
        self.domain = os.environ.get('ROS_DOMAIN_ID', '0') or '0'
        self.namespace = namespace or '/'
        slug = namespace.strip('/').replace('/', '.') or 'root'
        base = directory or Path(tempfile.gettempdir()) / 'adaptive_friction_ros-runs'
        self.path = base / f'domain{self.domain}-{slug}.lock'
        self._fd: int | None = None

    def acquire(self) -> str | None:
        """Take the lock; return None, or who holds it (one line) when it is taken."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 200).decode(errors='replace').strip() or 'another launcher'
            os.close(fd)
            return holder
        os.ftruncate(fd, 0)
        os.write(fd, f'launcher pid {os.getpid()}'.encode())
        self._fd = fd
        return None

    def release(self) -> None:
        """Release the lock (idempotent)."""
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None
