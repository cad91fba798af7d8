"""Per-step traces: building from rows, the error, time windows, and the .npz round trip."""

from __future__ import annotations

import json
from pathlib import Path

from adaptive_friction_ros.core.trace import FIELDS, Trace
import numpy as np
import pytest


def _rows(k: int = 3) -> dict[str, list]:
    """Two joints, ``k`` steps; each field's entries differ from every other field's."""
    rows: dict[str, list] = {'t': [0.5 * i for i in range(k)]}
    for f, name in enumerate(FIELDS):
        rows[name] = [[10 * f + i, -(10 * f + i) - 0.5] for i in range(k)]
    return rows


def _two_joint() -> Trace:
    return Trace.from_rows(scenario='fig9', joints=['shoulder', 'elbow'], dt=0.5,
                           rows=_rows(), meta={'estimator': 'lyapunov', 'nested': {'a': [1, 2]}})


def test_fields():
    assert FIELDS == ('x', 'v', 'xd', 'vd', 'ad', 'khat', 'kc', 'u')


def test_from_rows_builds_float_arrays_one_column_per_joint():
    trace = _two_joint()
    assert trace.scenario == 'fig9' and trace.joints == ['shoulder', 'elbow']
    assert trace.dt == 0.5
    assert trace.t.dtype == float and trace.t.shape == (3,)
    np.testing.assert_array_equal(trace.t, [0.0, 0.5, 1.0])
    for f, name in enumerate(FIELDS):
        arr = getattr(trace, name)
        assert arr.dtype == float and arr.shape == (3, 2), name
        np.testing.assert_array_equal(arr[:, 0], [10 * f, 10 * f + 1, 10 * f + 2])
        np.testing.assert_array_equal(arr[:, 1], [-10 * f - 0.5, -10 * f - 1.5, -10 * f - 2.5])
    assert trace.meta == {'estimator': 'lyapunov', 'nested': {'a': [1, 2]}}
    assert trace.n_steps == 3 and type(trace.n_steps) is int


def test_from_rows_copies_its_inputs_and_converts_the_step():
    joints = ('a',)
    meta = {'source': 'offline'}
    rows = {'t': [0, 1], **{name: [i, i + 1] for i, name in enumerate(FIELDS)}}
    trace = Trace.from_rows(scenario='s', joints=joints, dt=1, rows=rows, meta=meta)
    assert trace.joints == ['a'] and type(trace.joints) is list
    assert trace.dt == 1.0 and type(trace.dt) is float
    assert trace.meta == meta and trace.meta is not meta
    assert trace.t.dtype == float
    for name in FIELDS:
        assert getattr(trace, name).dtype == float, name
    # a single joint's scalars become one column
    assert trace.x.shape == (2, 1) and trace.u.shape == (2, 1)
    np.testing.assert_array_equal(trace.u[:, 0], [7.0, 8.0])
    assert Trace.from_rows(scenario='s', joints=['a'], dt=0.1, rows=rows).meta == {}
    assert Trace.from_rows(scenario='s', joints=['a'], dt=0.1, rows=rows, meta=None).meta == {}


def test_from_rows_with_no_steps():
    rows = {'t': [], **{name: [] for name in FIELDS}}
    trace = Trace.from_rows(scenario='', joints=['a', 'b'], dt=0.001, rows=rows)
    assert trace.n_steps == 0 and trace.x.shape == (0, 2) and trace.t.shape == (0,)
    assert trace.window(0.0).shape == (0,)


def test_from_rows_refuses_rows_that_do_not_fit_the_joints():
    rows = _rows()
    rows['v'] = rows['v'][:2] + [[1.0]]
    with pytest.raises(ValueError):
        Trace.from_rows(scenario='s', joints=['a', 'b'], dt=0.5, rows=rows)


def test_error_is_position_minus_reference():
    trace = _two_joint()
    # x = [i, -i - 0.5]; xd (field 2) = [20 + i, -(20 + i) - 0.5]
    np.testing.assert_array_equal(trace.error, [[-20.0, 20.0]] * 3)
    trace.x = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    trace.xd = np.array([[0.5, 2.0], [4.0, 3.0], [5.0, 0.0]])
    np.testing.assert_array_equal(trace.error, [[0.5, 0.0], [-1.0, 1.0], [0.0, 6.0]])


def _at(t) -> Trace:
    t = np.asarray(t, dtype=float)
    n = t.size
    rows = {'t': t, **{name: np.zeros(n) for name in FIELDS}}
    return Trace.from_rows(scenario='w', joints=['a'], dt=0.1, rows=rows)


