#!/usr/bin/env python3
"""
Benchmark the set-up costs: colcon build time and interpreter / rclpy start-up.

Prints one JSON object: ``colcon_build_s`` (plain install into a temp dir),
``python_start_s`` (bare interpreter, includes the ROS wheels' re-exec), ``rclpy_init_s``
(import rclpy + init + one node + shutdown, in a fresh process), all medians in seconds.
"""

from __future__ import annotations

import json
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'test'))

from afr_testing import colcon_build  # noqa: E402


def timed(cmd: list[str], *, repeat: int) -> float:
    """Return the median wall time in seconds of running ``cmd`` ``repeat`` times."""
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, timeout=120)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def main() -> int:
    """Run the measurements and print the JSON object."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        colcon_build(Path(tmp), symlink_install=False)
        build_s = time.perf_counter() - start
    init = ('import rclpy; rclpy.init(); n = rclpy.create_node("bench_probe"); '
            'n.destroy_node(); rclpy.shutdown()')
    result = {
        'colcon_build_s': round(build_s, 3),
        'python_start_s': round(timed([sys.executable, '-c', 'pass'], repeat=5), 4),
        'rclpy_init_s': round(timed([sys.executable, '-c', init], repeat=5), 4),
    }
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
