"""What one tick returns, whichever method solved it."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from dampath import kernels

if TYPE_CHECKING:  # a result names its problem; a client has results, not problems
    from dampath.problem import TickProblem

R = TypeVar("R", bound="StepResult")


class StepStatus(enum.StrEnum):
    """How a tick ended. ``recovering``: q was outside its joint limits (within the
    recovery band) and the answer moves it back, the task relaxed if it had to be
    (``task_residual`` says). The last three are the working-set method's (its loop
    guards, ``qdot = 0``)."""

    SOLVED = "solved"
    TASK_RELAXED = "task relaxed"
    RECOVERING = "recovering"
    INFEASIBLE = "infeasible"
    CYCLED = "cycled"
    ITERATION_LIMIT = "iteration limit"
    DEGENERATE = "degenerate"


@dataclass(slots=True)  # not frozen: a frozen one costs ~1 us more per tick to build
class StepResult:
    """One tick's answer.

    ``qdot`` (n,) rad/s and m/s; ``active`` the ids of the inequality rows active at the
    solution, ``active_names`` their names and ``multipliers`` their multipliers z (same
    order, >= 0 for a row that holds the solution back); ``status``; ``task_residual`` =
    |J qdot - b| (m/s and rad/s mixed); ``timings`` per phase (s); ``problem`` the tick's
    problem as solved (None from :class:`dampath.Client`: it stays in the server); ``duals``
    z of all its rows (k,) and ``task_duals`` y of the task rows
    (6,), in the convention ``M qdot + c + J^T y + G^T z = 0``, ``z >= 0``.
    """

    qdot: np.ndarray
    active: np.ndarray
    active_names: tuple[str, ...]
    multipliers: np.ndarray
    status: StepStatus
    task_residual: float
    problem: TickProblem | None = field(repr=False)
    duals: np.ndarray = field(repr=False)
    task_duals: np.ndarray = field(repr=False)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def named_multipliers(self) -> dict[str, float]:
        """The multiplier of every active row, by row name."""
        return dict(zip(self.active_names, self.multipliers.tolist(), strict=True))


def result_of(
    problem: TickProblem,
    qdot: np.ndarray,
    rows: np.ndarray,
    duals: np.ndarray,
    task_duals: np.ndarray,
    status: StepStatus,
    kind: type[R] = StepResult,  # type: ignore[assignment]
    **extra: object,
) -> R:
    """The :class:`StepResult` (or subclass ``kind``, with its ``extra`` fields) of
    ``problem`` solved by ``qdot`` with active rows ``rows`` (indices into
    ``problem.rows``) and the duals of all rows."""
    names = problem.rows.names
    return kind(
        qdot=qdot,
        active=problem.rows.ids[rows],
        active_names=tuple([names[k] for k in rows.tolist()]),
        multipliers=duals[rows],
        status=status,
        task_residual=kernels.residual_norm(problem.J, qdot, problem.b),
        problem=problem,
        duals=duals,
        task_duals=task_duals,
        timings=dict(problem.timings),
        **extra,
    )
