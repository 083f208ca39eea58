"""The paper's working-set method (section 3), over the same tick problem as the QP.

A tick solves the equality problem of the working set W (ids of rows held at equality):

    J_ew = [J; G_W],   rhs = [b; h_W]                         (same rows as the QP)
    qdot = J_ew+ rhs - (I - J_ew+ J_ew) M^-1 c,              c = k_h grad H    (12)
    J_ew+ = M^-1 J_ew^T (J_ew M^-1 J_ew^T)^-1                                  (13)
    nu = -(J_ew M^-1 J_ew^T)^-1 (J_ew M^-1 c + rhs),  mu_W = S nu (last w)     (14)

``mu_W`` is (14) with the drive of the task and of the rows' right-hand sides, the exact
multiplier of the tick's problem: ``mu_W = k_h mu_14 - S (J_ew M^-1 J_ew^T)^-1 rhs``, with
``mu_14`` the paper's formula as printed (reported too). Sign: ``mu_j >= 0`` keeps row j, as
eq. (8) asks; the procedure's text, which keeps on ``mu_j < 0``, uses the opposite sign
(paper notes, point 1; ``docs/working_set.md``).

BASIC, with the predicted active set ``A = {i not in W : g_i^T qdot > h_i}`` (the row's
R_i >= 0 at the next pose) and ``W(k-1)`` the set carried from the previous tick:

- W empty: A empty -> accept; else W = A (as many as fit, most violated first).
- W not empty, A empty: some mu_j < 0 -> drop them (C) and solve again; else accept, and
  rows with mu_j = 0 (|mu_j| <= tol) that were already in W(k-1) leave W for the next tick
  (ii B) while new ones stay (ii A).
- A not empty: |W| < n - m -> W = W + A (up to n - m); |W| = n - m -> exchange: the most
  violated row of A replaces the members of its family (same joint, same monitored pair),
  or, if it has none in W, the member with the smallest multiplier.

When the W carried from the last tick leads nowhere, the tick is solved again from an empty
W. A W seen twice in one tick stops with status ``cycled``, more than
``solver.max_iterations``
solves with ``iteration limit``, a rank-deficient ``J_ew`` with ``degenerate``; each
returns ``qdot = 0``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from dampath import kernels
from dampath.errors import InputError, row_ids
from dampath.objective import total
from dampath.problem import TickProblem
from dampath.result import StepResult, StepStatus, result_of
from dampath.solver import IKSolver, exclusive

#: J_ew counts as rank deficient below this ratio of its singular values (M^-1/2 metric).
MIN_SINGULAR = 1e-6
#: A predicted violator joins W only if its gradient leaves the span of J_ew by more than
#: this sine (0.57 deg): a nearly dependent row adds no freedom, only huge multipliers.
INDEPENDENCE = 1e-2


@dataclass(slots=True)  # not frozen: a frozen one costs ~1 us more per tick to build
class WorkingSetResult(StepResult):
    """A :class:`StepResult` with the working set's own fields.

    ``working_set`` ids of W at the end of the tick (``active`` holds the same ids),
    ``multipliers`` mu_W in that order, ``mu_14`` the paper's eq. (14) as printed,
    ``iterations`` the number of BASIC solves, ``carried`` the W handed to the next tick.
    """

    working_set: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    mu_14: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterations: int = 0
    carried: frozenset[int] = frozenset()


@dataclass(slots=True)  # not frozen: a frozen one costs ~1 us more per tick to build
class EqualitySolution:
    """qdot (n,), task multipliers y (m,), mu_W (w,) and mu_14 (w,) for the rows ``rows``."""

    qdot: np.ndarray
    y: np.ndarray
    mu: np.ndarray
    mu_14: np.ndarray


def solve_equality(problem: TickProblem, rows: np.ndarray) -> EqualitySolution | None:
    """Eqs. (12)-(14) for the working rows ``rows`` (indices into ``problem.rows``);
    ``None`` when J_ew is rank deficient (singular values below 1e-6 of the largest, in
    the M^-1/2 metric).

    The closed forms are evaluated through the KKT system ``[[M, J_ew^T], [J_ew, 0]]``,
    which gives the same qdot and nu without squaring the condition number of J_ew, with
    one step of iterative refinement (near a singularity grad H reaches 1e6 and more):
    :func:`dampath.kernels.equality`.
    """
    m, rows_ = problem.J.shape[0], problem.rows
    found = kernels.equality(
        problem.M,
        problem.J,
        rows_.G[rows],
        problem.c,
        problem.b,
        rows_.h[rows],
        problem.grad_H,
        MIN_SINGULAR,
    )
    if found is None:
        return None
    qdot, nu = found
    return EqualitySolution(qdot, nu[:m, 0], nu[m:, 0], nu[m:, 1])


@dataclass
class Basic:
    """The BASIC loop of one tick over a problem's rows (indices into ``problem.rows``)."""

    problem: TickProblem
    previous: frozenset[int]  # ids of W(k-1)
    tolerance: float  # |mu| at or below it counts as zero
    max_iterations: int

    @property
    def capacity(self) -> int:
        """n - m: the most rows W can hold beside the task."""
        return self.problem.M.shape[0] - self.problem.J.shape[0]

    def run(
        self, start: Iterable[int]
    ) -> tuple[StepStatus, list[int], EqualitySolution | None, int]:
        """Status, final W (row indices), its solution and the number of solves."""
        working = sorted(start)
        seen: set[tuple[int, ...]] = set()
        for iteration in range(1, self.max_iterations + 1):
            key = tuple(working)
            if key in seen:
                return StepStatus.CYCLED, working, None, iteration - 1
            seen.add(key)
            solution = solve_equality(self.problem, np.array(working, dtype=int))
            if solution is None:
                return StepStatus.DEGENERATE, working, None, iteration
            violated = self.predicted(solution.qdot, working)
            if violated:
                working = self.grow(working, violated, solution.mu)
            elif np.any(solution.mu < -self.tolerance):  # (C): they pull away, release
                working = [
                    j for j, mu in zip(working, solution.mu, strict=True) if mu >= -self.tolerance
                ]
            else:  # (i), (ii): accept
                return StepStatus.SOLVED, working, solution, iteration
        return StepStatus.ITERATION_LIMIT, working, None, self.max_iterations

    def predicted(self, qdot: np.ndarray, working: list[int]) -> list[int]:
        """Rows outside W that the step would violate, most violated first."""
        rows = self.problem.rows
        skip = np.array(working, dtype=np.int64)
        return kernels.violations(rows.G, rows.h, qdot, skip).tolist()

    def grow(self, working: list[int], violated: list[int], mu: np.ndarray) -> list[int]:
        """Add predicted violators while W has room. With W full, first release the members
        that pull away (mu < 0: they make no room for anything); else exchange the most
        violated."""
        if len(working) >= self.capacity and np.any(mu < -self.tolerance):
            return [j for j, m in zip(working, mu, strict=True) if m >= -self.tolerance]
        if len(working) < self.capacity:
            grown = list(working)
            for i in violated:  # most violated first; a row dependent on J_ew adds nothing
                if len(grown) < self.capacity and self.independent(grown, i):
                    grown.append(i)
            if len(grown) > len(working):
                return sorted(grown)
        return self.exchange(working, violated[0], mu)

    def exchange(self, working: list[int], new: int, mu: np.ndarray) -> list[int]:
        """W full (or ``new`` dependent on it): ``new`` replaces the members of its family
        (R_j and R_i of one joint or one monitored pair); without one, the member whose
        replacement leaves the fewest rows pulling away (mu < 0) and then the smallest
        predicted violation."""
        family = self.problem.rows.family
        kin = [j for j in working if family[j] == family[new]]
        if kin:
            return sorted([j for j in working if j not in kin] + [new])
        best: tuple[float, float] | None = None
        choice = sorted([j for j in working if j != working[int(np.argmin(mu))]] + [new])
        for j in working:
            candidate = sorted([k for k in working if k != j] + [new])
            solution = solve_equality(self.problem, np.array(candidate, dtype=int))
            if solution is None:
                continue
            rows = self.problem.rows
            excess = rows.G @ solution.qdot - rows.h
            excess[candidate] = 0.0
            score = (
                float(np.sum(solution.mu < -self.tolerance)),
                float(np.maximum(excess, 0).sum()),
            )
            if best is None or score < best:
                best, choice = score, candidate
        return choice

    def independent(self, rows: list[int], new: int) -> bool:
        """True when row ``new`` leaves the span of the task and ``rows`` by more than
        ``INDEPENDENCE`` (the sine of the angle between it and that span)."""
        J_ew = np.vstack([self.problem.J, self.problem.rows.G[rows]])
        g = self.problem.rows.G[new]
        residual = g - J_ew.T @ np.linalg.lstsq(J_ew.T, g, rcond=None)[0]
        return bool(np.linalg.norm(residual) > INDEPENDENCE * np.linalg.norm(g))

    def carried(self, working: list[int], mu: np.ndarray) -> frozenset[int]:
        """W for the next tick: zero-multiplier rows that were in W(k-1) leave (ii B)."""
        ids = self.problem.rows.ids
        return frozenset(
            int(ids[j])
            for j, m in zip(working, mu, strict=True)
            if not (abs(m) <= self.tolerance and int(ids[j]) in self.previous)
        )


