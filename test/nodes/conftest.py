"""
Fixtures of the node and launcher tests: run installed executables, observe the graph.

``launch`` starts the installed ``launcher`` (from the session's install prefix, on the
test's domain id, tracked by the process guard); ``finish`` waits for it and returns
``(returncode, output)``.
"""

from __future__ import annotations

from pathlib import Path
import subprocess

from afr_testing import executable
import pytest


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
