"""The per-tick QP: weighted minimum-norm joint velocity with the limits' rows.

``VelocityIK.solve`` hands the tick's :class:`~dampath.problem.TickProblem` to qpsolvers.
When the hard problem is infeasible (more independent active constraints than the
redundancy), it solves it again with the task relaxed by a slack ``s`` (6,):

    minimise 1/2 x^T M x + c^T x + w/2 |s|^2   s.t.  J x - s = b,  G x <= h

with ``w = solver.slack_weight``, and says so in the status. When even that fails (the
inequalities alone cannot be met: the robot is already past a boundary with no way back),
it returns ``qdot = 0`` with status ``infeasible``: a stop, never a NaN.

Multipliers follow qpsolvers' convention, ``M x + c + J^T y + G^T z = 0`` with ``z >= 0``
(see ``docs/qp.md`` for their relation to the paper's mu of eq. (14)). The active set is
quadprog's own (``iact``) with quadprog, and ``{i : z_i > solver.active_tolerance}`` with the
other backends, which do not report one through qpsolvers.

DAQP, the default, is called directly, from C (:func:`dampath.kernels.daqp_solve`;
qpsolvers stays the route to every other backend): its rows are ``[G; J]`` with the task as
equalities, and it starts from the previous tick's active rows (the paper's W(k-1)), which
it is given as its initial working set.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import qpsolvers

from dampath import kernels
from dampath.errors import ConfigError
from dampath.problem import TickProblem
from dampath.result import StepResult, StepStatus, result_of
from dampath.solver import IKSolver

#: Settings per backend, tight enough for the KKT checks of the tests; a backend not listed
#: runs with its own defaults. The iterative ones are capped in iterations, so that an
#: infeasible tick ends (in milliseconds, not seconds: daqp is the real-time backend).
SOLVER_SETTINGS: dict[str, dict[str, float | bool | int]] = {
    "daqp": {"primal_tol": 1e-10},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "max_iter": 1000},
    "osqp": {
        "eps_abs": 1e-9,
        "eps_rel": 1e-9,
        "polishing": True,
        "max_iter": 10000,
        "raise_error": False,
    },
}
#: How far past a row (or the task) a backend's answer may be, relative to 1 + |h| (rad/s,
#: m/s): the active-set solvers are exact to their tolerance, the first-order ones less so.
#: An answer that misses by more is not taken. A run's limit checks follow it (``report``).
ROW_TOLERANCE = {"daqp": 1e-9, "quadprog": 1e-9, "proxqp": 1e-7, "osqp": 1e-5}
DEFAULT_ROW_TOLERANCE = 1e-5
#: The largest joint speed (rad/s, m/s) an answer may hold.
MAX_SPEED = 1e4
#: No row ids: an empty initial working set.
NONE_ACTIVE = np.zeros(0, dtype=np.int64)
#: Backends that take sparse matrices only.
SPARSE = {"osqp", "scs", "clarabel", "piqp", "qpalm"}


class QP(NamedTuple):
    """One solve's data: minimise 1/2 x^T P x + c^T x s.t. G x <= h, A x = b; ``ids`` the
    ids of G's rows."""

    P: np.ndarray
    c: np.ndarray
    G: np.ndarray
    h: np.ndarray
    A: np.ndarray
    b: np.ndarray
    ids: np.ndarray


def daqp_arrays(qp: QP, previous: np.ndarray = NONE_ACTIVE) -> tuple[np.ndarray, ...]:
    """DAQP's ``H, f, A, upper, lower, sense`` for ``qp``: rows ``[G; A]``, G's with no lower
    bound, the task's as equalities (sense 5), the rows whose ids are in ``previous``
    (sorted) in the initial working set (sense 1)."""
    return qp.P, qp.c, *kernels.daqp_rows(qp.G, qp.h, qp.A, qp.b, qp.ids, previous)


def tick_qp(problem: TickProblem) -> QP:
    """The hard QP of a tick's problem."""
    rows = problem.rows
    return QP(problem.M, problem.c, rows.G, rows.h, problem.J, problem.b, rows.ids)


