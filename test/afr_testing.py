"""
Test helpers shared by every test: install prefix, ROS environment, domain ids, processes.

Import from tests as ``from afr_testing import ros_env, wait_for`` (``test/`` is on
``sys.path`` through the ``pythonpath`` option in ``pytest.ini``).  The pytest fixtures that
use these helpers live in ``test/conftest.py``.
"""

from __future__ import annotations

import fcntl
import functools
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Callable, Iterable, Sequence
import uuid

PACKAGE = 'adaptive_friction_ros'
REPO_ROOT = Path(__file__).resolve().parent.parent
LOCK_DIR = Path(os.environ.get('AFR_DOMAIN_LOCK_DIR', '/tmp/afr-domain-locks'))

#: Environment variable that tags every process a test starts (found again through /proc).
TAG_VARIABLE = 'AFR_TEST_PROCESS_TAG'

EXECUTABLES = (
    'plant', 'reference', 'estimator', 'controller', 'recorder', 'launcher', 'container',
    'simulate', 'analyze', 'reproduce', 'sweep',
)

_session_prefix: Path | None = None


# --------------------------------------------------------------------------- offline runs
@functools.lru_cache(maxsize=None)
def source_tree_env() -> dict[str, str]:
    """
    Return ``os.environ`` with the source tree first on PYTHONPATH and matplotlib headless.

    For the command-line tools run as ``python -m adaptive_friction_ros.cli.<tool>``.
    """
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(REPO_ROOT)] + [p for p in env.get(
        'PYTHONPATH', '').split(os.pathsep) if p])
    env['MPLBACKEND'] = 'Agg'
    return env


def offline_run(name: str, dt: float | None = None, overrides: tuple[str, ...] = ()):
    """Return ``reproduction.run_scenario(...)``, simulated once per test session."""
    from adaptive_friction_ros.reproduction import run_scenario
    return run_scenario(name, dt=dt, overrides=overrides)


def level_at_least_zero(law: str, kc: float) -> list[str]:
    """
    Return plant overrides that keep a random kc's friction law at or above zero.

    The paper's amplitudes (5, 25) and harmonics (5, 2, 1) where the smallest ``kc`` allows
    them, else scaled down to it (core/friction_params.py refuses kc(t), kc(x) < 0).  Draws
    no random number, so a generator's stream (and its cases) is the same as before.
    """
    if law == 'time_periodic':
        return [f'plant.kc_time_amplitudes=[{min(5.0, kc)!r}, {min(25.0, kc)!r}]']
    if law == 'position_periodic':
        scale = min(1.0, 0.99 * kc / 6.3)       # (5, 2, 1) reach -6.300 (friction_params)
        return [f'plant.kc_position_harmonics=[{5.0 * scale!r}, {2.0 * scale!r}, '
                f'{1.0 * scale!r}]']
    return []


# --------------------------------------------------------------------------- install prefix
def colcon_command() -> list[str]:
    """Return the command that runs colcon with this interpreter's environment."""
    beside = Path(sys.executable).parent / 'colcon'
    if beside.exists():
        return [str(beside)]
    return [sys.executable, '-m', 'colcon']


def colcon_build(work_dir: Path, *, symlink_install: bool = False,
                 timeout_s: float = 600.0) -> Path:
    """
    Build the repository with colcon into ``work_dir`` and return the package prefix.

    ``work_dir`` receives ``build/``, ``install/`` and ``log/``; the result is
    ``work_dir/install/adaptive_friction_ros`` (an isolated, non-merged install).
    """
    work_dir = Path(work_dir)
    work_dir.mkdir(parents=True, exist_ok=True)
    cmd = colcon_command() + [
        '--log-base', str(work_dir / 'log'),
        'build',
        '--base-paths', str(REPO_ROOT),
        '--build-base', str(work_dir / 'build'),
        '--install-base', str(work_dir / 'install'),
        '--packages-select', PACKAGE,
        '--event-handlers', 'console_direct-', 'status-', 'summary-',
    ]
    if symlink_install:
        cmd.append('--symlink-install')
    env = os.environ.copy()
    env.pop('COLCON_PREFIX_PATH', None)
    proc = subprocess.run(cmd, cwd=work_dir, env=env, capture_output=True, text=True,
                          timeout=timeout_s, check=False)
    if proc.returncode != 0:
        raise RuntimeError(
            f'colcon build failed (exit {proc.returncode}):\n{proc.stdout[-4000:]}\n'
            f'{proc.stderr[-4000:]}')
    prefix = work_dir / 'install' / PACKAGE
    if not prefix.is_dir():
        raise RuntimeError(f'colcon build produced no {prefix}')
    return prefix


