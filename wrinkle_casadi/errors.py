"""Project exceptions.

Every error a user can cause is a :class:`WrinkleError`; its message is one line that
names the offending value and what is allowed.  The command-line interface turns these
into a message and exit status 2.
"""

from __future__ import annotations

from typing import Any


class WrinkleError(Exception):
    """Base class of every exception raised on purpose by ``wrinkle_casadi``."""


class InputError(WrinkleError, ValueError):
    """Invalid user input: a case, a load, an option or a file."""


class ConvergenceError(WrinkleError, RuntimeError):
    """A solver did not reach an equilibrium (its message says why and where)."""


class ResultFileError(WrinkleError, OSError):
    """A result file that cannot be read or written."""


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` for an error line, cut to ``limit`` characters, with a note when it is
    text that reads as a number (``nodes = "21"`` in a TOML file is text)."""
    text = repr(value)
    text = text if len(text) <= limit else text[:limit - 3] + "..."
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return text
        return f"{text} (text, not a number: write it without quotes)"
    return text


def check_finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`InputError` if it is not a finite number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if number != number or number in (float("inf"), float("-inf")):
        raise InputError(f"{name} must be finite, got {value!r}")
    return number
