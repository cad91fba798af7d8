"""
The run figures (adaptive_friction_ros/plots.py): the effort panel shows the chatter.

Each friction-term reversal (a step where the command moves by more than khat) is marked on
the effort panel, undecimated, and the panel states the last 2 s's reversals per second
and the effort's RMS above CHATTER_HZ, the two chatter metrics of metrics.json.  The units
come from the plant's model (guessed by joint count for an MJCF plant).
"""

from __future__ import annotations

from types import SimpleNamespace

from adaptive_friction_ros import plots
from adaptive_friction_ros.core.trace import FIELDS, Trace
import numpy as np
import pytest


def _trace(u: np.ndarray, khat: float, dt: float = 1e-3) -> Trace:
    n = u.size
    rows = {name: [0.0] * n for name in FIELDS}
    rows['u'], rows['khat'] = list(u), [khat] * n
    rows['t'] = [k * dt for k in range(n)]
    return Trace.from_rows(scenario='chatter', joints=['joint1'], dt=dt, rows=rows)


def test_effort_panel_marks_every_reversal_and_states_the_rates(tmp_path, monkeypatch):
    # 3 s at 1 kHz: a 50 N friction term flipping every 100th step over the last 2 s
    # (10 reversals a second), on a 1 Hz sine that never moves u by khat in a step
    n = 3000
    t = np.arange(n) * 1e-3
    u = 5.0 * np.sin(2 * np.pi * t)
    sign = np.where((np.arange(n) // 100) % 2 == 0, 1.0, -1.0)
    u[1000:] += 50.0 * sign[1000:]
    # the switch-on at k = 1000 (a 50 N step), then every flip: k = 1100, 1200, ..., 2900
    want = [1000] + [k for k in range(1001, n) if sign[k] != sign[k - 1]]
    assert len(want) == 20
    captured = {}

    def finish(fig, axes, path):    # keep the effort panel's axes for the checks below
        captured[path.name] = axes[0]
        return path
    monkeypatch.setattr(plots, '_finish', finish)
    plots.write_figures(_trace(u, 50.0), tmp_path)
    ax = captured['effort.png']
    marks = [line for line in ax.get_lines() if line.get_marker() == '|']
    assert len(marks) == 1
    np.testing.assert_allclose(marks[0].get_xdata(), t[want])
    np.testing.assert_allclose(marks[0].get_ydata(), u[want])
    text = ' '.join(x.get_text() for x in ax.texts)
    # the last 2 s are steps 1000-2999; the first step's change is from outside them, so the
    # window counts the 19 flips: 9.5 per second
    assert 'last 2 s: 9.5 reversals/s' in text, text
    assert 'RMS above 50 Hz' in text


def test_effort_panel_of_a_smooth_command_has_no_marks(tmp_path, monkeypatch):
    t = np.arange(2000) * 1e-3
    captured = {}
    monkeypatch.setattr(plots, '_finish',
                        lambda fig, axes, path: captured.setdefault(path.name, axes[0]))
    plots.write_figures(_trace(60.0 * np.sin(2 * np.pi * t), 50.0), tmp_path)
    ax = captured['effort.png']
    assert not [line for line in ax.get_lines() if line.get_marker() == '|']
    assert 'last 2 s: 0 reversals/s' in ' '.join(x.get_text() for x in ax.texts)


@pytest.mark.parametrize('plant, joints, units', [
    ({'model': 'single_mass'}, ['a', 'b'], ('m', 'N')),
    ({'model': 'two_link'}, ['a', 'b'], ('rad', 'N m')),
    # an MJCF plant keeps the default model single_mass, which says nothing about it
    ({'model': 'single_mass', 'backend': 'mujoco'}, ['a', 'b', 'c'], ('rad', 'N m')),
    ({'model': 'single_mass', 'backend': 'mujoco'}, ['a'], ('m', 'N')),
])
def test_units_follow_the_plant(plant, joints, units):
    assert plots.units_for(SimpleNamespace(joints=joints, meta={'plant': plant})) == units
