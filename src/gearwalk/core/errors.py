"""The package's error for a user's input, and how a stage says it.

A value the code refuses because of what a user gave (a config key, a parameter, a
result file, a command-line argument) raises :class:`InputError` (or one of its
subclasses: ``ParameterError``, ``ConfigError``, ``ResultFileError``, ``CliError``),
whose message names the key, the value and what is allowed. A workflow stage that
ends on one prints that message as one line, without a traceback
(:func:`gearwalk.io.setup_logging`); any other exception is a bug in the code and
keeps its traceback.
"""

from __future__ import annotations

__all__ = ["InputError", "one_line", "interrupted"]


class InputError(ValueError):
    """A user's input that the code refuses (said in one line, never with a traceback)."""


def one_line(exc: BaseException) -> str:
    """The exception's message on one line (whitespace runs folded)."""
    return " ".join(str(exc).split())


def interrupted(exc: BaseException | None) -> bool:
    """Whether ``exc`` is, or was raised while handling, a ``KeyboardInterrupt`` (numba's
    dispatcher turns a Ctrl-C inside a compiled call into a ``SystemError`` whose context
    is the interrupt)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
