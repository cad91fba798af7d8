"""
Run metrics: the ``metrics.json`` object of docs/CONTRACTS.md, computed from a :class:`Trace`.

Per joint (arrays in ``joints`` order), with e = x - xd:

* ``rms_error``, ``rms_error_second_half``: RMS of e over the run / its second half;
* ``max_abs_error_last_period``: max |e| over the last reference period;
* ``steady_state_error``: square-wave references only, the mean |e| over the last 10 % of
  every half period (null otherwise);
* ``khat_final``, ``kc_final``: last estimate and true level;
* ``khat_settling_time_s``: first time after which |khat - kc| <= 5 % kc for good
  (null = never);
* ``effort_rms``: RMS of the command;
* ``reversals_per_s``: velocity sign changes per second over the last 2 s;
* chatter, over the last 2 s: ``friction_reversals_per_s``, the steps per second whose
  command changes by more than khat (a reversal of the friction term khat s moves the
  command by 2 khat; a reference step counts too), and ``effort_hf_rms``, the RMS of the
  command's content above :data:`CHATTER_HZ` (N; its spectrum, mean removed).
"""

from __future__ import annotations

import math
from typing import Any

from adaptive_friction_ros.core.references import square_half_period
from adaptive_friction_ros.core.trace import Trace
import numpy as np

__all__ = ['CHATTER_HZ', 'compute_metrics', 'effort_hf_rms', 'friction_reversal_steps',
           'friction_reversals_per_s', 'settling_time', 'steady_state_error', 'rms']

#: The frequency above which the command's content is chatter (``effort_hf_rms``), Hz: well
#: above the closed loop's bandwidth (14 rad/s for the paper's gains) and the references'.
CHATTER_HZ = 50.0


