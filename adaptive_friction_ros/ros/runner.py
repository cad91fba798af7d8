"""
``main()`` of every node: ``--help``, argument checks, spin, clean shutdown.

:func:`run_node` is what each node module's ``main(args=None)`` calls:

* ``-h``/``--help`` (before ``--ros-args``) prints the node's usage, generated from its
  ParamSpec table, and exits 0 without starting anything;
* a ``--params-file`` that does not exist or does not parse, a bad ROS argument, an unknown
  or invalid parameter: one line ``error: ...`` naming the file or the key, exit code 2;
* the node runs until it sets ``done``: its ``on_signal`` does on Ctrl-C / SIGTERM (a flag,
  no exception inside an executor callback, which the EventsExecutor would turn into an
  abort; the recorder first drains its queues), or the node itself at the end of its work;
  fixed-rate cycles run on their deadlines between executor waits;
* on the way out the node logs what it sent and is destroyed; the exit code is the node's
  ``exit_code`` (0 normally).
"""

from __future__ import annotations

import os
import signal
import sys
import textwrap
import threading
import time
from typing import Callable, Sequence

from adaptive_friction_ros.core.params import SECTIONS
from adaptive_friction_ros.core.paramspec import ParameterError
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
import yaml

__all__ = ['run_node', 'usage', 'check_ros_arguments', 'make_executor', 'spin']


def usage(prog: str, doc: str, section: str) -> str:
    """Return the ``--help`` text of a node: what it does, its parameters, how to pass them."""
    lines = [f'usage: {prog} [--help] [--ros-args [-p NAME:=VALUE] [--params-file FILE] '
             '[-r FROM:=TO] ...]', '', doc.strip(), '', 'parameters (name: type = default):']
    for spec in SECTIONS[section]:
        rng = spec.range_text()
        flags = ', read-only' if spec.read_only else ''
        lines.append(f'  {spec.name}: {spec.kind} = {spec.default!r}'
                     + (f'  {rng}' if rng else '') + flags)
        lines += textwrap.wrap(spec.description, 88, initial_indent='      ',
                               subsequent_indent='      ')
    lines += ['', 'examples:',
              f'  {prog} --ros-args --params-file config/scenarios/fig3a.yaml',
              f'  {prog} --ros-args -p mode:=lockstep -p use_sim_time:=true -r __ns:=/robot1',
              '', 'Unknown or invalid parameters, and params files that do not exist or do not '
              'parse, stop the node with one line "error: ..." and exit code 2.']
    return '\n'.join(lines)


def _split(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """Return (arguments before --ros-args, the ROS arguments)."""
    argv = list(argv)
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        return argv[:i], argv[i + 1:]
    return argv, []


def check_ros_arguments(ros_args: Sequence[str]) -> str | None:
    """Return a one-line problem with the params files among ``ros_args``, or None."""
    args = list(ros_args)
    for i, arg in enumerate(args):
        if arg != '--params-file':
            continue
        if i + 1 >= len(args):
            return '--params-file needs a FILE'
        path = args[i + 1]
        if not os.path.isfile(path):
            return f'params file {path}: no such file'
        try:
            with open(path, encoding='utf-8') as fh:
                data = yaml.safe_load(fh)
        except (OSError, yaml.YAMLError) as exc:
            first = ' '.join(str(exc).split())[:200]
            return f'params file {path}: cannot parse: {first}'
        if data is not None and not isinstance(data, dict):
            return f'params file {path}: expected a mapping of node names'
    return None


def make_executor(context=None):
    """Return the EventsExecutor when available (``AFR_EXECUTOR=single`` opts out)."""
    if os.environ.get('AFR_EXECUTOR', 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except ImportError:  # pragma: no cover - older rclpy
            pass
    return SingleThreadedExecutor(context=context)


def spin(executor, nodes: Sequence) -> None:
    """Spin until a node is done, running the nodes' fixed-rate cycles on their deadlines."""
    while rclpy.ok() and not any(node.done for node in nodes):
        now = time.monotonic_ns()
        ran, next_ns = False, None
        for node in nodes:
            for cycle in node.cycles:   # a cycle may be created later (plant start)
                if cycle.cancelled:
                    continue
                ran = cycle.run_due(now) or ran
                if next_ns is None or cycle.next_ns < next_ns:
                    next_ns = cycle.next_ns
        if ran:
            continue
        wait_s = 0.1 if next_ns is None else max(next_ns - now, 0) / 1e9
        executor.spin_once(timeout_sec=wait_s)


def _error(message: str) -> int:
    print(f'error: {" ".join(message.split())}', flush=True)
    return 2


def run_node(node_cls: Callable, args: Sequence[str] | None = None, *, prog: str = '',
             doc: str = '') -> int:
    """Run one node (see the module docstring); return the process exit code."""
    argv = list(sys.argv if args is None else [sys.argv[0], *args])
    own, ros_args = _split(argv[1:])
    prog = prog or os.path.basename(argv[0])
    if '-h' in own or '--help' in own:
        print(usage(prog, doc, node_cls.section))
        return 0
    problem = check_ros_arguments(ros_args)
    if problem:
        return _error(problem)
    stop: list[int] = []
    nodes: list = []

    def on_signal(signum: int, _frame) -> None:
        stop.append(signum)
        for running in nodes:
            running.on_signal(signum)

    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: B902 - rcl's RCLError: bad ROS arguments
        return _error(f'ROS arguments {" ".join(ros_args)}: {str(exc).splitlines()[0]}')
    node = None
    code = 0
    try:
        node = node_cls()
        nodes.append(node)
        executor = make_executor()
        executor.add_node(node)
        if not stop:
            spin(executor, nodes)
        code = int(node.exit_code)
    except ParameterError as exc:
        code = _error(f'invalid parameter {exc}')
    except ParameterException as exc:  # refused by a descriptor (type, range)
        code = _error(f'invalid parameter: {exc}')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            for step in (node.close, node.destroy_node):
                try:
                    step()
                except Exception:  # noqa: B902 - shutting down anyway
                    pass
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code
