"""
``container``: the graph's nodes composed in one process, on one executor.

As a ROS component container does with components: ``plant``, ``reference``,
``estimator`` and ``controller`` (and, on request, ``recorder``) are the same node classes as
the stand-alone executables, with the same names, topics, services and parameters, created
in one process and spun by one executor (the ``executor`` parameter every node carries;
they must agree).  Messages still go through the middleware, so ``ros2 topic echo``, a
recorder in another process and ``analyze`` see the same graph; what composition saves is
the process hops (one wake-up per message instead of one per process) and four
interpreters' worth of CPU.  In realtime the nodes also hand their messages to each other
directly (:mod:`adaptive_friction_ros.ros.local_delivery`, as rclcpp's intra-process
communication), so a cycle's state, estimate and command run in the executor event of the
plant's timer; ``--no-local-delivery`` leaves every message to the middleware.

``container [--scenario NAME|FILE] [--nodes plant,reference,estimator,controller[,recorder]]
[--ros-args ...]``: the ROS arguments apply to every node (``-r __ns:=/robot1``,
``--params-file``; a params file keyed by node name gives each its own values).  With
``--scenario`` the scenario file is the first params file (later ones override it);
``ros2 run adaptive_friction_ros container --scenario fig3a`` runs fig3a in realtime until
Ctrl-C.  ``launcher --compose`` runs one of these instead of one process per node; in
lockstep it adds ``--observe FILE``, so the run's streams are read in this process
(:mod:`.stream_tap`) rather than by the launcher's monitor in another.
"""

from __future__ import annotations

import os
import sys
from typing import Callable, Sequence

__all__ = ['main', 'node_factories', 'NODE_NAMES', 'DEFAULT_NODES', 'parse_nodes']

#: What ``--nodes`` may name, in the order they are created.
NODE_NAMES = ('plant', 'reference', 'estimator', 'controller', 'recorder')
DEFAULT_NODES = NODE_NAMES[:4]

USAGE = """usage: container [--help] [--scenario NAME|FILE] [--nodes NAME,NAME,...] \
[--no-local-delivery] [--ros-args ...]

Run the graph's nodes in one process on one executor (a component container).

options:
  --scenario NAME|FILE  a scenario (config/scenarios/NAME.yaml, or a YAML path) passed to
                        every node as the first params file
  --nodes LIST          comma-separated nodes to compose, from: {names}
                        (default: {default})
  --no-local-delivery   realtime: deliver messages between these nodes through the
                        middleware only (by default each is also handed to the readers
                        in this process directly, in the publishing callback's event)
  --observe FILE        also read the run's five streams in this process and write them
                        to FILE on a call of observer/dump (what `launcher --compose`
                        uses in lockstep; see adaptive_friction_ros.launch.stream_tap)
  --ros-args ...        ROS arguments for every node: -p NAME:=VALUE, --params-file FILE,
                        -r FROM:=TO (-r __ns:=/robot1 moves the whole graph)

Each node's parameters are those of its own executable (see `plant --help`, ...); the
`executor` parameter (events or single) must be the same for every node.

examples:
  container --scenario fig3a
  container --scenario fig6 --ros-args --params-file config/realtime.yaml -r __ns:=/robot1
  container --nodes estimator,controller --ros-args --params-file my_robot.yaml

Unknown options, nodes or parameters and params files that do not exist or do not parse
stop the container with one line "error: ..." and exit code 2."""


def node_factories() -> dict[str, Callable]:
    """Return node name -> node class (imported on use: ``--help`` needs no rclpy)."""
    from adaptive_friction_ros.nodes.controller import ControllerNode
    from adaptive_friction_ros.nodes.estimator import EstimatorNode
    from adaptive_friction_ros.nodes.recorder import Recorder
    from adaptive_friction_ros.nodes.reference import ReferenceNode
    from sim_plant.plant_node import PlantNode
    return {'plant': PlantNode, 'reference': ReferenceNode, 'estimator': EstimatorNode,
            'controller': ControllerNode, 'recorder': Recorder}


def parse_nodes(text: str) -> list[str]:
    """Return the node names of a ``--nodes`` list (raise ValueError naming the bad one)."""
    names = [n.strip() for n in text.split(',') if n.strip()]
    unknown = [n for n in names if n not in NODE_NAMES]
    if unknown:
        raise ValueError(f'unknown node(s) {", ".join(unknown)}; known: {", ".join(NODE_NAMES)}')
    if len(set(names)) != len(names):
        raise ValueError(f'a node named twice in {text!r}')
    if not names:
        raise ValueError('--nodes needs at least one node')
    return sorted(names, key=NODE_NAMES.index)


def _error(message: str) -> int:
    print(f'error: {message}', flush=True)
    return 2


def main(args: Sequence[str] | None = None) -> int:
    """Run the composed nodes until Ctrl-C; return the exit code."""
    argv = list(sys.argv if args is None else [sys.argv[0], *args])
    if '--ros-args' in argv[1:]:
        cut = argv.index('--ros-args', 1)
        own, ros_args = argv[1:cut], argv[cut + 1:]
    else:
        own, ros_args = argv[1:], []
    if '-h' in own or '--help' in own:
        print(USAGE.format(names=', '.join(NODE_NAMES), default=','.join(DEFAULT_NODES)))
        return 0
    names, scenario, observe = list(DEFAULT_NODES), None, None
    local_delivery = True
    i = 0
    while i < len(own):
        opt = own[i]
        if opt == '--no-local-delivery':
            local_delivery = False
            i += 1
            continue
        if opt in ('--nodes', '--scenario', '--observe') and i + 1 < len(own):
            value = own[i + 1]
            i += 2
        elif opt.startswith(('--nodes=', '--scenario=', '--observe=')):
            opt, value = opt.split('=', 1)
            i += 1
        else:
            return _error(f'unknown argument {opt!r} (see container --help)')
        if opt == '--nodes':
            try:
                names = parse_nodes(value)
            except ValueError as exc:
                return _error(str(exc))
        elif opt == '--observe':
            if not os.path.isdir(os.path.dirname(os.path.abspath(value))):
                return _error(f'--observe {value}: its directory does not exist')
            observe = value
        else:
            scenario = value
    if scenario is not None:
        from adaptive_friction_ros.core.scenarios import load_scenario, ScenarioError
        try:
            path = load_scenario(scenario).path
        except ScenarioError as exc:
            return _error(f'scenario {scenario}: {exc}')
        ros_args = ['--params-file', str(path), *ros_args]
    from adaptive_friction_ros.ros.runner import run_nodes
    table = node_factories()
    helpers = []
    if observe is not None:
        from adaptive_friction_ros.launch.stream_tap import StreamTap
        helpers.append(lambda: StreamTap(observe))
    return run_nodes([table[n] for n in names],
                     [os.path.basename(argv[0]) or 'container', '--ros-args', *ros_args],
                     helpers=helpers, local_delivery=local_delivery)


if __name__ == '__main__':
    raise SystemExit(main())