def set_session_prefix(prefix: Path) -> None:
    """Record the package prefix the session uses (called by the install_prefix fixture)."""
    global _session_prefix
    _session_prefix = Path(prefix)


def session_prefix() -> Path | None:
    """Return the package prefix of this session: fixture value, else $AFR_INSTALL_PREFIX."""
    if _session_prefix is not None:
        return _session_prefix
    env = os.environ.get('AFR_INSTALL_PREFIX')
    return Path(env) if env else None


def site_packages(prefix: Path) -> Path:
    """Return ``prefix/lib/pythonX.Y/site-packages`` for the running interpreter."""
    return Path(prefix) / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' \
        / 'site-packages'


def executable(name: str, prefix: Path | None = None) -> Path:
    """Return the path of an installed executable, ``prefix/lib/adaptive_friction_ros/NAME``."""
    prefix = prefix or session_prefix()
    if prefix is None:
        raise RuntimeError('no install prefix: use the install_prefix fixture')
    return Path(prefix) / 'lib' / PACKAGE / name


# --------------------------------------------------------------------------- environment
def _prepend(env: dict, key: str, value: str, *, append: bool = False) -> None:
    parts = [p for p in env.get(key, '').split(os.pathsep) if p]
    if value in parts:
        return
    env[key] = os.pathsep.join(parts + [value] if append else [value] + parts)


def _apply_dsv(env: dict, dsv: Path, prefix_root: Path, seen: set) -> None:
    """Apply one colcon ``.dsv`` file the way ``_local_setup_util_sh.py`` does."""
    if dsv in seen or not dsv.is_file():
        return
    seen.add(dsv)
    for raw in dsv.read_text().splitlines():
        line = raw.strip()
        if not line:
            continue
        kind, _, rest = line.partition(';')
        if kind == 'source':
            target = Path(rest) if os.path.isabs(rest) else prefix_root / rest
            if target.suffix == '.dsv':
                _apply_dsv(env, target, prefix_root, seen)
            else:
                _apply_dsv(env, target.with_suffix('.dsv'), prefix_root, seen)
            continue
        name, _, values = rest.partition(';')
        for value in values.split(';') if values else ['']:
            path = value if os.path.isabs(value) or not value else str(prefix_root / value)
            if not value:
                path = str(prefix_root)
            if kind.endswith('-if-exists') and not os.path.exists(path):
                continue
            if kind.startswith('prepend-non-duplicate'):
                _prepend(env, name, path)
            elif kind.startswith('append-non-duplicate'):
                _prepend(env, name, path, append=True)
            elif kind == 'set':
                env[name] = value
            elif kind == 'set-if-unset':
                env.setdefault(name, value)


def ros_env(domain_id: int, *, prefix: Path | None = None,
            extra: dict | None = None) -> dict:
    """
    Return an environment for processes (and rclpy contexts) of one test.

    A copy of ``os.environ`` with ``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``
    and the package prefix sourced as colcon's ``setup.bash`` would: its ``package.dsv`` hooks
    (``AMENT_PREFIX_PATH``, ``PYTHONPATH`` incl. the develop path of a symlink install),
    plus ``PATH`` with ``prefix/lib/adaptive_friction_ros`` so the executables are found by
    name.  ``prefix`` defaults to the session's install prefix.
    """
    env = os.environ.copy()
    env['ROS_DOMAIN_ID'] = str(int(domain_id))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    env.pop('ROS_STATIC_PEERS', None)
    env.setdefault('PYTHONUNBUFFERED', '1')
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    prefix = prefix or session_prefix()
    if prefix is not None:
        prefix = Path(prefix).resolve()
        _apply_dsv(env, prefix / 'share' / PACKAGE / 'package.dsv', prefix, set())
        _prepend(env, 'AMENT_PREFIX_PATH', str(prefix))
        _prepend(env, 'PYTHONPATH', str(site_packages(prefix)))
        _prepend(env, 'PATH', str(prefix / 'lib' / PACKAGE))
        env['AFR_INSTALL_PREFIX'] = str(prefix)
    if extra:
        env.update({k: str(v) for k, v in extra.items()})
    return env


