"""Small pieces shared by the command-line tools (no rclpy)."""

from __future__ import annotations

import json
import math
from pathlib import Path
import sys
from typing import Any, NoReturn

__all__ = ['fail', 'write_json', 'ProgressBar']


def fail(prog: str, message: str, *, code: int = 2) -> NoReturn:
    """Print ``prog: error: message`` on one line to stderr and exit with ``code``."""
    print(f'{prog}: error: {message}', file=sys.stderr)
    raise SystemExit(code)


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def write_json(path: Path, data: Any) -> Path:
    """Write ``data`` as indented JSON (non-finite floats become null); return the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_finite(data), indent=2) + '\n')
    return path


class ProgressBar:
    """Progress on stderr: a bar on a terminal, a line every 20 % otherwise."""

    def __init__(self, label: str, *, stream=None) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, 'isatty', lambda: False)())
        self._last = -1

    def __call__(self, done: int, total: int) -> None:
        """Report ``done`` of ``total`` steps."""
        pct = int(100 * done / max(total, 1))
        if self.tty:
            bar = '#' * (pct // 5)
            self.stream.write(f'\r{self.label} [{bar:<20}] {pct:3d}%')
            if done >= total:
                self.stream.write('\n')
        elif pct // 20 != self._last // 20 or done >= total:
            self.stream.write(f'{self.label}: {pct}%\n')
        self._last = pct
        self.stream.flush()
