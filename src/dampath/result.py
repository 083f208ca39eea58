"""What one tick returns, whichever method solved it."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from dampath.problem import TickProblem


class StepStatus(enum.StrEnum):
    """How a tick ended. The last three are the working-set method's (its loop guards)."""

    SOLVED = "solved"
    TASK_RELAXED = "task relaxed"
    INFEASIBLE = "infeasible"
    CYCLED = "cycled"
    ITERATION_LIMIT = "iteration limit"
    DEGENERATE = "degenerate"


@dataclass(frozen=True)
class StepResult:
    """One tick's answer.

    ``qdot`` (n,) rad/s and m/s; ``active`` ids of the inequality rows active at the
    solution and ``multipliers`` their duals z (same order, >= 0); ``status``;
    ``task_residual`` = |J qdot - b| (m/s, rad/s mixed); ``timings`` per phase (s);
    ``problem`` the tick's QP as solved, ``duals`` z of all its rows (k,) and
    ``task_duals`` y of the task rows (6,), in the convention
    ``M qdot + c + J^T y + G^T z = 0``, ``z >= 0``.
    """

    qdot: np.ndarray
    active: np.ndarray
    multipliers: np.ndarray
    status: StepStatus
    task_residual: float
    timings: dict[str, float]
    problem: TickProblem = field(repr=False)
    active_names: tuple[str, ...] = ()
    duals: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    task_duals: np.ndarray = field(default_factory=lambda: np.zeros(6), repr=False)
