"""Tick-by-tick validation of the QP against the paper's working-set method.

Both methods solve the *same* :class:`~dampath.problem.TickProblem` (built once, by the
method that drives), so a difference is a difference of the methods, not of their inputs.
Multipliers compare without scaling: the QP's dual z of a working row equals mu_W of the
working-set method (``docs/working_set.md``).

One definition of agreement serves the tests, the benchmarks and ``summary.json``: the
*same set* means the QP's active ids equal W, and the share of ticks with the same set is
counted over the ticks whose hard QP was solved (the comparison's premise).
:func:`drive` is the one loop that integrates a method along a reference and shadows it
with the other.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from dampath.qp import VelocityIK
from dampath.result import StepResult, StepStatus
from dampath.solver import IKSolver
from dampath.working_set import WorkingSetIK

#: reference(t) -> (xdot_d (6,), target 4x4 or None), t in s.
Reference = Callable[[float], tuple[np.ndarray, np.ndarray | None]]
#: observe(k, q after tick k, the driver's result, the comparison or None).
Observer = Callable[[int, np.ndarray, StepResult, "TickComparison | None"], object]


@dataclass(frozen=True)
class TickComparison:
    """One problem solved by both methods: the two results and how they differ.

    ``velocity_difference`` max |qdot_QP - qdot_WS| (rad/s, m/s); ``same_set`` whether the
    QP's active ids equal W; ``multiplier_difference`` max |z_W - mu_W| over W (NaN when the
    sets differ).
    """

    qp: StepResult
    ws: StepResult
    velocity_difference: float
    same_set: bool
    multiplier_difference: float

    @property
    def feasible(self) -> bool:
        """The QP's hard problem was solved (the comparison's premise)."""
        return self.qp.status is StepStatus.SOLVED


def compare_results(qp: StepResult, ws: StepResult) -> TickComparison:
    """Compare the two methods' results of one problem."""
    same = bool(np.array_equal(np.sort(qp.active), np.sort(ws.active)))
    difference = np.nan
    if same:
        z = dict(zip(qp.active.tolist(), qp.multipliers.tolist(), strict=True))
        mu = [z[i] for i in ws.active.tolist()]
        difference = float(np.max(np.abs(np.array(mu) - ws.multipliers), initial=0.0))
    velocity = float(np.max(np.abs(qp.qdot - ws.qdot)))
    return TickComparison(qp, ws, velocity, same, difference)


def compare_tick(
    qp: VelocityIK,
    ws: WorkingSetIK,
    q: object,
    xdot_d: object,
    dt: object,
    target: object = None,
    working_set: Iterable[int] = (),
) -> TickComparison:
    """Solve one tick with both methods, the working-set method from W(k-1) =
    ``working_set`` (ids; ``ws`` then carries the tick's W)."""
    problem = qp.build(q, xdot_d, dt, target)
    ws.reset(working_set)
    return compare_results(qp.solve(problem), ws.solve(problem))


@dataclass
class Agreement:
    """Per-tick agreement along a trajectory (arrays of length T) and the divergence of the
    two methods' own integrations from the same start (``divergence``, max |q_QP - q_WS|,
    rad and m; empty until set)."""

    same_set: list[bool] = field(default_factory=list)
    feasible: list[bool] = field(default_factory=list)
    velocity_difference: list[float] = field(default_factory=list)
    multiplier_difference: list[float] = field(default_factory=list)
    qp_sets: list[tuple[int, ...]] = field(default_factory=list)
    ws_sets: list[tuple[int, ...]] = field(default_factory=list)
    divergence: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def add(self, tick: TickComparison) -> None:
        self.same_set.append(tick.same_set)
        self.feasible.append(tick.feasible)
        self.velocity_difference.append(tick.velocity_difference)
        self.multiplier_difference.append(tick.multiplier_difference)
        self.qp_sets.append(tuple(sorted(tick.qp.active.tolist())))
        self.ws_sets.append(tuple(sorted(tick.ws.active.tolist())))

    @property
    def compared(self) -> int:
        """Ticks whose hard QP was solved."""
        return int(np.sum(self.feasible))

    @property
    def fraction_same_sets(self) -> float:
        """Share of the compared ticks whose QP active set equals W (NaN: none compared)."""
        same, feasible = np.array(self.same_set), np.array(self.feasible, dtype=bool)
        return float(np.mean(same[feasible])) if feasible.any() else float("nan")

    @property
    def max_velocity_difference(self) -> float:
        return float(np.max(self.velocity_difference, initial=0.0))

    @property
    def max_multiplier_difference(self) -> float:
        """Over the ticks with the same set."""
        values = np.array(self.multiplier_difference)
        return float(np.max(values[np.array(self.same_set, dtype=bool)], initial=0.0))

    @property
    def max_divergence(self) -> float:
        return float(np.max(self.divergence, initial=0.0))

    def summary(self) -> dict[str, float | int]:
        """The figures of ``summary.json``."""
        return {
            "ticks": len(self.same_set),
            "compared_ticks": self.compared,
            "fraction_same_sets": self.fraction_same_sets,
            "max_velocity_difference": self.max_velocity_difference,
            "max_multiplier_difference": self.max_multiplier_difference,
            "max_divergence": self.max_divergence,
        }


