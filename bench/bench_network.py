#!/usr/bin/env python3
"""
Benchmark the loop across two emulated hosts joined by a veth pair.

Plant and reference run on one host, estimator and controller on the other; each host is
a network namespace.  Needs root and ``ip`` (iproute2); without them it prints
``{"skipped": "..."}``.  Discovery is ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (multicast
over the veth), and the middleware is told to use UDP only
(``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``): two real machines share no memory, so Fast DDS's
shared-memory transport would hide the network.  On "host B" ``container --scenario fig3a
--nodes estimator,controller`` runs; on "host A" ``launcher --scenario fig3a --mode
realtime --compose --external estimator,controller`` starts plant and reference, waits for
B's nodes, runs and measures (both hosts read one clock, so the latency is exact).  The
same split on the loopback of one namespace (``loopback_split``, UDP too) isolates what the
veth adds.

Per entry: the realtime timing of metrics.json, khat settling, and the CPU share of each
side.  Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'test'))
sys.path.insert(0, str(REPO / 'bench'))

from adaptive_friction_ros.launch.children import cpu_seconds  # noqa: E402
from bench_realtime import (bench_ros_env, install_prefix, realtime_figures,  # noqa: E402
                            run_launcher)

HOST_A, HOST_B = 'afr-bench-a', 'afr-bench-b'
ADDR_A, ADDR_B = '10.213.0.1/24', '10.213.0.2/24'


def _ip(*args: str) -> None:
    subprocess.run(['ip', *args], check=True, capture_output=True, text=True)


def make_hosts() -> None:
    """Create the two namespaces, the veth pair, addresses and a multicast route."""
    remove_hosts()
    _ip('netns', 'add', HOST_A)
    _ip('netns', 'add', HOST_B)
    _ip('link', 'add', 'afr-veth-a', 'type', 'veth', 'peer', 'name', 'afr-veth-b')
    for ns, dev, addr in ((HOST_A, 'afr-veth-a', ADDR_A), (HOST_B, 'afr-veth-b', ADDR_B)):
        _ip('link', 'set', dev, 'netns', ns)
        _ip('-n', ns, 'addr', 'add', addr, 'dev', dev)
        _ip('-n', ns, 'link', 'set', dev, 'up')
        _ip('-n', ns, 'link', 'set', 'lo', 'up')
        _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', dev)   # SPDP multicast


def remove_hosts() -> None:
    """Delete the namespaces (the veth pair goes with them)."""
    for ns in (HOST_A, HOST_B):
        subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)


def _in(ns: str | None) -> list[str]:
    """Return the command prefix that runs a command on host ``ns`` (None: here)."""
    return ['ip', 'netns', 'exec', ns] if ns else []


def split_run(env: dict, out: Path, duration: float,
              hosts: tuple[str | None, str | None]) -> dict:
    """Run the split loop once (B's container, then A's launcher); return its figures."""
    exe = install_prefix() / 'lib' / 'adaptive_friction_ros'
    b_cmd = [*_in(hosts[1]), str(exe / 'container'), '--scenario', 'fig3a', '--nodes',
             'estimator,controller']
    b_log = open(out.with_suffix('.b.log'), 'wb')
    b = subprocess.Popen(b_cmd, env=env, stdout=b_log, stderr=subprocess.STDOUT,
                         start_new_session=True)
    b_start = time.monotonic()
    try:
        args = ['--scenario', 'fig3a', '--mode', 'realtime', '--duration', str(duration),
                '--compose', '--external', 'estimator,controller']
        metrics, graph, _ = run_launcher(env, out, *args, wrap=_in(hosts[0]))
        b_cpu = cpu_seconds(b.pid)
        figures = realtime_figures(metrics, graph)
        # host B's container over its whole life (its start-up included)
        figures['cpu_share']['host_b_container'] = (
            None if b_cpu is None else round(b_cpu / (time.monotonic() - b_start), 4))
        return figures
    finally:
        os.killpg(b.pid, signal.SIGINT)
        try:
            b.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(b.pid, signal.SIGKILL)
            b.wait()
        b_log.close()


def main(argv: list[str] | None = None) -> int:
    """Run the split loop on the loopback and across the veth; print the JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='realtime run, s')
    opts = parser.parse_args(argv)
    if os.geteuid() != 0 or shutil.which('ip') is None:
        print(json.dumps({'skipped': 'needs root and iproute2 (ip netns) for the veth pair'}))
        return 0
    result: dict = {'load_average_1min': os.getloadavg()[0], 'duration_s': opts.duration,
                    'transport': 'UDPv4', 'discovery': 'SUBNET'}
    with bench_ros_env() as env, tempfile.TemporaryDirectory() as tmp:
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
        sys.stderr.write('-- loopback_split\n')
        result['loopback_split'] = split_run(env, Path(tmp) / 'loopback', opts.duration,
                                             (None, None))
        make_hosts()
        try:
            time.sleep(0.5)
            sys.stderr.write('-- veth_split\n')
            result['veth_split'] = split_run(env, Path(tmp) / 'veth', opts.duration,
                                             (HOST_A, HOST_B))
        finally:
            remove_hosts()
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
