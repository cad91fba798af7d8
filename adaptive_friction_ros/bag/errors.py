"""Errors and warnings of the bag package (one line each: they are shown to users as is)."""

from __future__ import annotations

__all__ = ['BagError', 'BagWarning', 'one_line']


class BagError(Exception):
    """A bag cannot be written or read; the message is one line."""


class BagWarning(UserWarning):
    """A bag was read only partly (truncated file, missing topics)."""


def one_line(exc: BaseException) -> str:
    """Return an exception's text on one line (at most 200 characters)."""
    text = ' '.join(str(exc).split()) or type(exc).__name__
    return text[:200]
