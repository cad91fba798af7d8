"""
The launcher's child processes: start from the install prefix, watch, stop in order.

Each node runs as ``<prefix>/lib/adaptive_friction_ros/<name>`` (what ``ros2 run`` finds
through the ament index) in its own process group, with its output in ``DIR/logs``.
Stopping sends SIGINT, then SIGTERM, then SIGKILL to the group, so nothing is left behind.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
import signal
import subprocess
import time
from typing import Callable, Sequence

__all__ = ['Child', 'LaunchError', 'cpu_report', 'cpu_seconds', 'cpu_snapshot', 'exit_text',
           'find_executable', 'spawn', 'stop_group', 'PACKAGE']

PACKAGE = 'adaptive_friction_ros'
LOG_TAIL = 15


class LaunchError(RuntimeError):
    """The run could not be completed (the message names the node and says why)."""

    def __init__(self, message: str, *, code: int = 1) -> None:
        super().__init__(message)
        self.code = code


def find_executable(name: str) -> Path:
    """Return ``<prefix>/lib/adaptive_friction_ros/<name>`` from the ament index."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes:
        marker = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
        exe = Path(prefix) / 'lib' / PACKAGE / name
        if marker.is_file() and exe.is_file():
            return exe
    raise LaunchError(
        f'executable {name!r} of package {PACKAGE} not found on AMENT_PREFIX_PATH '
        f'({os.pathsep.join(prefixes) or "unset"}); build and source the install first '
        '(make build; source install/setup.bash)', code=2)


def cpu_seconds(pid: int) -> float | None:
    """Return the CPU time (user + system, all threads) process ``pid`` used so far, s."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as fh:
            fields = fh.read().rsplit(')', 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def cpu_snapshot(children: Sequence[Child], recorder: Child | None) -> dict[str, float | None]:
    """Return the CPU seconds used so far by each child process and by this process."""
    times = os.times()
    out = {c.name: cpu_seconds(c.proc.pid) for c in children}
    if recorder is not None:
        out['recorder'] = cpu_seconds(recorder.proc.pid)
    out['launcher'] = times.user + times.system
    return out


def cpu_report(before: dict, after: dict, wall_s: float) -> dict:
    """
    Return graph.json's CPU figures between two :func:`cpu_snapshot` calls ``wall_s`` apart.

    ``cpu_share``: cores used by each process; ``graph_cpu_share``: the sum over the nodes'
    processes (not the launcher, not the recorder).
    """
    shares = {name: (None if before.get(name) is None or after.get(name) is None
                     or wall_s <= 0 else round((after[name] - before[name]) / wall_s, 4))
              for name in after}
    nodes = [n for n in shares if n not in ('launcher', 'recorder')]
    return {'wall_s': round(wall_s, 3), 'cpu_share': shares,
            'graph_cpu_share': round(sum(shares[n] or 0.0 for n in nodes), 4)}


def exit_text(code: int) -> str:
    """Return how a process ended, e.g. 'died (exit code -9, SIGKILL)'."""
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f'signal {-code}'
        return f'died (exit code {code}, {name})'
    return f'exited (exit code {code})' if code == 0 else f'died (exit code {code})'


@dataclass
class Child:
    """One node process, its command and its log file."""

    name: str
    cmd: list[str]
    proc: subprocess.Popen
    log: Path
    restarts: int = 0

    def tail(self, lines: int = LOG_TAIL) -> str:
        """Return the last ``lines`` lines of the log."""
        try:
            text = self.log.read_text(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.splitlines()[-lines:])

    def alive(self) -> bool:
        """Return whether the process still runs."""
        return self.proc.poll() is None


def spawn(name: str, cmd: list[str], log: Path, *, append: bool = False,
          prepare: Callable[[int], None] | None = None) -> Child:
    """Start ``cmd`` in a new session with its output in ``log`` (appended: a restart)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, 'ab' if append else 'wb') as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True,
                                env=dict(os.environ, PYTHONUNBUFFERED='1'))
    if prepare is not None:
        prepare(proc.pid)
    return Child(name, cmd, proc, log)


def stop_group(children: Sequence[Child], timeout_s: float, *,
               echo: Callable[[str], None] = print) -> None:
    """Stop the children: SIGINT, then SIGTERM, then SIGKILL, each group as a whole."""
    for sig, wait in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0),
                      (signal.SIGKILL, 3.0)):
        alive = [c for c in children if c.alive()]
        if alive and sig != signal.SIGINT:
            echo(f'[launcher] warning: {", ".join(c.name for c in alive)} did not stop in '
                 f'time; sending {signal.Signals(sig).name}')
        for child in alive:
            try:
                os.killpg(child.proc.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        for child in alive:
            try:
                child.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for child in children:  # the group may outlive its leader
        try:
            os.killpg(child.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
