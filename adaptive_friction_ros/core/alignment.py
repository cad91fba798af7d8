"""
Aligning recorded message streams to the steps of a run, and the loop's timing figures.

Shared by the bag reader (``analyze``) and the launcher's monitor, so a run observed live
and the same run read back from its bag give the same rows and the same ``timing``.

Rows: row k of a run is state k.  In lockstep every writer publishes exactly once per step,
so the k-th message of a topic belongs to row k (:func:`by_order`; :func:`by_sequence` when
the writers' sequence numbers are known).  In realtime the
messages of a topic are matched to a row by time: row k takes the last message that arrived
before state k + 1 did (:func:`latest_before`), i.e. what the graph computed from state k.

Timing (metrics.json ``timing``, realtime): from the arrival times of the commands and of
the states and the states' stamps (:func:`loop_timing`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ['by_order', 'by_sequence', 'latest_before', 'next_arrivals', 'loop_timing']


def by_order(count: int, rows: int) -> np.ndarray:
    """Return the message index of each of ``rows`` rows (-1 where ``count`` runs out)."""
    idx = np.full(rows, -1, dtype=np.int64)
    m = min(rows, count)
    idx[:m] = np.arange(m)
    return idx


def by_sequence(sequence_numbers: np.ndarray, rows: int) -> np.ndarray:
    """
    Return the message index of each row from the writer's publication sequence numbers.

    A writer numbers its messages 1, 2, ...; in lockstep message n belongs to row n - 1, so
    a message lost on the way leaves its row without one (-1) instead of shifting the rest.
    """
    idx = np.full(rows, -1, dtype=np.int64)
    for i, seq in enumerate(np.asarray(sequence_numbers, dtype=np.int64)):
        if 1 <= seq <= rows:
            idx[seq - 1] = i
    return idx


def next_arrivals(state_times: np.ndarray) -> np.ndarray:
    """Return, per row, the arrival time of the next state (the last row: int64 max)."""
    state_times = np.asarray(state_times, dtype=np.int64)
    out = np.empty(state_times.size, dtype=np.int64)
    out[:-1] = state_times[1:]
    if out.size:
        out[-1] = np.iinfo(np.int64).max
    return out


def latest_before(times: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Return, per bound, the index of the last of ``times`` (sorted) before it, else -1."""
    return np.searchsorted(np.asarray(times, dtype=np.int64), np.asarray(bounds, np.int64),
                           side='left') - 1


def loop_timing(command_times: np.ndarray, state_times: np.ndarray,
                state_stamps: np.ndarray, *, nominal_ns: float | None = None,
                command_arrivals: np.ndarray | None = None) -> dict[str, Any] | None:
    """
    Return the realtime ``timing`` of a run, or None when there are too few commands.

    ``command_times``: when each command was sent (or logged), ns; ``state_times``: when
    each state was published (its source time), or, where that is not known (a bag's log
    times), when it arrived where the commands were observed; ``state_stamps``: each
    state's stamp (the plant samples it then).  Only commands within the span of the
    states count.  ``control_rate_hz`` from the command times; ``period_jitter_p99_us`` =
    p99 of |period - nominal| (nominal: ``nominal_ns``, else the median period);
    ``overruns`` = periods longer than 1.5 nominal; ``latency_p50_us``/``latency_p99_us`` =
    state stamp -> the arrival of the first command sent after the state's time
    (``command_arrivals``: when each command arrived, if it differs from
    ``command_times``).  That command is the one built from the state while the loop
    keeps up (a command can only follow its state's publication, and the one before it
    went out before this state); an observer's arrival time stands in for the
    publication only where the observer hears the state before the controller commands
    it, which a composed graph's in-process delivery does not wait for.
    """
    cmd = np.asarray(command_times, dtype=np.int64)
    cmd_arrivals = cmd if command_arrivals is None else np.asarray(command_arrivals, np.int64)
    arrivals = np.asarray(state_times, dtype=np.int64)
    stamps = np.asarray(state_stamps, dtype=np.int64)
    if arrivals.size >= 2:
        keep = (cmd >= arrivals[0]) & (cmd <= arrivals[-1])
        cmd, cmd_arrivals = cmd[keep], cmd_arrivals[keep]
    if cmd.size < 3 or arrivals.size < 2:
        return None
    periods = np.diff(cmd).astype(float)
    nominal = float(nominal_ns) if nominal_ns else float(np.median(periods))
    if nominal <= 0.0:
        return None
    idx = np.searchsorted(cmd, arrivals, side='left')
    ok = idx < cmd.size
    latency = (cmd_arrivals[idx[ok]] - stamps[ok]).astype(float) / 1e3

    def pct(values: np.ndarray, q: float) -> float | None:
        return float(np.percentile(values, q)) if values.size else None
    return {
        'control_rate_hz': float(1e9 * (cmd.size - 1) / (cmd[-1] - cmd[0])),
        'period_jitter_p99_us': pct(np.abs(periods - nominal) / 1e3, 99.0),
        'latency_p50_us': pct(latency, 50.0), 'latency_p99_us': pct(latency, 99.0),
        'overruns': int(np.count_nonzero(periods > 1.5 * nominal)),
    }
