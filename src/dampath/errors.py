"""Typed errors raised by dampath.

Every error names the offending field and its value, so that a caller (or the CLI, which
prints ``str(error)`` on one line) can tell what to fix without reading a traceback.
"""

from __future__ import annotations

import math
import numbers
import operator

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


class ConcurrencyError(DampathError, RuntimeError):
    """A solver was called while another call of it runs (from a second thread, or from
    inside one of its own objectives or limits): a solver serves one call at a time."""


def is_real(value: object) -> bool:
    """Whether ``value`` is one real number: a Python or numpy real, or a 0-d array of
    one; not a bool, a string or a complex number."""
    if isinstance(value, np.ndarray):
        return value.shape == () and value.dtype.kind in "fiu"
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _real_items(value: object, depth: int = 0) -> bool:
    """Whether a (nested) list or tuple holds only real numbers: no bool, str, bytes or
    complex (numpy would turn ``[1.0, True]`` into ``[1.0, 1.0]`` without a word)."""
    for item in value:  # type: ignore[attr-defined]
        if isinstance(item, list | tuple):
            if depth > 2 or not _real_items(item, depth + 1):
                return False
        elif not is_real(item) or isinstance(item, np.ndarray):
            return False
    return True


def as_array(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` in dampath's one layout (C order, aligned,
    native byte order: a copy when the input is laid out otherwise), or InputError.

    Real numbers only: arrays of floats or integers of any layout, strides, alignment or
    byte order, and lists of Python or numpy reals. Complex, boolean, string and object
    values are refused, never converted, and so are masked arrays with masked entries. The
    entries are not checked: see :func:`as_vector`."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.flags.carray:
        array = value
    else:
        if isinstance(value, list | tuple) and not _real_items(value):
            raise InputError(f"{name} must hold real numbers only, got {short(value)}")
        if np.ma.is_masked(value):  # its hidden entries would be read as numbers
            raise InputError(f"{name} has masked entries: give the values, got {short(value)}")
        try:
            raw = np.asarray(value)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name} must be a numeric array, got {short(value)}") from exc
        if raw.dtype.kind not in "fiu":
            what = KINDS.get(raw.dtype.kind, str(raw.dtype))
            raise InputError(f"{name} must hold real numbers, got {what} {short(value)}")
        array = np.array(raw, dtype=np.float64, order="C")  # a plain copy
    if array.shape != shape:
        want = "(" + ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "") + ")"
        raise InputError(f"{name} must have shape {want}, got shape {array.shape}")
    return array


#: The numpy kinds :func:`as_array` refuses, as a message names them.
KINDS = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "O": "objects"}


def as_vector(name: str, value: object, size: int, bound: float = math.inf) -> np.ndarray:
    """Return ``value`` as a finite float vector of shape ``(size,)`` (:func:`as_array`),
    each entry at most ``bound`` in magnitude, or raise InputError."""
    if kernels.plain(value, size, bound):  # the tick's common case: one native call
        return value  # type: ignore[return-value]
    array = as_array(name, value, (size,))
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
    InputError naming ``name`` and ``unit``. A real number only: a bool, a string such as
    ``"0.001"`` or a complex number is refused."""
    if type(value) is float:  # the tick's common case
        number = value
    elif is_real(value):
        number = float(value)  # type: ignore[arg-type]
    else:
        raise InputError(f"{name} must be a real number of {unit}, got {short(value)}")
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(f"{name} must be a finite number of {unit} > 0, got {short(value)}")
    if not low <= number <= high:
        raise InputError(f"{name} must be between {low:g} and {high:g} {unit}, got {short(value)}")
    return number


#: The largest twist component (m/s, rad/s) and the range of tick periods (s) a tick accepts.
MAX_TWIST = 1000.0
MIN_PERIOD, MAX_PERIOD = 1e-6, 1.0


def as_twist(value: object) -> np.ndarray:
    """A tick's desired twist ``xdot_d`` (6,) [m/s; rad/s], each component at most
    ``MAX_TWIST`` (:func:`as_vector`), or InputError."""
    return as_vector("xdot_d", value, 6, MAX_TWIST)


def as_period(value: object) -> float:
    """A tick's period ``dt`` (s) in [``MIN_PERIOD``, ``MAX_PERIOD``] (:func:`as_positive`),
    or InputError."""
    return as_positive("dt", value, "seconds", MAX_PERIOD, MIN_PERIOD)


#: The longest a call to the service may be given to wait (s).
MAX_WAIT = 3600.0


def as_wait(name: str, value: object) -> float:
    """A wait (s): a real number in (0, ``MAX_WAIT``] (:func:`as_positive`), or
    InputError."""
    return as_positive(name, value, "seconds", MAX_WAIT)


def row_id(value: object, what: str = "row") -> int:
    """``value`` as a row id: a Python or numpy integer, not a bool (True is no row id,
    even if Python counts it as 1), else InputError naming ``what``. Whether it is a row
    is the solver's to say (``IKSolver.row_name``)."""
    try:
        if isinstance(value, bool | np.bool_):
            raise TypeError
        return operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise InputError(f"{what}: integer row ids only, got {short(value)}") from None


def row_ids(value: object, what: str = "working_set", most: int | None = None) -> list[int]:
    """``value`` as a list of row ids (:func:`row_id`; read once, so an iterator is taken;
    at most ``most`` of them), else InputError naming ``what``."""
    try:
        if isinstance(value, str | bytes | dict):
            raise TypeError  # iterable, but no list of ids
        given = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InputError(f"{what} must be a list of row ids, got {short(value)}") from None
    if most is not None and len(given) > most:
        raise InputError(f"{what} holds {len(given)} row ids; at most {most}")
    return [row_id(i, what) for i in given]


#: The bounds a pose is held to: translation (m), and R R^T = I entry by entry.
REACH, ORTHONORMAL = 1000.0, 1e-6
POSE_FAULTS = {
    1: "must be a finite 4x4 pose",
    2: f"must be a rigid transform within {REACH:g} m, last row [0 0 0 1]",
    3: "must have an orthonormal rotation with determinant +1",
}


def as_pose(name: str, value: object) -> np.ndarray:
    """A 4x4 rigid transform (:func:`as_array`; finite, translation within ``REACH`` m,
    last row [0 0 0 1], rotation orthonormal to ``ORTHONORMAL`` with determinant +1), or
    InputError naming ``name``."""
    pose = as_array(name, value, (4, 4))
    fault = kernels.pose_fault(pose, REACH, ORTHONORMAL)
    if fault:
        raise InputError(f"{name} {POSE_FAULTS[fault]}")
    return pose
