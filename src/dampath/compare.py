"""Tick-by-tick validation of the QP against the paper's working-set method.

Both methods solve the *same* :class:`~dampath.problem.TickProblem` (built once, by the QP's
builder), so a difference is a difference of the methods, not of their inputs. Multipliers
compare without scaling: the QP's dual z of a working row equals mu_W of the working-set
method (``docs/working_set.md``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from dampath.qp import VelocityIK
from dampath.result import StepStatus
from dampath.working_set import WorkingSetIK

#: reference(t) -> (xdot_d (6,), target 4x4 or None), t in s.
Reference = Callable[[float], tuple[np.ndarray, np.ndarray | None]]


@dataclass(frozen=True)
class TickComparison:
    """One tick solved by both methods from the same state.

    ``velocity_difference`` max |qdot_QP - qdot_WS| (rad/s, m/s); ``same_set`` whether the
    QP's active set equals W; ``multiplier_difference`` max |z_W - mu_W| over W (NaN when
    the sets differ); the two statuses, the QP's active ids and W.
    """

    velocity_difference: float
    same_set: bool
    multiplier_difference: float
    qp_status: StepStatus
    ws_status: StepStatus
    qp_active: np.ndarray
    working_set: np.ndarray
    qp_qdot: np.ndarray
    ws_qdot: np.ndarray
    carried: frozenset[int]

    @property
    def feasible(self) -> bool:
        """The QP's hard problem was solved (the comparison's premise)."""
        return self.qp_status is StepStatus.SOLVED


def compare_tick(
    qp: VelocityIK,
    ws: WorkingSetIK,
    q: object,
    xdot_d: object,
    dt: object,
    target: object = None,
    working_set: Iterable[int] = (),
) -> TickComparison:
    """Solve one tick with both methods; the working-set method starts from
    W(k-1) = ``working_set`` (ids)."""
    problem, _ = qp.builder.build(q, xdot_d, dt, target)
    a = qp.solve(problem)
    b = ws.solve(problem, frozenset(int(i) for i in working_set))
    qp_active = np.sort(problem.rows.ids[a.active])
    same = bool(np.array_equal(qp_active, np.sort(b.working_set)))
    order = np.searchsorted(problem.rows.ids, b.working_set)
    duals = a.z[order] if same else np.array([np.nan])
    difference = float(np.max(np.abs(duals - b.multipliers), initial=0.0)) if same else np.nan
    return TickComparison(
        velocity_difference=float(np.max(np.abs(a.qdot - b.qdot))),
        same_set=same,
        multiplier_difference=difference,
        qp_status=a.status,
        ws_status=b.status,
        qp_active=qp_active,
        working_set=np.sort(b.working_set),
        qp_qdot=a.qdot,
        ws_qdot=b.qdot,
        carried=b.carried,
    )


@dataclass(frozen=True)
class TrajectoryComparison:
    """Per-tick agreement along a trajectory driven by one method (arrays of length T),
    and the divergence of the two methods' own integrations from the same start.

    ``divergence`` (T,) max |q_QP(t) - q_WS(t)| (rad, m) when each integrates its own
    velocities; ``qp_sets`` and ``ws_sets`` the sets of every driven tick.
    """

    times: np.ndarray
    velocity_difference: np.ndarray
    same_set: np.ndarray
    feasible: np.ndarray
    qp_sets: tuple[tuple[int, ...], ...]
    ws_sets: tuple[tuple[int, ...], ...]
    divergence: np.ndarray

    @property
    def fraction_same_sets(self) -> float:
        """Share of feasible ticks whose QP active set equals W."""
        feasible = self.feasible
        return float(np.mean(self.same_set[feasible])) if feasible.any() else float("nan")

    @property
    def max_velocity_difference(self) -> float:
        return float(np.max(self.velocity_difference, initial=0.0))

    @property
    def max_divergence(self) -> float:
        return float(np.max(self.divergence, initial=0.0))


def compare_trajectory(
    qp: VelocityIK,
    ws: WorkingSetIK,
    q0: np.ndarray,
    reference: Reference,
    dt: float,
    ticks: int,
    driver: str = "qp",
    working_set: Iterable[int] = (),
) -> TrajectoryComparison:
    """Integrate ``ticks`` ticks of period ``dt`` from ``q0`` (explicit Euler), driven by
    ``driver`` ("qp" or "working-set"), comparing the other method at every state; then
    integrate each method on its own from ``q0`` and record how far they drift apart.
    ``working_set`` is W(0)."""
    if driver not in ("qp", "working-set"):
        raise ValueError(f"driver must be 'qp' or 'working-set', got {driver!r}")
    q = np.array(q0, dtype=float)
    carried = frozenset(int(i) for i in working_set)
    ticks_compared = []
    for k in range(ticks):
        xdot_d, target = reference(k * dt)
        tick = compare_tick(qp, ws, q, xdot_d, dt, target, carried)
        if tick.ws_status is StepStatus.SOLVED:
            carried = tick.carried
        ticks_compared.append(tick)
        q = q + dt * (tick.qp_qdot if driver == "qp" else tick.ws_qdot)
    return TrajectoryComparison(
        times=dt * np.arange(ticks),
        velocity_difference=np.array([t.velocity_difference for t in ticks_compared]),
        same_set=np.array([t.same_set for t in ticks_compared]),
        feasible=np.array([t.feasible for t in ticks_compared]),
        qp_sets=tuple(tuple(t.qp_active.tolist()) for t in ticks_compared),
        ws_sets=tuple(tuple(t.working_set.tolist()) for t in ticks_compared),
        divergence=own_divergence(qp, ws, q0, reference, dt, ticks, working_set),
    )


def own_divergence(
    qp: VelocityIK,
    ws: WorkingSetIK,
    q0: np.ndarray,
    reference: Reference,
    dt: float,
    ticks: int,
    working_set: Iterable[int] = (),
) -> np.ndarray:
    """max |q_QP - q_WS| (T,) when each method integrates its own trajectory from q0."""
    q_qp = np.array(q0, dtype=float)
    q_ws = q_qp.copy()
    ws.reset(working_set)
    divergence = np.zeros(ticks)
    for k in range(ticks):
        xdot_d, target = reference(k * dt)
        q_qp = q_qp + dt * qp.step(q_qp, xdot_d, dt, target).qdot
        q_ws = q_ws + dt * ws.step(q_ws, xdot_d, dt, target).qdot
        divergence[k] = float(np.max(np.abs(q_qp - q_ws)))
    return divergence


def random_ticks(
    qp: VelocityIK, count: int, seed: int = 5
) -> Iterator[tuple[np.ndarray, np.ndarray, float]]:
    """``count`` random ticks (q, xdot_d, dt) for comparing the methods: q collision-free
    in the QP's scene (if any) with up to two joints within 0.1 mrad of a limit, a twist of
    0.2 m/s or rad/s per component (standard deviation) and dt from 1 to 30 ms."""
    robot, engine = qp.robot, qp.builder.engine
    rng = np.random.default_rng(seed)
    lo, hi = robot.limits.lower, robot.limits.upper
    for _ in range(count):
        q = robot.random_configuration(rng)
        while engine is not None and engine.compute(q).distance.min() < 0.0:
            q = robot.random_configuration(rng)
        for k in rng.choice(robot.n, size=rng.integers(0, 3), replace=False):
            q[k] = hi[k] - 1e-4 if rng.random() < 0.5 else lo[k] + 1e-4
        yield q, rng.normal(scale=0.2, size=6), float(10 ** rng.uniform(-3, -1.5))
