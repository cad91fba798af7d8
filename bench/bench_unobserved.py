#!/usr/bin/env python3
"""
Benchmark the composed realtime graph with nothing reading its streams: its own figures.

``bench_realtime.py`` measures a run through the launcher's monitor, a best-effort reader
of the five streams in another process, and that reader costs the container a
shared-memory delivery per message (bench/README.md, session 14: the plant's cycle 47-54
us unwatched against 69-112 us watched).  This runs ``container --scenario fig3a``
(realtime, autostart) with only /diagnostics read, and reports what the nodes measure
themselves: the controller's ``period_jitter_p99_us`` and ``latency_p50_us`` /
``latency_p99_us`` (command publish time minus the stamp of the state it was built from,
paired exactly; over its last 4096 commands), its ``rate_hz``, ``stale_inputs`` and
``overruns``, every node's ``cycle_cost_us`` (p50/p99), and the container's CPU share
(cores, from /proc over the measured ``--duration``, after a second of warm-up).

Each of ``--runs`` rounds runs both arrangements one after the other: ``local`` (the
default, messages handed over in the process) and ``middleware`` (``--no-local-delivery``).
``--load N`` starts N busy processes beside them.  Prints one JSON object (progress on
stderr); timing figures of a shared machine, never test asserts.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / 'bench'))
sys.path.insert(0, str(REPO / 'test'))

from adaptive_friction_ros.launch.children import cpu_seconds, spawn, stop_group  # noqa: E402
from afr_testing import wait_for  # noqa: E402
from bench_realtime import (bench_ros_env, busy_processes, cycle_costs,  # noqa: E402
                            install_prefix)

ARRANGEMENTS = {'local': (), 'middleware': ('--no-local-delivery',)}
WARM_UP_S = 1.0


class DiagnosticsReader:
    """The last /diagnostics values of each status, read by one rclpy node."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node('bench_unobserved')
        self.last: dict[str, dict[str, str]] = {}
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._take, 50)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def _take(self, msg) -> None:
        for status in msg.status:
            self.last[status.name.split(':')[0].lstrip('/')] = {
                kv.key: kv.value for kv in status.values}

    def spin_for(self, seconds: float) -> None:
        """Take the reports for ``seconds``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for(self, condition, timeout_s: float, what: str) -> None:
        """Spin until ``condition()``; RuntimeError naming ``what`` after ``timeout_s``."""
        if not wait_for(condition, timeout_s=timeout_s, interval_s=0.05,
                        spin=lambda t: self.executor.spin_once(timeout_sec=t)):
            raise RuntimeError(f'{what} within {timeout_s:g} s')

    def close(self) -> None:
        """Destroy the node."""
        self.executor.shutdown()
        self.node.destroy_node()


def run_once(reader: DiagnosticsReader, log: Path, extra: tuple[str, ...],
             duration: float) -> dict:
    """Run the container (output in ``log``) for ``duration`` s measured; its figures."""
    exe = install_prefix() / 'lib' / 'adaptive_friction_ros' / 'container'
    child = spawn('container', [str(exe), '--scenario', 'fig3a', *extra], log)
    reader.last.clear()
    try:
        reader.wait_for(lambda: int(reader.last.get('controller', {}).get('commands', 0)) > 0
                        or not child.alive(), 60.0, 'no command reported')
        if not child.alive():
            raise RuntimeError(f'container exited {child.proc.returncode}:\n{child.tail()}')
        reader.spin_for(WARM_UP_S)
        cpu0, t0 = cpu_seconds(child.proc.pid), time.monotonic()
        reader.spin_for(duration)
        cpu1, wall = cpu_seconds(child.proc.pid), time.monotonic() - t0
        reader.spin_for(1.1)            # the reports of the last second
    finally:
        stop_group([child], 20.0, echo=lambda line: sys.stderr.write(line + '\n'))
    ctl = reader.last['controller']
    out = {key: float(ctl[key]) for key in ('rate_hz', 'period_jitter_p99_us',
                                            'latency_p50_us', 'latency_p99_us')}
    out.update({key: int(ctl[key]) for key in ('overruns', 'stale_inputs', 'commands')})
    out['cpu_share'] = round((cpu1 - cpu0) / wall, 4)
    out['cycle_cost_us'] = cycle_costs({'diagnostics': reader.last})
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the rounds and print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='measured s per run')
    parser.add_argument('--runs', type=int, default=3, help='rounds (default 3)')
    parser.add_argument('--load', type=int, default=0, metavar='N',
                        help='busy processes beside every run (default 0)')
    opts = parser.parse_args(argv)
    result: dict = {'load_average_1min': os.getloadavg()[0], 'load': opts.load,
                    'scenario': 'fig3a', 'duration_s': opts.duration, 'cpus': os.cpu_count(),
                    **{name: [] for name in ARRANGEMENTS}}
    with bench_ros_env() as env, busy_processes(opts.load), \
            tempfile.TemporaryDirectory() as tmp:
        os.environ.update(env)          # the container and this process's reader: one domain
        import rclpy
        rclpy.init()
        reader = DiagnosticsReader()
        try:
            for i in range(opts.runs):
                for name, extra in ARRANGEMENTS.items():
                    sys.stderr.write(f'-- round {i + 1}/{opts.runs}: {name}\n')
                    log = Path(tmp) / f'{name}_{i}.log'
                    result[name].append(run_once(reader, log, extra, opts.duration))
        finally:
            reader.close()
            rclpy.try_shutdown()
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