# --------------------------------------------------------------------------- domain ids
class DomainAllocator:
    """
    Hand out ROS domain ids no other test (in this or a concurrent session) holds.

    Ids start at ``$AFR_DOMAIN_BASE`` (default 20) and count up modulo 100, skipping 0;
    each id held is an exclusive ``fcntl`` lock on ``LOCK_DIR/<id>.lock``, released when the
    test ends (or the process dies).
    """

    def __init__(self, base: int | None = None) -> None:
        self.base = int(os.environ.get('AFR_DOMAIN_BASE', '20')) if base is None else base
        self.counter = 0
        self._held: dict[int, int] = {}

    def acquire(self) -> int:
        """Lock and return a free domain id."""
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        for _ in range(100):
            candidate = (self.base + self.counter) % 100
            self.counter += 1
            if candidate == 0 or candidate in self._held:
                continue
            fd = os.open(LOCK_DIR / f'{candidate}.lock', os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            os.ftruncate(fd, 0)
            os.write(fd, f'{os.getpid()}\n'.encode())
            self._held[candidate] = fd
            return candidate
        raise RuntimeError(f'no free ROS domain id (all locked under {LOCK_DIR})')

    def release(self, domain_id: int) -> None:
        """Release a domain id acquired earlier."""
        fd = self._held.pop(domain_id, None)
        if fd is not None:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)


# --------------------------------------------------------------------------- processes
def tagged_pids(tag: str) -> list[int]:
    """Pids of live processes whose environment carries ``TAG_VARIABLE=tag``."""
    needle = f'{TAG_VARIABLE}={tag}'.encode()
    found = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f'/proc/{entry}/environ', 'rb') as fh:
                environ = fh.read().split(b'\0')
            with open(f'/proc/{entry}/stat', 'rb') as fh:
                state = fh.read().rsplit(b')', 1)[1].split()[0]
        except OSError:
            continue
        if needle in environ and state != b'Z':
            found.append(int(entry))
    return found


