"""The package's exceptions (raised by the native module with their attributes set)."""

from __future__ import annotations

from typing import Optional


class Error(Exception):
    """Base class of every gfmswing error."""


class InputError(Error, ValueError):
    """Bad input that is not one field: an unreadable record, an impossible option."""


class ConfigError(InputError):
    """A scenario, sweep or relay field that is wrong.

    The message is the command line's (``file:line:col: field `x` = v is out of range;
    allowed: [a, b]``); the attributes carry its parts:

    field
        The dotted field (``controls.h_s``, ``events.0.t_s``), or ``None`` (a syntax error,
        an unreadable file).
    value
        The value found, as text (``-1``, ``"fancy"``), or ``None`` when not known.
    allowed
        What would have been accepted: a range (``(0, 1000] s``), a list of choices, or a
        hint; ``None`` when not known.
    file, line, column
        Where the value was written, when it came from a file (``None`` for keyword
        overrides and dicts).
    """

    def __init__(
        self,
        message: str,
        *,
        field: Optional[str] = None,
        value: Optional[str] = None,
        allowed: Optional[str] = None,
        file: Optional[str] = None,
        line: Optional[int] = None,
        column: Optional[int] = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.field = field
        self.value = value
        self.allowed = allowed
        self.file = file
        self.line = line
        self.column = column


class SimulationError(Error, RuntimeError):
    """A simulation that failed (numerically unstable, diverged, unsupported).

    t_s
        The simulated time of the failure in seconds, or ``None`` when the engine does not
        know it.
    """

    def __init__(self, message: str, *, t_s: Optional[float] = None) -> None:
        super().__init__(message)
        self.message = message
        self.t_s = t_s
