"""
The chatter metrics of metrics.json on signals worked out by hand.

``friction_reversals_per_s``: steps whose command changes by more than khat;
``effort_hf_rms``: the RMS of the command's content above 50 Hz (a sine's RMS is its
amplitude / sqrt 2, so a 10 Hz and a 200 Hz sine tell the cut apart).
"""

from __future__ import annotations

import math

from adaptive_friction_ros.core.metrics import (CHATTER_HZ, compute_metrics, effort_hf_rms,
                                                friction_reversal_steps,
                                                friction_reversals_per_s)
from adaptive_friction_ros.core.trace import Trace
import numpy as np
import pytest


def test_reversals_count_command_changes_larger_than_khat():
    khat = np.full(6, 10.0)
    # changes: +25 (a reversal: 2 khat), -1, +10 (= khat: not more), -25, +11
    u = np.array([-12.0, 13.0, 12.0, 22.0, -3.0, 8.0])
    assert friction_reversals_per_s(u, khat, 0.5) == pytest.approx(3 / 0.5)
    assert friction_reversals_per_s(u, -khat, 0.5) == pytest.approx(3 / 0.5)   # |khat|
    assert friction_reversals_per_s(u[:1], khat[:1], 0.5) is None
    assert friction_reversals_per_s(u, khat, 0.0) is None
    # the steps themselves (the effort figure marks them): the change into step k
    assert friction_reversal_steps(u, khat).tolist() == [1, 4, 5]
    # khat is taken at the step the change ends in: a larger khat there hides step 4
    assert friction_reversal_steps(u, np.array([10.0, 10, 10, 10, 30, 10])).tolist() == [1, 5]
    assert friction_reversal_steps(u[:1], khat[:1]).size == 0


def test_hf_rms_keeps_only_what_is_above_the_cut():
    dt = 1e-3
    t = np.arange(2000) * dt
    low, high = 4.0 * np.sin(2 * np.pi * 10.0 * t), 3.0 * np.sin(2 * np.pi * 200.0 * t)
    assert CHATTER_HZ == 50.0
    assert effort_hf_rms(7.0 + low + high, dt) == pytest.approx(3.0 / math.sqrt(2), rel=1e-9)
    assert effort_hf_rms(7.0 + low, dt) == pytest.approx(0.0, abs=1e-9)
    both = effort_hf_rms(low + high, dt, above_hz=5.0)
    assert both == pytest.approx(5.0 / math.sqrt(2), rel=1e-9)     # sqrt(4^2 + 3^2) / sqrt 2
    for cut in (0.0, 0.5):                    # everything but the mean (0 Hz)
        assert effort_hf_rms(7.0 + low + high, dt, above_hz=cut) == \
            pytest.approx(5.0 / math.sqrt(2), rel=1e-9)
    # the Nyquist bin (500 Hz at 1 ms) has no twin: an alternating +-1 has RMS 1
    assert effort_hf_rms(np.where(np.arange(2000) % 2, 1.0, -1.0), dt) == pytest.approx(1.0)
    assert effort_hf_rms(np.ones(1), dt) is None and effort_hf_rms(low, 0.0) is None


def test_reversals_of_a_two_sample_window():
    assert friction_reversals_per_s(np.array([0.0, 100.0]), np.array([10.0, 10.0]), 1.0) == 1.0


def test_hf_rms_on_short_signals_and_at_the_cut():
    dt = 1e-3
    # two samples: one bin at 500 Hz (Nyquist), RMS of +-1 is 1
    assert effort_hf_rms(np.array([1.0, -1.0]), dt) == pytest.approx(1.0)
    # ten samples: bins at 100 Hz steps, the first one (100 Hz) is above the cut and
    # counts twice (its negative twin)
    t = np.arange(10) * dt
    assert effort_hf_rms(2.0 * np.cos(2 * np.pi * 100.0 * t), dt) == \
        pytest.approx(2.0 / math.sqrt(2), rel=1e-12)
    # twenty samples: a bin exactly at 50 Hz is not counted
    t = np.arange(20) * dt
    assert effort_hf_rms(np.cos(2 * np.pi * 50.0 * t), dt) == pytest.approx(0.0, abs=1e-12)
    assert effort_hf_rms(np.cos(2 * np.pi * 50.0 * t), dt, above_hz=49.0) == \
        pytest.approx(1.0 / math.sqrt(2), rel=1e-12)
    with pytest.raises(ValueError, match=r'^above_hz must be >= 0 Hz, got -1\.0$'):
        effort_hf_rms(t, dt, above_hz=-1.0)


def test_metrics_json_has_them_over_the_last_two_seconds():
    dt = 1e-3
    t = np.arange(4000) * dt
    n = t.size
    # the first 2 s chatter (+-60 every step), the last 2 s only a 200 Hz ripple of 3 N
    u = np.where(t < 2.0, np.where(np.arange(n) % 2, 60.0, -60.0),
                 3.0 * np.sin(2 * np.pi * 200.0 * t))[:, None]
    zeros = np.zeros((n, 1))
    tr = Trace(scenario='synthetic', joints=['j'], dt=dt, t=t, x=zeros, v=zeros, xd=zeros,
               vd=zeros, ad=zeros, khat=np.full((n, 1), 50.0), kc=np.full((n, 1), 50.0), u=u,
               meta={})
    m = compute_metrics(tr, source='offline', mode='offline')
    assert m['friction_reversals_per_s'] == [0.0]
    assert m['effort_hf_rms'][0] == pytest.approx(3.0 / math.sqrt(2), rel=1e-6)
