"""Typed errors raised by dampath.

Every error names the offending field and its value, so that a caller (or the CLI, which
prints ``str(error)`` on one line) can tell what to fix without reading a traceback.
"""

from __future__ import annotations

import math

import numpy as np

from dampath import kernels

#: An error message is one line of at most this many characters.
MESSAGE_LIMIT = 240


class DampathError(Exception):
    """Base class of every error dampath raises on purpose: one line, at most
    ``MESSAGE_LIMIT`` characters (a longer message is cut, ending in "...")."""

    def __init__(self, message: object = "") -> None:
        super().__init__(clip(" ".join(str(message).split()), MESSAGE_LIMIT))


def clip(text: str, limit: int) -> str:
    """``text`` cut to ``limit`` characters, ending in "..." when cut."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def short(value: object, limit: int = 60) -> str:
    """A value's repr for a message, at most ``limit`` characters."""
    return clip(repr(value), limit)


class InputError(DampathError, ValueError):
    """A value handed to the library at run time is unusable (shape, NaN, range)."""


class ConfigError(DampathError, ValueError):
    """A configuration or model file is invalid."""


class RobotModelError(DampathError, ValueError):
    """A robot model cannot be used (unsupported joint, unknown frame, ...)."""


class ScenarioError(DampathError):
    """A scenario cannot be run as configured (start pose unreachable or in collision)."""


class ServiceError(DampathError):
    """The IK service cannot be reached, bound or trusted, or it answered with an error
    that is not one of the library's own (``code``: docs/service.md)."""

    def __init__(self, message: object = "", code: str = "service") -> None:
        super().__init__(message)
        self.code = code


class NumericalError(DampathError):
    """A tick's problem holds a value that is not finite (an objective or a limit gave one)."""


def as_vector(name: str, value: object, size: int, bound: float = math.inf) -> np.ndarray:
    """Return ``value`` as a finite float vector of shape ``(size,)``, each entry at most
    ``bound`` in magnitude, or raise InputError."""
    fast = type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,)
    if fast and kernels.bounded(value, bound):  # the tick's common case: one native call
        return value
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array, got {short(value)}") from exc
    if array.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.isfinite(array).all():
        raise InputError(f"{name} must be finite, got {np.array2string(array, precision=4)}")
    if np.abs(array).max(initial=0.0) > bound:
        raise InputError(
            f"{name} must be at most {bound:g} in magnitude, "
            f"got {np.array2string(array, precision=4)}"
        )
    return array


def as_positive(
    name: str, value: object, unit: str, high: float = math.inf, low: float = 0.0
) -> float:
    """``value`` as a finite float > 0, at least ``low`` and at most ``high``, or raise
    InputError naming ``name`` and ``unit``."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number of {unit}, got {short(value)}") from exc
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(f"{name} must be a finite number of {unit} > 0, got {short(value)}")
    if not low <= number <= high:
        raise InputError(f"{name} must be between {low:g} and {high:g} {unit}, got {short(value)}")
    return number
