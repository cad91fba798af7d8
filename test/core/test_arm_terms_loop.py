"""
The arm's rigid-body terms over runs: the compiled loop equals the numpy and scalar terms.

:func:`adaptive_friction_ros.core.batch_dynamics.arm_terms` takes
:func:`adaptive_friction_ros.core.arm_terms_loop.arm_rows` (numba) when every input is a
row of one length, its numpy expressions otherwise.  Expected values: those numpy
expressions (numba switched off) and the scalar :meth:`ArmDynamics.terms`, run by run, to
the bit.
"""

from __future__ import annotations

import sys

from adaptive_friction_ros.core import batch_dynamics, compiled
from adaptive_friction_ros.core.dynamics import ArmDynamics
import numpy as np
import pytest

pytest.importorskip('numba')


def test_compiled_arm_terms_equal_the_numpy_and_scalar_terms(monkeypatch):
    rng = np.random.default_rng(7)
    runs = 64
    masses, lengths = rng.uniform(0.5, 20.0, (2, runs)), rng.uniform(0.1, 2.0, (2, runs))
    gravity = rng.uniform(0.0, 9.81, runs)
    k = batch_dynamics.arm_constants(masses[0], masses[1], lengths[0], lengths[1], gravity)
    angles = rng.uniform(-50.0, 50.0, (2, runs))
    speeds = rng.normal(0.0, 30.0, (2, runs))
    speeds[:, ::5] = 0.0
    got = batch_dynamics.arm_terms(k, angles[0], angles[1], speeds[0], speeds[1])
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    numpy_terms = batch_dynamics.arm_terms(k, angles[0], angles[1], speeds[0], speeds[1])
    for a, b in zip(got, numpy_terms):
        assert np.array_equal(a, b)
    for r in range(runs):
        arm = ArmDynamics(masses=masses[:, r], lengths=lengths[:, r], gravity=gravity[r])
        scalar = arm.terms(angles[:, r].tolist(), speeds[:, r].tolist())
        assert [float(t[r]) for t in got] == list(scalar), r


def test_arm_terms_of_scalars_or_unequal_rows_take_the_numpy_expressions():
    k = batch_dynamics.arm_constants(np.ones(3), np.ones(3), np.ones(3), np.ones(3),
                                     np.full(3, 9.81))
    at_rest = batch_dynamics.arm_terms(k, np.zeros(3), np.ones(3), 0.0, 0.0)
    moving = batch_dynamics.arm_terms(k, np.zeros(3), np.ones(3), np.zeros(3), np.zeros(3))
    for a, b in zip(at_rest, moving):
        assert np.array_equal(a, b)
    # (1,) rows against (3,) constants broadcast in numpy; the loop would read past them
    one = batch_dynamics.arm_terms(k, np.zeros(1), np.ones(1), np.zeros(1), np.zeros(1))
    assert one[0].shape == (3,)


def test_arm_terms_of_rows_take_the_compiled_loop(monkeypatch):
    monkeypatch.delitem(sys.modules, 'adaptive_friction_ros.core.arm_terms_loop',
                        raising=False)
    k = batch_dynamics.arm_constants(np.ones(4), np.ones(4), np.ones(4), np.ones(4),
                                     np.full(4, 9.81))
    batch_dynamics.arm_terms(k, np.zeros(4), np.ones(4), np.zeros(4), np.zeros(4))
    assert 'adaptive_friction_ros.core.arm_terms_loop' in sys.modules