class WorkingSetIK(IKSolver):
    """The working-set method with :class:`~dampath.qp.VelocityIK`'s interface.

    The working set W is carried from tick to tick (``working_set``, ids): ``solve`` starts
    from it and, when the tick is solved, carries the tick's W on. START's W(0) is set with
    :meth:`reset`.
    """

    method = "working-set"

    def _prepare(self) -> None:
        self.working_set: frozenset[int] = frozenset()

    def _reset(self, working_set: frozenset[int]) -> None:
        self.working_set = working_set

    def _solve(self, problem: TickProblem) -> WorkingSetResult:
        """BASIC over ``problem`` from the carried W; see :func:`solve_tick`."""
        solver = self.config.solver
        result = solve_tick(
            problem, self.working_set, solver.active_tolerance, solver.max_iterations
        )
        if result.status is StepStatus.SOLVED:
            self.working_set = result.carried
        return result

    @exclusive
    def second_order(self, q: object, working_set: Iterable[int] = ()) -> float:
        """Smallest eigenvalue of the reduced Hessian of condition (10) at ``q`` for the task
        and the working rows ``working_set`` (ids): > 0 at a strict minimum of H on the
        constraint manifold. See :func:`reduced_hessian_min_eigenvalue`."""
        ids = row_ids(working_set)

        def constraints(x: np.ndarray) -> np.ndarray:
            problem = self._build(x, np.zeros(6), 1.0, None)
            index = {int(i): k for k, i in enumerate(problem.rows.ids)}
            missing = sorted(set(ids) - set(index))
            if missing:
                raise InputError(f"working_set ids {missing} are not rows at this q")
            return np.vstack([problem.J, problem.rows.G[[index[i] for i in ids]]])

        def gradient(x: np.ndarray) -> np.ndarray:
            return total(self.objectives, self._kinematics(x))[1]

        return reduced_hessian_min_eigenvalue(self.check_q(q), gradient, constraints)


