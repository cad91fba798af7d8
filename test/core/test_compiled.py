"""
core.compiled: jit compiles (or passes through) and the error without numba says what to do.

The compiled loops themselves are tested against the numpy and scalar code they mirror
(test/core/test_arm_terms_loop.py, test/batch/test_compiled.py).
"""

from __future__ import annotations

from adaptive_friction_ros.core import compiled


def _plus_one(x):
    return x + 1.0


def test_jit_and_its_decorator_form_return_the_function_s_values():
    assert compiled.jit(_plus_one)(1.5) == 2.5
    assert compiled.jit(inline=True)(_plus_one)(1.5) == 2.5
    assert compiled.jit(inline=False)(_plus_one)(-1.0) == 0.0


def test_without_numba_jit_returns_the_function_itself(monkeypatch):
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    assert compiled.jit(_plus_one) is _plus_one
    assert compiled.jit(inline=True)(_plus_one) is _plus_one


def test_the_error_without_numba_names_the_part_and_the_install_command():
    error = compiled.UnavailableError('the compiled arm step')
    assert isinstance(error, RuntimeError)
    assert str(error) == 'the compiled arm step needs numba: python3 -m pip install numba'
