"""The per-tick QP: weighted minimum-norm joint velocity with joint-limit and distance rows.

``VelocityIK.step`` builds the tick's :class:`~dampath.problem.TickProblem` and solves it
through qpsolvers. When the hard problem is infeasible (more independent active constraints
than the redundancy), it solves it again with the task relaxed by a slack ``s`` (6,):

    minimise 1/2 x^T M x + c^T x + w/2 |s|^2   s.t.  J x - s = b,  G x <= h

with ``w = solver.slack_weight``, and says so in the status. When even that fails (the
inequalities alone cannot be met: the robot is already past a boundary with no way back),
it returns ``qdot = 0`` with status ``infeasible``: a stop, never a NaN.

Multipliers follow qpsolvers' convention, ``M x + c + J^T y + G^T z = 0`` with ``z >= 0``
(see ``docs/qp.md`` for their relation to the paper's mu of eq. (14)). The active set is
quadprog's own (``iact``) with quadprog, and ``{i : z_i > solver.active_tolerance}`` with the
other backends, which do not report one through qpsolvers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import qpsolvers
from scipy.sparse import csc_matrix

from dampath.config import IKConfig
from dampath.errors import ConfigError
from dampath.problem import TickBuilder, TickProblem
from dampath.result import StepResult, StepStatus
from dampath.robots.robot import Robot
from dampath.scene import Scene

#: Per-backend settings, tight enough for the KKT checks of the tests.
SOLVER_SETTINGS: dict[str, dict[str, float | bool | int]] = {
    "daqp": {"primal_tol": 1e-10},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
    "osqp": {
        "eps_abs": 1e-9,
        "eps_rel": 1e-9,
        "polishing": True,
        "max_iter": 50000,
        "raise_error": False,
    },
    "quadprog": {},
}


@dataclass(frozen=True)
class Solved:
    """A solved tick: ``qdot`` (n,), duals ``z`` (k,) and ``y`` (6,), indices of the
    active rows, status."""

    qdot: np.ndarray
    z: np.ndarray
    y: np.ndarray
    active: np.ndarray
    status: StepStatus


class VelocityIK:
    """The per-tick QP for ``robot`` in ``scene`` (``None``: no obstacles), see module doc."""

    def __init__(
        self, robot: Robot, scene: Scene | None = None, config: IKConfig | None = None
    ) -> None:
        self.config = config or IKConfig()
        self.solver = self.config.solver.name
        if self.solver not in qpsolvers.available_solvers:
            raise ConfigError(
                f"field 'solver.name': backend {self.solver!r} is not installed "
                f"(available: {', '.join(qpsolvers.available_solvers)})"
            )
        self.builder = TickBuilder(robot, scene, self.config)
        self.robot = self.builder.robot
        self.constraint_names = self.builder.names

    def objective(self, q: object) -> float:
        """H(q) of eq. (17)."""
        return self.builder.objective.evaluate(self.robot.check_q(q))[0]

    def gradient(self, q: object) -> np.ndarray:
        """grad H(q), shape (n,), analytic."""
        return self.builder.objective.evaluate(self.robot.check_q(q))[1]

    def step(self, q: object, xdot_d: object, dt: object, target: object = None) -> StepResult:
        """The joint velocity for one tick; see :class:`StepResult`."""
        problem, timings = self.builder.build(q, xdot_d, dt, target)
        start = time.perf_counter()
        solved = self.solve(problem)
        timings["solve"] = time.perf_counter() - start
        timings["total"] = sum(timings.values())
        residual = float(np.linalg.norm(problem.J @ solved.qdot - problem.b))
        active = solved.active
        return StepResult(
            qdot=solved.qdot,
            active=problem.rows.ids[active],
            multipliers=solved.z[active],
            status=solved.status,
            task_residual=residual,
            timings=timings,
            problem=problem,
            active_names=tuple(problem.rows.names[k] for k in active),
            duals=solved.z,
            task_duals=solved.y,
        )

    def solve(self, problem: TickProblem) -> Solved:
        """Solve a tick's problem: hard, else with the task relaxed, else stop."""
        rows = problem.rows
        n, m = problem.M.shape[0], problem.J.shape[0]
        hard = qpsolvers.Problem(problem.M, problem.c, rows.G, rows.h, problem.J, problem.b)
        solution = self._solve(hard)
        if solution is not None:
            active = self._active(solution, m)
            return Solved(solution.x, solution.z, solution.y, active, StepStatus.SOLVED)
        solution = self._solve(self._relaxed(problem))
        if solution is not None:
            active = self._active(solution, m)
            return Solved(solution.x[:n], solution.z, solution.y, active, StepStatus.TASK_RELAXED)
        zeros = np.zeros(rows.ids.size)
        return Solved(
            np.zeros(n), zeros, np.zeros(m), np.zeros(0, dtype=int), StepStatus.INFEASIBLE
        )

    def _solve(self, problem: qpsolvers.Problem) -> qpsolvers.Solution | None:
        if self.solver == "osqp":  # OSQP takes sparse matrices
            problem = qpsolvers.Problem(
                *(csc_matrix(m) if m.ndim == 2 else m for m in problem.unpack()[:6])
            )
        solution = qpsolvers.solve_problem(
            problem, solver=self.solver, **SOLVER_SETTINGS[self.solver]
        )
        ok = solution.found and solution.x is not None and np.all(np.isfinite(solution.x))
        return solution if ok else None

    def _relaxed(self, problem: TickProblem) -> qpsolvers.Problem:
        """The problem with the task relaxed by a slack: variables [qdot; s]."""
        n, m = problem.M.shape[0], problem.J.shape[0]
        weight = self.config.solver.slack_weight
        P = np.zeros((n + m, n + m))
        P[:n, :n] = problem.M
        P[n:, n:] = weight * np.eye(m)
        rows = problem.rows
        G = np.hstack([rows.G, np.zeros((rows.G.shape[0], m))])
        A = np.hstack([problem.J, -np.eye(m)])
        return qpsolvers.Problem(
            P, np.concatenate([problem.c, np.zeros(m)]), G, rows.h, A, problem.b
        )

    def _active(self, solution: qpsolvers.Solution, equalities: int) -> np.ndarray:
        """Indices of the active inequality rows: quadprog's own set, else from the duals."""
        if self.solver == "quadprog":
            iact = np.asarray(solution.extras["iact"], dtype=int)
            return np.sort(iact[iact > equalities] - 1 - equalities)
        return np.flatnonzero(solution.z > self.config.solver.active_tolerance)