def _clean(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def rms(values: np.ndarray) -> float:
    """Root mean square of ``values`` (nan for an empty array)."""
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else math.nan


def friction_reversal_steps(u: np.ndarray, khat: np.ndarray) -> np.ndarray:
    """
    Return the steps k >= 1 where the friction term reversed: |u_k - u_{k-1}| > |khat_k|.

    A reversal of the compensation khat sgn(.) moves the command by 2 khat; no smooth motion
    of a 1 kHz loop moves it by khat in one step.
    """
    return np.flatnonzero(np.abs(np.diff(u)) > np.abs(khat[1:])) + 1


def friction_reversals_per_s(u: np.ndarray, khat: np.ndarray, span_s: float) -> float | None:
    """Return the steps per second where |u_k - u_{k-1}| > khat_k, over ``span_s`` seconds."""
    if span_s <= 0.0 or u.size < 2:
        return None
    return int(friction_reversal_steps(u, khat).size) / span_s


def effort_hf_rms(u: np.ndarray, dt: float, *, above_hz: float = CHATTER_HZ) -> float | None:
    """
    Return the RMS of ``u``'s content above ``above_hz`` (Parseval over its real FFT).

    The mean is removed first (it sits at 0 Hz); a bin exactly at ``above_hz`` (>= 0) is
    not counted.
    """
    if not above_hz >= 0.0:
        raise ValueError(f'above_hz must be >= 0 Hz, got {above_hz!r}')
    n = u.size
    if n < 2 or dt <= 0.0:
        return None
    spectrum = np.fft.rfft(u - np.mean(u))
    freq = np.fft.rfftfreq(n, dt)
    power = np.abs(spectrum) ** 2
    power[1:] *= 2.0                         # the negative frequencies
    if n % 2 == 0:
        power[-1] /= 2.0                     # the Nyquist bin has no twin
    return float(np.sqrt(np.sum(power[freq > above_hz]) / n / n))


def settling_time(t: np.ndarray, khat: np.ndarray, kc: np.ndarray, *,
                  tolerance: float = 0.05) -> float | None:
    """First time after which |khat - kc| <= tolerance * |kc| holds to the end, else None."""
    bad = np.abs(khat - kc) > tolerance * np.abs(kc)
    if not bad.size or bad[-1]:
        return None
    idx = np.flatnonzero(bad)
    return float(t[0]) if idx.size == 0 else float(t[idx[-1] + 1])


def steady_state_error(t: np.ndarray, err: np.ndarray, half_period: float,
                       dt: float = 0.0) -> float | None:
    """
    Mean |e| over the last 10 % of every complete half period of a square wave.

    Row k covers [t_k, t_k + dt): a half period is complete when the run reaches its end,
    so the last one counts in a run of a whole number of half periods.
    """
    if half_period <= 0.0 or not t.size:
        return None
    # the slack is relative: an absolute 1e-12 s is below the rounding of t past ~1e4 s,
    # where a row starting a half period would then read as its very end
    phase = np.mod(t + 1e-9 * half_period, half_period) / half_period
    end = t[-1] + max(float(dt), 0.0)
    whole = t < (np.floor((end + 1e-9 * half_period) / half_period) * half_period)
    mask = (phase >= 0.9) & whole
    if not mask.any():
        mask = phase >= 0.9
    return float(np.mean(np.abs(err[mask]))) if mask.any() else None


def compute_metrics(trace: Trace, *, source: str, mode: str,
                    timing: dict[str, Any] | None = None) -> dict[str, Any]:
    """Return the metrics.json object of a run (see the module docstring)."""
    t = trace.t
    err = trace.error
    n = len(trace.joints)
    duration = float(t[-1] - t[0] + trace.dt) if t.size else 0.0
    ref = trace.meta.get('reference') or {}
    half = square_half_period(ref)
    period = max(ref.get('period', [0.0]) or [0.0]) if ref else 0.0
    second_half = trace.window(t[0] + 0.5 * duration) if t.size else t.astype(bool)
    last_period = trace.window(t[-1] + trace.dt - period) if (t.size and period > 0) \
        else np.ones_like(t, dtype=bool)
    last2 = trace.window(t[-1] + trace.dt - 2.0) if t.size else t.astype(bool)
    span2 = min(2.0, duration)
    out: dict[str, Any] = {
        'scenario': trace.scenario, 'source': source, 'mode': mode,
        'duration_s': duration, 'dt_s': float(trace.dt), 'joints': list(trace.joints),
        'rms_error': [], 'rms_error_second_half': [], 'max_abs_error_last_period': [],
        'steady_state_error': [], 'khat_final': [], 'kc_final': [],
        'khat_settling_time_s': [], 'effort_rms': [], 'reversals_per_s': [],
        'friction_reversals_per_s': [], 'effort_hf_rms': [],
    }
    for j in range(n):
        e = err[:, j]
        out['rms_error'].append(_clean(rms(e)))
        out['rms_error_second_half'].append(_clean(rms(e[second_half])))
        out['max_abs_error_last_period'].append(
            _clean(float(np.max(np.abs(e[last_period]))) if last_period.any() else math.nan))
        out['steady_state_error'].append(
            None if half is None else _clean(steady_state_error(t, e, half, trace.dt)))
        out['khat_final'].append(_clean(float(trace.khat[-1, j])) if t.size else None)
        out['kc_final'].append(_clean(float(trace.kc[-1, j])) if t.size else None)
        out['khat_settling_time_s'].append(settling_time(t, trace.khat[:, j], trace.kc[:, j]))
        out['effort_rms'].append(_clean(rms(trace.u[:, j])))
        signs = np.sign(trace.v[last2, j])
        signs = signs[signs != 0]
        flips = int(np.count_nonzero(signs[1:] != signs[:-1])) if signs.size > 1 else 0
        out['reversals_per_s'].append(flips / span2 if span2 > 0 else None)
        out['friction_reversals_per_s'].append(
            friction_reversals_per_s(trace.u[last2, j], trace.khat[last2, j], span2))
        out['effort_hf_rms'].append(_clean(effort_hf_rms(trace.u[last2, j], float(trace.dt))))
    if timing is not None:
        out['timing'] = dict(timing)
    return out
