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
  fixed-rate cycles run on their deadlines, woken by steady-clock timers;
* on the way out the node logs what it sent and is destroyed; the exit code is the node's
  ``exit_code`` (0 normally).
"""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import sys
import textwrap
import threading
from typing import Callable, Sequence

from adaptive_friction_ros.core.node_params import EXECUTORS
from adaptive_friction_ros.core.params import SECTIONS
from adaptive_friction_ros.core.paramspec import ParameterError
from adaptive_friction_ros.ros.local_delivery import LocalDelivery
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.utilities import get_default_context
import yaml

__all__ = ['run_node', 'run_nodes', 'usage', 'check_ros_arguments', 'make_executor',
           'executor_kind', 'fine_timer_slack', 'spin', 'young_garbage_only']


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


def make_executor(kind: str = EXECUTORS[0], context=None):
    """
    Return the executor ``kind`` names (the ``executor`` parameter: events or single).

    Both are driven through ``spin_until_future_complete`` with a timeout (:func:`spin`):
    the EventsExecutor's bare ``spin()`` does not return in this rclpy.
    """
    if kind not in EXECUTORS:
        raise ParameterError('executor', f'{kind!r} is not one of {", ".join(EXECUTORS)}')
    if kind == 'events':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except ImportError:  # pragma: no cover - older rclpy
            pass
    return SingleThreadedExecutor(context=context)


def spin(executor, nodes: Sequence, *, poll_s: float = 0.1) -> None:
    """
    Spin until every node is done.

    A node that is done runs no more cycles; the others may still be draining (the
    recorder empties its queues after a signal).  The nodes' fixed-rate cycles are woken
    by their steady-clock timers (:meth:`.LoopNode.create_cycle`), so the executor waits
    on its own queue; ``poll_s`` only bounds how long a signal waits to be seen.

    Each poll ends by a steady-clock timer completing the poll's future, not by
    ``spin_until_future_complete``'s timeout alone: the EventsExecutor checks its timeout
    only when its queue runs dry, and a lockstep chain, where every callback publishes the
    next message, keeps it full, so a signal was never seen (Ctrl-C did nothing while a
    lockstep graph ran).
    """
    poll: list[Future] = [Future()]

    def end_poll() -> None:
        if not poll[0].done():
            poll[0].set_result(None)
    steady = Clock(clock_type=ClockType.STEADY_TIME)
    timer = nodes[0].create_timer(poll_s, end_poll, clock=steady) if nodes else None
    polls = 0
    try:
        with young_garbage_only():
            while rclpy.ok() and not all(node.done for node in nodes):
                poll[0] = Future()   # the executor runs callbacks natively until it is done
                executor.spin_until_future_complete(poll[0], timeout_sec=poll_s)
                polls += 1
                # young generations every poll; now and then the objects kept since
                # start-up too (the frozen start-up objects are never scanned)
                gc.collect(2 if polls % _FULL_COLLECTION_POLLS == 0 else 1)
    finally:
        if timer is not None:
            nodes[0].destroy_timer(timer)


#: spin() collects every generation once per this many polls (about 10 s).
_FULL_COLLECTION_POLLS = 100


@contextlib.contextmanager
def young_garbage_only():
    """
    Keep Python's cyclic garbage collector off the start-up objects while the loop runs.

    The collector's automatic passes scan every object the process has ever kept (rclpy,
    numpy, the message classes): measured 0.3 ms for a young pass and 1-2 ms for a middle
    one inside a 1 ms cycle.  The loop itself makes no reference cycles (its objects are
    freed by reference counting; the tracked count stays flat with the collector off), so
    the start-up objects are frozen out of collection and the automatic passes are off;
    :func:`spin` collects the young generations (a few hundred objects) explicitly between
    waits, and every generation but the frozen one every ~10 s, so a cycle made by a rare
    path (a parameter change, an error, a library's cache) is still freed.
    """
    gc.collect()
    gc.freeze()
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
        gc.unfreeze()


def fine_timer_slack() -> bool:
    """
    Ask Linux for 1 ns timer slack in this thread (and the threads it starts from now).

    A normal thread's timed waits may end up to 50 us late (the default slack), which adds
    straight to every cycle's wake-up; the middleware's threads are created after this.
    Returns whether it was granted (False off Linux).
    """
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_TIMERSLACK, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return False


_PR_SET_TIMERSLACK = 29


def executor_kind(nodes: Sequence) -> str:
    """Return the executor every node asks for (raise ParameterError if they differ)."""
    kinds = {node.get_fully_qualified_name(): node.parameters.values['executor']
             for node in nodes}
    if len(set(kinds.values())) > 1:
        raise ParameterError('executor', 'the nodes of one process ask for different '
                             'executors (' + ', '.join(f'{n}: {k}' for n, k in kinds.items())
                             + '); one process spins one executor')
    return next(iter(kinds.values()), EXECUTORS[0])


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
    return run_nodes([node_cls], argv)


def run_nodes(factories: Sequence[Callable], argv: Sequence[str], *,
              helpers: Sequence[Callable] = (), local_delivery: bool = False) -> int:
    """
    Run the nodes ``factories`` make, in one process on one executor; return the exit code.

    ``argv`` is the process's command line (program name first); its ROS arguments apply
    to every node (a params file keyed by node name gives each its own section).  The
    exit code is the first non-zero ``exit_code`` of the nodes, else 0.  ``helpers`` make
    objects that serve the nodes' run without being one of them (the container's
    :class:`~adaptive_friction_ros.launch.stream_tap.StreamTap`): each has a ``control``
    node spun on the same executor and a ``close()``; they do not decide when the run ends.
    """
    argv = list(argv)
    _, ros_args = _split(argv[1:])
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
    fine_timer_slack()
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: B902 - rcl's RCLError: bad ROS arguments
        return _error(f'ROS arguments {" ".join(ros_args)}: {str(exc).splitlines()[0]}')
    code = 0
    executor = None
    extras: list = []
    context = get_default_context()
    if local_delivery:
        LocalDelivery.enable(context)
    try:
        for factory in factories:
            nodes.append(factory())
        extras = [make() for make in helpers]
        executor = make_executor(executor_kind(nodes))
        for node in nodes + [extra.control for extra in extras]:
            executor.add_node(node)
        if not stop:
            spin(executor, nodes)
        code = next((int(n.exit_code) for n in nodes if n.exit_code), 0)
    except ParameterError as exc:
        code = _error(f'invalid parameter {exc}')
    except ParameterException as exc:  # refused by a descriptor (type, range)
        code = _error(f'invalid parameter: {exc}')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            for step in (node.close, node.destroy_node):
                try:
                    step()
                except Exception:  # noqa: B902 - shutting down anyway
                    pass
        for extra in extras:
            extra.close()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
        LocalDelivery.disable(context)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code
