"""Every error dsh raises, in one place: each is a ``DshError`` and, where a standard
exception fits, that one too, so ``except ValueError`` or ``except KeyError`` catch it as
they did before it had a class of its own.

Most classes are made by the Rust core (``dsh._core``, ``rust/dsh-py/src/errors.rs``); the
few here are raised only by the Python side. All are exported by ``dsh``.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from dsh._core import (
    ClosedError,
    ConnectionFailedError,
    DshError,
    DshOSError,
    DuplicateSchemaError,
    FileFormatError,
    InvalidArgumentError,
    NoSuchRobotError,
    NotAllowedError,
    NotFoundError,
    PortInUseError,
    SchemaBusyError,
    StoppedError,
    TimedOutError,
    UnknownSchemaError,
)

__all__ = [
    "ClosedError",
    "ConnectionFailedError",
    "DshError",
    "DshOSError",
    "DuplicateSchemaError",
    "FileFormatError",
    "InvalidArgumentError",
    "InvalidTypeError",
    "NoSuchRobotError",
    "NotAllowedError",
    "NotFoundError",
    "PortInUseError",
    "SchemaBusyError",
    "StoppedError",
    "TimedOutError",
    "UnknownGoalError",
    "UnknownParameterError",
    "UnknownSchemaError",
    "WrongStateError",
    "did_you_mean",
]


class InvalidTypeError(DshError, TypeError):
    """An argument of the wrong type (a region that is neither an area nor a callable, a
    robot a schema cannot read)."""


class UnknownParameterError(InvalidArgumentError, TypeError):
    """A parameter a schema does not declare (``start``, ``wake``, ``fix_params``, ``dsh
    sweep --param``), or a value of the wrong type for one it does; the message lists the
    known names. Also a ``TypeError``, as an unexpected keyword argument is in Python."""


class WrongStateError(DshError, RuntimeError):
    """The call does not fit the object's state now: a schema not added to a runtime yet,
    a second recording of one runtime."""


class UnknownGoalError(DshError, KeyError):
    """No goal of that name on the map; the message lists the goals it has."""

    def __str__(self) -> str:  # a KeyError would quote its message
        return str(self.args[0]) if self.args else ""


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``known`` to a mistyped ``word``, or ``""``."""
    close = difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
