"""
Self-tests of the shared fixtures in conftest.py (domain ids, environments, process guard).

They keep the guarantees other tests rely on honest: unique locked domain ids, an
environment that finds the install, and no process left behind.
"""

from __future__ import annotations

import os
import subprocess
import sys

from afr_testing import (
    DomainAllocator, PACKAGE, ProcessGuard, ros_env, site_packages, tagged_pids, wait_for,
)
import pytest


def test_domain_ids_are_unique_and_locked():
    first, second = DomainAllocator(base=37), DomainAllocator(base=37)
    a = first.acquire()
    b = second.acquire()  # another "session" must skip the id the first holds
    try:
        assert a != b
        assert 0 < a < 100 and 0 < b < 100
    finally:
        first.release(a)
        second.release(b)


def test_domain_id_fixture(domain_id):
    assert 0 < domain_id < 100


def test_ros_env_sources_the_prefix(install_prefix, domain_id):
    env = ros_env(domain_id)
    assert env['ROS_DOMAIN_ID'] == str(domain_id)
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    prefix = str(install_prefix.resolve())
    assert prefix in env['AMENT_PREFIX_PATH'].split(os.pathsep)
    assert str(site_packages(install_prefix.resolve())) in env['PYTHONPATH'].split(os.pathsep)
    assert env['PATH'].split(os.pathsep)[0] == os.path.join(prefix, 'lib', PACKAGE)
    code = 'import adaptive_friction_ros, sys; print(adaptive_friction_ros.__file__)'
    out = subprocess.run([sys.executable, '-c', code], env=env, cwd='/', capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr


def test_process_guard_stops_groups_and_strays(tmp_path):
    guard = ProcessGuard(tmp_path)
    # a child that ignores nothing, plus a grandchild that escapes into its own session
    script = ('import subprocess, sys, time; '
              'subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"], '
              'start_new_session=True); print("ready", flush=True); time.sleep(120)')
    proc = guard.popen([sys.executable, '-c', script])
    assert wait_for(lambda: 'ready' in guard.output(proc), timeout_s=30.0)
    assert wait_for(lambda: len(tagged_pids(guard.tag)) == 2, timeout_s=30.0)
    stray = guard.cleanup(timeout_s=4.0)
    assert proc.returncode is not None
    assert len(stray) == 1  # the escaped grandchild had to be killed
    assert guard.leftovers() == []


@pytest.mark.ros
def test_ros_context_on_domain(ros_context, domain_id):
    import rclpy
    node = rclpy.create_node('infra_probe', context=ros_context)
    try:
        assert node.get_name() == 'infra_probe'
        assert ros_context.get_domain_id() == domain_id
    finally:
        node.destroy_node()