#: A solve's answer: x, the duals z of G and y of A, the indices of G's active rows.
Found = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class VelocityIK(IKSolver):
    """The per-tick QP through any installed qpsolvers backend (``config.solver.name``)."""

    method = "qp"

    def _prepare(self) -> None:
        self.solver = self.config.solver.name
        if self.solver not in qpsolvers.available_solvers:
            raise ConfigError(
                f"field 'solver.name': backend {self.solver!r} is not installed "
                f"(available: {', '.join(qpsolvers.available_solvers)})"
            )
        self.settings = SOLVER_SETTINGS.get(self.solver, {})
        self._previous = NONE_ACTIVE  # ids active at the last solved tick, sorted

    def _reset(self, working_set: frozenset[int]) -> None:
        self._previous = np.array(sorted(working_set), dtype=np.int64)

    def _solve(self, problem: TickProblem) -> StepResult:
        """Hard, else with the task relaxed, else stop."""
        rows, n, m = problem.rows, problem.n, problem.J.shape[0]
        found = self._attempt(tick_qp(problem))
        status = StepStatus.SOLVED
        if found is None:
            found, status = (
                self._attempt(QP(*self._relaxed(problem), rows.ids)),
                StepStatus.TASK_RELAXED,
            )
        if found is None:
            zeros = np.zeros(len(rows))
            empty = np.zeros(0, dtype=int)
            return result_of(problem, np.zeros(n), empty, zeros, np.zeros(m), StepStatus.INFEASIBLE)
        x, z, y, active = found
        result = result_of(problem, x[:n], active, z, y, status)
        self._previous = result.active.copy()
        self._previous.sort()  # the method: np.sort's wrapper costs more than the sort
        return result

    def _attempt(self, qp: QP) -> Found | None:
        """One solve, or None: the backend failed (whatever it raised), or its answer is not
        finite, not bounded, or misses a row or the task by more than the backend's
        tolerance (``ROW_TOLERANCE``, relative to 1 + |h|)."""
        solve = self._daqp if self.solver == "daqp" else self._qpsolvers
        try:
            found = solve(qp)
        except Exception:  # noqa: BLE001 -- a backend's own exception becomes a status
            return None
        if found is None:
            return None
        tolerance = ROW_TOLERANCE.get(self.solver, DEFAULT_ROW_TOLERANCE)
        x = np.asarray(found[0], dtype=float)
        if kernels.misses(qp.G, qp.h, qp.A, qp.b, x, tolerance, MAX_SPEED):
            return None
        return found

    def _daqp(self, qp: QP) -> Found | None:
        """DAQP on ``[G; A]``, warm-started from the rows active at the previous tick."""
        x, lam, exitflag = kernels.daqp_solve(
            *daqp_arrays(qp, self._previous), self.settings["primal_tol"]
        )
        if exitflag < 1:  # a non-finite x is refused by the checks of _attempt
            return None
        k = qp.h.size
        z = lam[:k]
        return x, z, lam[k:], kernels.above(z, self.config.solver.active_tolerance)

    def _qpsolvers(self, qp: QP) -> Found | None:
        """Any other backend through qpsolvers."""
        solution = self._qp(qpsolvers.Problem(qp.P, qp.c, qp.G, qp.h, qp.A, qp.b))
        if solution is None:
            return None
        return solution.x, solution.z, solution.y, self._active(solution, qp.b.size)

    def _qp(self, problem: qpsolvers.Problem) -> qpsolvers.Solution | None:
        if self.solver in SPARSE:
            from scipy.sparse import csc_matrix  # qpsolvers depends on scipy

            problem = qpsolvers.Problem(
                *(
                    csc_matrix(m) if m is not None and m.ndim == 2 else m
                    for m in problem.unpack()[:6]
                )
            )
        solution = qpsolvers.solve_problem(problem, solver=self.solver, **self.settings)
        ok = solution.found and solution.x is not None and np.all(np.isfinite(solution.x))
        return solution if ok else None

    def _relaxed(self, problem: TickProblem) -> tuple[np.ndarray, ...]:
        """P, c, G, h, A, b of the problem with the task relaxed by a slack: variables
        [qdot; s]."""
        n, m = problem.n, problem.J.shape[0]
        weight = self.config.solver.slack_weight
        P = np.zeros((n + m, n + m))
        P[:n, :n] = problem.M
        P[n:, n:] = weight * np.eye(m)
        rows = problem.rows
        G = np.hstack([rows.G, np.zeros((len(rows), m))])
        A = np.hstack([problem.J, -np.eye(m)])
        return P, np.concatenate([problem.c, np.zeros(m)]), G, rows.h, A, problem.b

    def _active(self, solution: qpsolvers.Solution, equalities: int) -> np.ndarray:
        """Indices of the active inequality rows: quadprog's own set, else from the duals."""
        if self.solver == "quadprog":
            iact = np.asarray(solution.extras["iact"], dtype=int)
            return np.sort(iact[iact > equalities] - 1 - equalities)
        return np.flatnonzero(solution.z > self.config.solver.active_tolerance)
