"""
numba, when it is installed: the optional compiler of the batch engine's scalar loops.

:func:`jit` compiles a function of floats and float arrays with ``numba.njit`` (no Python
objects, no fast-math, so every float operation keeps its IEEE order and the results are
the interpreted code's to the bit); without numba it returns the function unchanged and
:data:`AVAILABLE` is False, so the callers keep their numpy expressions.  Callers read
``compiled.AVAILABLE`` when they run (not a copy taken at import), so one switch serves.
The compiled code is cached under ``__pycache__`` beside the source (the first process
compiles: seconds).

Serial on purpose: numba's parallel layers abort on a fork (OpenMP: the sweep's worker
pool) or on calls from two threads (workqueue).  The GIL is released instead (``nogil``),
so threads of the caller's may run compiled code side by side.
"""

from __future__ import annotations

import importlib.util
from typing import Callable

__all__ = ['AVAILABLE', 'jit', 'UnavailableError', 'version', 'wanted']

#: numba is installed: functions given to :func:`jit` are compiled.  Found, not imported
#: (0.3 s): only the modules of compiled loops import it, and they are imported on first use.
AVAILABLE = importlib.util.find_spec('numba') is not None


class UnavailableError(RuntimeError):
    """Compiled code was asked for without numba installed."""

    def __init__(self, what: str) -> None:
        super().__init__(f'{what} needs numba: python3 -m pip install numba')


def wanted(compiled: bool | None, what: str) -> bool:
    """
    Return whether to run ``what`` compiled: a ``compiled=`` option resolved.

    None: when numba is installed; False: never; True: required (raise
    :class:`UnavailableError` naming ``what`` without numba).
    """
    if compiled and not AVAILABLE:
        raise UnavailableError(what)
    return AVAILABLE if compiled is None else bool(compiled)


def version() -> str | None:
    """Return the installed numba release (importing numba), or None without it."""
    if not AVAILABLE:
        return None
    import numba

    return numba.__version__


def jit(function: Callable | None = None, *, inline: bool = False) -> Callable:
    """
    Return ``function`` compiled (or as it is, without numba); also a decorator factory.

    ``inline``: numba inlines it into its compiled callers.  A call between compiled
    functions that passes arrays counts references on each of them; a helper that takes
    arrays is cheaper inlined, one that takes floats (and tuples of them) is not.
    """
    if function is None:
        return lambda f: jit(f, inline=inline)
    if not AVAILABLE:
        return function
    import numba

    return numba.njit(cache=True, nogil=True, fastmath=False,
                      inline='always' if inline else 'never')(function)