def node_pids(tag: str, names: Iterable[str]) -> dict[str, int]:
    """Return node name -> pid of the tagged processes running one of the installed ``names``."""
    wanted = set(names)
    found = {}
    for pid in tagged_pids(tag):
        try:
            argv = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        for arg in argv[:2]:
            name = os.path.basename(arg.decode(errors='replace'))
            if name in wanted:
                found[name] = pid
    return found


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class ProcessGuard:
    """
    Start and track the processes of one test; stop them all at teardown.

    Every process runs in its own session (process group) and carries a unique tag in its
    environment, so descendants that left the group are found through ``/proc`` too.
    """

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = Path(log_dir)
        self.tag = uuid.uuid4().hex
        self.procs: list[subprocess.Popen] = []
        self.logs: dict[int, Path] = {}

    def popen(self, cmd: Sequence[str], *, env: dict | None = None,
              stdout=None, stderr=None, **kwargs) -> subprocess.Popen:
        """
        Start ``cmd`` in a new session; output goes to a log file unless redirected.

        ``guard.output(proc)`` returns the combined stdout/stderr written to the log.
        """
        env = dict(os.environ if env is None else env)
        env[TAG_VARIABLE] = self.tag
        log = None
        if stdout is None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log_path = self.log_dir / f'proc{len(self.procs)}-{Path(str(cmd[0])).name}.log'
            log = open(log_path, 'wb')
            stdout = log
            if stderr is None:
                stderr = subprocess.STDOUT
        try:
            proc = subprocess.Popen(list(map(str, cmd)), env=env, stdout=stdout,
                                    stderr=stderr, start_new_session=True, **kwargs)
        finally:
            if log is not None:
                log.close()
        if log is not None:
            self.logs[proc.pid] = log_path
        self.procs.append(proc)
        return proc

    def track(self, proc: subprocess.Popen) -> subprocess.Popen:
        """Track a process started elsewhere (it should use ``start_new_session=True``)."""
        self.procs.append(proc)
        return proc

    def output(self, proc: subprocess.Popen) -> str:
        """Return what ``proc`` wrote so far (when started with the default log file)."""
        path = self.logs.get(proc.pid)
        return path.read_text(errors='replace') if path and path.exists() else ''

    def stop(self, proc: subprocess.Popen, *, timeout_s: float = 10.0,
             sig: int = signal.SIGINT) -> int:
        """Send ``sig`` to the process group, wait, then SIGKILL; return the exit code."""
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                pass
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                pass
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout=timeout_s)
        # the group may outlive its leader: end the rest too
        self._kill_group(proc.pid, timeout_s=timeout_s)
        return proc.returncode

    @staticmethod
    def _kill_group(pgid: int, *, timeout_s: float) -> None:
        if not _group_alive(pgid):
            return
        try:
            os.killpg(pgid, signal.SIGINT)
        except ProcessLookupError:
            return
        if wait_for(lambda: not _group_alive(pgid), timeout_s=timeout_s / 2, interval_s=0.05):
            return
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            return
        wait_for(lambda: not _group_alive(pgid), timeout_s=timeout_s / 2, interval_s=0.05)

    def leftovers(self) -> list[int]:
        """Return pids of tracked processes, their groups or tagged descendants still alive."""
        alive = [p.pid for p in self.procs if p.poll() is None]
        alive += [p.pid for p in self.procs if p.poll() is not None and _group_alive(p.pid)]
        alive += tagged_pids(self.tag)
        return sorted(set(alive))

    def cleanup(self, *, timeout_s: float = 10.0) -> list[int]:
        """Stop everything; return the pids that had to be killed after the group stop."""
        for proc in self.procs:
            self.stop(proc, timeout_s=timeout_s)
        # descendants that left the group get a grace period to end on their own
        wait_for(lambda: not tagged_pids(self.tag), timeout_s=timeout_s / 2, interval_s=0.05)
        stray = tagged_pids(self.tag)
        for pid in stray:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        wait_for(lambda: not tagged_pids(self.tag), timeout_s=timeout_s, interval_s=0.05)
        return stray


# --------------------------------------------------------------------------- waiting
def wait_for(condition: Callable[[], object], *, timeout_s: float,
             interval_s: float = 0.02, spin: Callable[[float], None] | None = None) -> bool:
    """
    Poll ``condition`` until it is truthy or ``timeout_s`` passes; return whether it held.

    ``spin(interval_s)`` (e.g. ``lambda t: executor.spin_once(timeout_sec=t)``) replaces the
    plain sleep between polls, so rclpy callbacks run while waiting.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        if condition():
            return True
        if time.monotonic() >= deadline:
            return False
        if spin is not None:
            spin(interval_s)
        else:
            time.sleep(interval_s)


def node_names(node) -> set[str]:
    """Return the fully qualified names of the nodes an rclpy node sees on the graph."""
    return {(ns.rstrip('/') + '/' + name) for name, ns in node.get_node_names_and_namespaces()}


def topic_publishers(node, topic: str) -> list[str]:
    """Return the node names publishing ``topic`` as seen by ``node``."""
    return [info.node_name for info in node.get_publishers_info_by_topic(topic)]


def first_existing(paths: Iterable[Path]) -> Path | None:
    """Return the first of ``paths`` that exists, else None."""
    for path in paths:
        if Path(path).exists():
            return Path(path)
    return None


def run_to_end(guard, env: dict, cmd, *, cwd=None, timeout_s: float = 60.0) -> tuple[int, str]:
    """Run ``cmd`` under the process guard to its end; return (exit code, output)."""
    import pytest
    proc = guard.popen([str(c) for c in cmd], env=env, cwd=cwd)
    try:
        code = proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{cmd} kept running:\n{guard.output(proc)}')
    return code, guard.output(proc)


def one_error_line(output: str) -> str:
    """Return the one ``error: ...`` line of ``output`` (assert there is exactly one)."""
    errors = [ln for ln in output.splitlines() if ln.startswith('error: ')]
    assert len(errors) == 1, output
    assert 'Traceback' not in output, output
    return errors[0]
