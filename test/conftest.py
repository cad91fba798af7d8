"""
Shared pytest fixtures: install prefix, ROS domain ids, environments and process guard.

Fixtures
--------
``install_prefix`` (session)
    Path of the colcon package prefix (``.../install/adaptive_friction_ros``):
    ``$AFR_INSTALL_PREFIX`` if set (``make test`` sets it), else one colcon build of the
    repository into a temporary directory per session.
``domain_id``
    A ROS domain id unique to the test (locked against concurrent sessions).
``node_env``
    ``ros_env(domain_id)`` for the test: environment for the processes it starts.
``process_guard``
    :class:`afr_testing.ProcessGuard`: ``process_guard.popen([...], env=node_env)`` starts a
    process in its own session; at teardown every tracked process group gets SIGINT, then
    SIGKILL, and the test fails if anything had to be killed after that.
``ros_context``
    An initialised ``rclpy.Context`` on the test's domain id (shut down at teardown); create
    observer nodes with ``rclpy.create_node(name, context=ros_context)``.
``launcher``
    :class:`LauncherRun`: ``launcher.run('--scenario', 'fig3a', ...)`` runs the installed
    ``launcher`` on the test's domain id (tracked by the process guard) and returns
    ``(returncode, output)``; ``start``/``finish`` split it.

Helpers (``from afr_testing import ...``): ``ros_env``, ``wait_for``, ``executable``,
``node_names``, ``topic_publishers``, ``colcon_build``, ``EXECUTABLES``.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess

from afr_testing import (  # noqa: F401  (re-exported for tests)
    colcon_build, DomainAllocator, executable, EXECUTABLES, node_names, ProcessGuard,
    REPO_ROOT, ros_env, set_session_prefix, topic_publishers, wait_for,
)
import pytest

# In-process rclpy contexts (observer nodes in tests) must stay on the loopback too.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_LOCALHOST_ONLY', None)

_allocator = DomainAllocator()


@pytest.fixture(scope='session')
def repo_root() -> Path:
    """Return the repository root (the directory holding package.xml)."""
    return REPO_ROOT


@pytest.fixture(scope='session')
def install_prefix(tmp_path_factory) -> Path:
    """Return the package prefix, building the repository with colcon if needed."""
    env = os.environ.get('AFR_INSTALL_PREFIX')
    if env:
        prefix = Path(env)
        if not (prefix / 'share' / 'adaptive_friction_ros' / 'package.xml').exists():
            pytest.fail(f'AFR_INSTALL_PREFIX={env} is not a colcon prefix of the package '
                        '(run `make build`)')
    else:
        prefix = colcon_build(tmp_path_factory.mktemp('colcon'), symlink_install=False)
    set_session_prefix(prefix)
    return prefix


@pytest.fixture
def domain_id():
    """Return a ROS domain id no other running test holds (released after the test)."""
    value = _allocator.acquire()
    try:
        yield value
    finally:
        _allocator.release(value)


@pytest.fixture
def node_env(domain_id, install_prefix) -> dict:
    """Return the environment for processes of this test (domain id + sourced prefix)."""
    return ros_env(domain_id, prefix=install_prefix)


@pytest.fixture
def process_guard(tmp_path):
    """Track the processes a test starts; stop their groups at teardown, assert none left."""
    guard = ProcessGuard(tmp_path / 'proc-logs')
    yield guard
    stray = guard.cleanup()
    left = guard.leftovers()
    assert not left, f'processes left running after the test: {left}'
    assert not stray, f'processes escaped their process group and were killed: {stray}'


@pytest.fixture
def ros_context(domain_id):
    """Return an initialised rclpy Context on the test's domain id."""
    rclpy = pytest.importorskip('rclpy')
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        yield context
    finally:
        context.try_shutdown()


class LauncherRun:
    """Start and wait for ``launcher`` runs of one test."""

    def __init__(self, guard, env: dict, tmp_path: Path) -> None:
        self.guard = guard
        self.env = env
        self.tmp_path = tmp_path

    def start(self, *args: str) -> subprocess.Popen:
        """Start ``launcher ARGS`` (its output goes to the guard's log)."""
        return self.guard.popen([executable('launcher'), *map(str, args)], env=self.env)

    def finish(self, proc: subprocess.Popen, timeout_s: float = 240.0) -> tuple[int, str]:
        """Wait for ``proc``; return its exit code and output (fail on a timeout)."""
        try:
            code = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.guard.stop(proc)
            pytest.fail(f'launcher did not end in {timeout_s} s:\n{self.guard.output(proc)}')
        return code, self.guard.output(proc)

    def run(self, *args: str, timeout_s: float = 240.0) -> tuple[int, str]:
        """Run ``launcher ARGS`` to the end; return its exit code and output."""
        return self.finish(self.start(*args), timeout_s)


@pytest.fixture
def launcher(process_guard, node_env, tmp_path) -> LauncherRun:
    """Return a :class:`LauncherRun` bound to this test's domain id and process guard."""
    return LauncherRun(process_guard, node_env, tmp_path)
