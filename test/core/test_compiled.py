"""
core.compiled: jit compiles (or passes through) and the error without numba says what to do.

The compiled loops themselves are tested against the numpy and scalar code they mirror
(test/core/test_arm_terms_loop.py, test/batch/test_compiled.py).
"""

from __future__ import annotations

from adaptive_friction_ros.core import compiled
import pytest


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


def test_a_compiled_option_resolves_to_numba_when_installed_and_refuses_without(monkeypatch):
    monkeypatch.setattr(compiled, 'AVAILABLE', True)
    assert compiled.wanted(None, 'x') is True and compiled.wanted(True, 'x') is True
    assert compiled.wanted(False, 'x') is False
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    assert compiled.wanted(None, 'x') is False and compiled.wanted(False, 'x') is False
    with pytest.raises(compiled.UnavailableError, match='^the step needs numba'):
        compiled.wanted(True, 'the step')
    assert compiled.version() is None


def test_the_version_is_numba_s_when_it_is_installed():
    numba = pytest.importorskip('numba')
    assert compiled.version() == numba.__version__