def drive(
    solver: IKSolver,
    q0: np.ndarray,
    reference: Reference,
    dt: float,
    ticks: int,
    shadow: IKSolver | None = None,
    observe: Observer | None = None,
) -> np.ndarray:
    """Integrate ``ticks`` ticks of period ``dt`` from ``q0`` with ``solver`` (explicit
    Euler); the positions (ticks + 1, n). With ``shadow`` (the other method), every tick's
    problem is solved by it too and compared; ``observe`` sees every tick, and a true
    answer from it ends the run there (the positions so far)."""
    q = np.array(q0, dtype=float)
    qs = [q]
    for k in range(ticks):
        xdot_d, target = reference(k * dt)
        result = solver.step(q, xdot_d, dt, target)
        comparison = None
        if shadow is not None:
            other = shadow.solve(result.problem)
            pair = (result, other) if solver.method == "qp" else (other, result)
            comparison = compare_results(*pair)
        q = q + dt * result.qdot
        qs.append(q)
        if observe is not None and observe(k, q, result, comparison):
            break  # the observer asks to stop here
    return np.array(qs)


def divergence(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """max |q_a - q_b| (T,) per tick of two trajectories (T + 1, n) from the same start."""
    return np.max(np.abs(q_a[1:] - q_b[1:]), axis=1)


def compare_trajectory(
    qp: VelocityIK,
    ws: WorkingSetIK,
    q0: np.ndarray,
    reference: Reference,
    dt: float,
    ticks: int,
    driver: str = "qp",
    working_set: Iterable[int] = (),
) -> Agreement:
    """Drive ``ticks`` ticks with ``driver`` ("qp" or "working-set") from ``q0`` and W(0) =
    ``working_set``, shadowed by the other method; then integrate the other on its own from
    the same start, for the divergence."""
    if driver not in ("qp", "working-set"):
        raise ValueError(f"driver must be 'qp' or 'working-set', got {driver!r}")
    leader, other = (qp, ws) if driver == "qp" else (ws, qp)
    agreement = Agreement()
    ws.reset(working_set)
    driven = drive(leader, q0, reference, dt, ticks, other, lambda k, q, r, c: agreement.add(c))
    ws.reset(working_set)
    agreement.divergence = divergence(driven, drive(other, q0, reference, dt, ticks))
    return agreement


def random_ticks(
    qp: IKSolver, count: int, seed: int = 5
) -> Iterator[tuple[np.ndarray, np.ndarray, float]]:
    """``count`` random ticks (q, xdot_d, dt) for comparing the methods: q collision-free
    in the solver's scene (if any) with up to two joints within 0.1 mrad of a limit, a twist
    of 0.2 m/s or rad/s per component (standard deviation) and dt from 1 to 30 ms."""
    robot = qp.robot
    rng = np.random.default_rng(seed)
    lo, hi = robot.limits.lower, robot.limits.upper
    for _ in range(count):
        q = robot.random_configuration(rng)
        while qp.engine is not None and qp.engine.compute(q).distance.min() < 0.0:
            q = robot.random_configuration(rng)
        for k in rng.choice(robot.n, size=rng.integers(0, 3), replace=False):
            q[k] = hi[k] - 1e-4 if rng.random() < 0.5 else lo[k] + 1e-4
        yield q, rng.normal(scale=0.2, size=6), float(10 ** rng.uniform(-3, -1.5))