def solve_tick(
    problem: TickProblem, previous: frozenset[int], tolerance: float, max_iterations: int = 50
) -> WorkingSetResult:
    """BASIC over ``problem`` from W(k-1) = ``previous`` (ids; ids no longer among the
    tick's rows are dropped: those constraints left the detection distance). ``tolerance``:
    |mu| at or below it counts as zero."""
    rows = problem.rows
    ids = rows.ids
    start = [k for i in previous for k in np.flatnonzero(ids == i).tolist()]
    basic = Basic(problem, previous, tolerance, max_iterations)
    status, working, solution, iterations = basic.run(start)
    if solution is None and start:  # a carried W that is degenerate or cycles: start afresh
        status, working, solution, more = basic.run([])
        iterations += more
    n, m = problem.n, problem.J.shape[0]
    duals = np.zeros(len(rows))
    working_rows = np.array(working, dtype=int)
    if solution is None:
        qdot, y, carried = np.zeros(n), np.zeros(m), previous
        mu_14 = np.zeros(len(working))
    else:
        qdot, y, mu_14 = solution.qdot, solution.y, solution.mu_14
        duals[working_rows] = solution.mu
        carried = basic.carried(working, solution.mu)
    return result_of(
        problem,
        qdot,
        working_rows,
        duals,
        y,
        status,
        WorkingSetResult,
        working_set=ids[working_rows],
        mu_14=mu_14,
        iterations=iterations,
        carried=frozenset(int(i) for i in carried),
    )


def reduced_hessian_min_eigenvalue(
    q: np.ndarray,
    gradient: Callable[[np.ndarray], np.ndarray],
    constraints: Callable[[np.ndarray], np.ndarray],
    step: float = 1e-5,
) -> float:
    """Smallest eigenvalue of ``Z_w (grad^2 L) Z_w^T``, the second-order condition (10).

    ``gradient(q)`` is grad H (n,), ``constraints(q)`` the gradients of the task and of the
    working constraints as rows (p, n). The multipliers come from stationarity at ``q``
    (least squares: exact at a first-order point), the Hessian of the Lagrangian from
    central differences of ``grad H + C^T nu`` with nu fixed, and Z_w spans the null space
    of C(q). A diagnostic, not the hot path.
    """
    q = np.asarray(q, dtype=float)
    C = constraints(q)
    nu = -np.linalg.lstsq(C.T, gradient(q), rcond=None)[0]

    def lagrangian_gradient(x: np.ndarray) -> np.ndarray:
        return gradient(x) + constraints(x).T @ nu

    n = q.size
    hessian = np.zeros((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = step
        hessian[:, k] = (lagrangian_gradient(q + e) - lagrangian_gradient(q - e)) / (2 * step)
    hessian = 0.5 * (hessian + hessian.T)
    _, s, vt = np.linalg.svd(C)
    rank = int(np.sum(s > 1e-10 * max(1.0, s.max(initial=0.0))))
    Z = vt[rank:].T  # (n, n - rank)
    if Z.shape[1] == 0:
        return float("inf")  # no free direction: the condition holds trivially
    return float(np.linalg.eigvalsh(Z.T @ hessian @ Z).min())
