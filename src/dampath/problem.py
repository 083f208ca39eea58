"""One tick's problem, shared by both methods (SI units, x = qdot in rad/s and m/s):

    minimise   1/2 x^T M x + c^T x,      c = k_h grad H(q)
    subject to J x = b                   (the task, :mod:`dampath.task`)
               G x <= h                  (the limits' rows, :mod:`dampath.limits`)

Built by :meth:`dampath.solver.IKSolver.build`; solved by either method.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from dampath.clearance import DistanceReport
from dampath.errors import InputError, as_array
from dampath.limits import Rows


@dataclass(slots=True)  # not frozen: a frozen one costs ~1 us more per tick to build
class TickProblem:
    """The QP of one tick; see the module docstring. ``q`` (n,) the configuration it was
    built at; ``H`` and ``grad_H`` (n,) are kept for the working-set method's multipliers;
    ``distances`` the tick's distance report (None without a scene); ``timings`` the
    seconds of each phase of the build; ``recovering`` whether q is outside its joint
    limits (within the recovery band: the tick moves it back)."""

    q: np.ndarray
    M: np.ndarray
    c: np.ndarray
    J: np.ndarray
    b: np.ndarray
    rows: Rows
    H: float
    grad_H: np.ndarray
    k_h: float
    distances: DistanceReport | None = None
    timings: dict[str, float] = field(default_factory=dict)
    recovering: bool = False

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.M.shape[0]

    def checked(self, n: int) -> TickProblem:
        """This problem if it is one for ``n`` joints of finite real arrays with consistent
        shapes (``q``, ``c``, ``grad_H`` (n,), ``M`` (n, n), ``J`` (6, n), ``b`` (6,); rows
        ``G`` (k, n), ``h``, ``value``, ``gain`` and integer ``ids`` (k,)), arrays of another
        layout copied into dampath's; else InputError naming the field. A problem can be
        changed between ``build`` and ``solve``, so ``solve`` takes it through here."""
        k = len(self.rows.names)
        own = {"q": (n,), "c": (n,), "grad_H": (n,), "M": (n, n), "J": (6, n), "b": (6,)}
        lines = {"G": (k, n), "h": (k,), "value": (k,), "gain": (k,)}
        mine = {
            key: _finite(f"problem.{key}", getattr(self, key), shape) for key, shape in own.items()
        }
        rows = {
            key: _finite(f"problem.rows.{key}", getattr(self.rows, key), shape)
            for key, shape in lines.items()
        }
        ids = np.asarray(self.rows.ids)
        if ids.shape != (k,) or ids.dtype.kind not in "iu" or len(self.rows.family) != k:
            raise InputError(
                f"problem.rows: ids (shape {ids.shape}, {ids.dtype}) and family "
                f"({len(self.rows.family)} names) must be integers, one per row ({k} rows)"
            )
        if not isinstance(self.H, int | float | np.floating) or not np.isfinite(self.H):
            raise InputError(f"problem.H must be a finite number, got {self.H!r}")
        same = all(value is getattr(self, key) for key, value in mine.items())
        if same and all(value is getattr(self.rows, key) for key, value in rows.items()):
            return self  # as built: nothing copied
        return replace(self, **mine, rows=replace(self.rows, **rows))


def _finite(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as :func:`dampath.errors.as_array` takes it, every entry finite, else
    InputError."""
    array = as_array(name, value, shape)
    if not np.isfinite(array).all():
        raise InputError(f"{name} must be finite, got {np.array2string(array, precision=4)}")
    return array