def test_window_is_half_open_with_a_picosecond_tolerance():
    trace = _at([0.0, 1.0, 2.0 - 2e-12, 2.0 - 5e-13, 2.0, 2.5, 3.0 - 2e-12, 3.0 - 5e-13, 3.0,
                 4.0])
    # from t0 on: a sample 0.5 ps early counts as at t0, one 2 ps early does not
    assert trace.window(2.0).tolist() == [False, False, False, True, True, True, True, True,
                                          True, True]
    # before t1: a sample 0.5 ps early counts as at t1 (excluded), one 2 ps early does not
    assert trace.window(2.0, 3.0).tolist() == [False, False, False, True, True, True, True,
                                               False, False, False]
    assert trace.window(2.0, None).tolist() == trace.window(2.0).tolist()
    assert trace.window(0.0).all() and trace.window(-1.0).all()
    assert not trace.window(4.0 + 1e-9).any()
    assert trace.window(0.0, 1.0).tolist() == [True] + [False] * 9
    assert not trace.window(2.5, 2.5).any()
    assert trace.window(2.0).dtype == bool
    # exactly 1 ps early: in from t0, out before t1
    edge = _at([2.0 - 1e-12, 3.0 - 1e-12])
    assert edge.window(2.0).tolist() == [True, True]
    assert edge.window(0.0, 3.0).tolist() == [True, False]


def test_window_on_accumulated_sample_times():
    # t = k dt summed in floating point: 0.30000000000000004, 0.7999999999999999, ...
    t = np.cumsum([0.0] + [0.1] * 10)
    assert t[3] != 0.3 and t[8] != 0.8
    trace = _at(t)
    assert np.flatnonzero(trace.window(0.3, 0.8)).tolist() == [3, 4, 5, 6, 7]
    assert np.flatnonzero(trace.window(0.8)).tolist() == [8, 9, 10]


def test_save_writes_the_arrays_and_a_json_header(tmp_path):
    trace = _two_joint()
    out = trace.save(str(tmp_path / 'run.npz'))
    assert out == tmp_path / 'run.npz' and isinstance(out, Path) and out.is_file()
    with np.load(out, allow_pickle=False) as data:
        assert set(data.files) == {'t', 'header', *FIELDS}
        assert json.loads(str(data['header'])) == {
            'scenario': 'fig9', 'joints': ['shoulder', 'elbow'], 'dt': 0.5,
            'meta': {'estimator': 'lyapunov', 'nested': {'a': [1, 2]}}}
        np.testing.assert_array_equal(data['t'], [0.0, 0.5, 1.0])
        for f, name in enumerate(FIELDS):
            np.testing.assert_array_equal(data[name][:, 0], [10 * f, 10 * f + 1, 10 * f + 2])
    assert trace.save(tmp_path / 'again.npz') == tmp_path / 'again.npz'


def test_save_returns_the_file_numpy_wrote_for_a_name_without_npz(tmp_path):
    trace = _two_joint()
    out = trace.save(tmp_path / 'run')
    assert out == tmp_path / 'run.npz' and out.is_file()
    assert not (tmp_path / 'run').exists()
    assert Trace.load(out).joints == ['shoulder', 'elbow']
    # a dotted name that is not .npz gets the suffix appended, as numpy does
    assert trace.save(tmp_path / 'fig3a.v2') == tmp_path / 'fig3a.v2.npz'
    assert (tmp_path / 'fig3a.v2.npz').is_file()


def test_load_reads_back_what_save_wrote(tmp_path):
    trace = _two_joint()
    back = Trace.load(str(trace.save(tmp_path / 'run.npz')))
    assert (back.scenario, back.joints, back.dt, back.meta) == (
        'fig9', ['shoulder', 'elbow'], 0.5, {'estimator': 'lyapunov', 'nested': {'a': [1, 2]}})
    assert type(back.joints) is list and type(back.dt) is float
    for name in ('t', *FIELDS):
        np.testing.assert_array_equal(getattr(back, name), getattr(trace, name))
        assert getattr(back, name).dtype == float
    assert back.n_steps == 3
    np.testing.assert_array_equal(back.error, trace.error)
    # the arrays are read into memory: still usable once the file is gone
    (tmp_path / 'run.npz').unlink()
    assert back.x.sum() == trace.x.sum()
    assert Trace.load(trace.save(tmp_path / 'p.npz')).scenario == 'fig9'


def test_load_never_unpickles(tmp_path):
    # a file whose header is a pickled object: refused, not executed
    path = tmp_path / 'hostile.npz'
    arrays = {name: np.zeros((1, 1)) for name in FIELDS}
    np.savez(path, t=np.zeros(1), header=np.array([{'scenario': 's'}], dtype=object), **arrays)
    with pytest.raises(ValueError, match='allow_pickle=False'):
        Trace.load(path)
