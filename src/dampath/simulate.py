"""The simulation of one or both methods along a scenario's path: :func:`simulate` (one
method from a :class:`Begin`, explicit Euler at the scenario's rate), what it records
(:class:`Run`), and :func:`run` (START, then the runs). Result files are written by
:mod:`dampath.report`."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from dampath import kernels
from dampath.clearance import DistanceReport
from dampath.compare import Agreement, TickComparison, divergence, drive
from dampath.methods import METHODS
from dampath.realtime import gc_paused
from dampath.result import StepResult, StepStatus
from dampath.scenario import Scenario, make_solver
from dampath.solver import IKSolver
from dampath.start import StartReport, check_start, optimal_start


class Begin(Protocol):
    """Where a run starts: ``q`` (n,) and W(0) ``working_set`` (row ids)."""

    @property
    def q(self) -> np.ndarray: ...

    @property
    def working_set(self) -> tuple[int, ...]: ...


@dataclass
class Run:
    """One method's trajectory, tick by tick (T ticks, ``q`` has T + 1 rows).

    ``position_error`` (m) and ``orientation_error`` (rad) of the tool against the path,
    ``clearance`` the smallest distance (m) and ``clearance_by_part`` per scene part (and
    ``robot``), all after each tick, at the new configuration; ``active``,
    ``active_names`` and ``multipliers`` of each tick; ``tick_time`` (s) per tick (the sum
    of its phases); ``agreement`` with the shadowing method, if there was one; ``backend``
    the QP backend ("" for the working-set method).
    """

    method: str
    times: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    clearance: np.ndarray
    clearance_by_part: dict[str, np.ndarray]
    active: list[tuple[int, ...]]
    active_names: list[tuple[str, ...]]
    multipliers: list[tuple[float, ...]]
    status: list[str]
    tick_time: np.ndarray
    agreement: Agreement | None = None
    backend: str = ""


class _Recorder:
    """What :func:`simulate` keeps of every tick (an observer of :func:`drive`): numbers
    only, never the results themselves, so that a long run does not burden the garbage
    collector of the loop it times."""

    def __init__(
        self,
        scenario: Scenario,
        solver: IKSolver,
        progress: Callable[[], object],
        halt: bool = False,
    ):
        self.scenario, self.solver, self.progress = scenario, solver, progress
        self.halt = halt
        self.parts = scenario.scene.part_names
        self.qdot: list[np.ndarray] = []
        self.errors: list[np.ndarray] = []
        self.clearance: list[list[float]] = []  # per check: [minimum, per part..., robot]
        self.active: list[tuple[int, ...]] = []
        self.names: list[tuple[str, ...]] = []
        self.multipliers: list[tuple[float, ...]] = []
        self.status: list[str] = []
        self.tick_time: list[float] = []
        self.agreement = Agreement()
        self._q: np.ndarray | None = None  # the configuration of the next tick

    def check(self, report: DistanceReport | None) -> None:
        """The clearances of a tick's distance report (real geometry, at its q)."""
        if report is None:
            self.clearance.append([math.inf] * (len(self.parts) + 2))
            return
        best = report.per_part(self.parts)
        by_part = [best.get(p, ("", math.inf))[1] for p in [*self.parts, "robot"]]
        self.clearance.append([float(report.distance.min()), *by_part])

    def observe(
        self, k: int, q: np.ndarray, result: StepResult, comparison: TickComparison | None
    ) -> bool:
        if k:  # this tick's distances, at q_k, are the check of tick k - 1
            self.check(self._report(result))
        pose = self.scenario.path.at((k + 1) * self.scenario.dt)[0]
        self.errors.append(kernels.pose_error(self.solver.robot.fk(q), pose))  # plain arrays
        self.qdot.append(result.qdot)
        self.active.append(tuple(result.active.tolist()))
        self.names.append(result.active_names)
        self.multipliers.append(tuple(result.multipliers.tolist()))
        self.status.append(str(result.status))
        self.tick_time.append(result.timings["total"])
        if comparison is not None:
            self.agreement.add(comparison)
        self._q = q
        self.progress()
        return self.halt and result.status is not StepStatus.SOLVED

    def _report(self, result: StepResult) -> DistanceReport | None:
        """The distances at the q the tick was built at: the tick's own, or, for a tick
        solved elsewhere (the service), the solver's measure of them here."""
        if result.problem is not None:
            return result.problem.distances
        return self.solver.distances(self._q)

    def run(self, q: np.ndarray, shadowed: bool) -> Run:
        self.check(self.solver.distances(q[-1]))  # the last tick's check
        scenario, n = self.scenario, self.solver.robot.n
        errors = np.array(self.errors).reshape(-1, 6)
        clearance = np.array(self.clearance)
        return Run(
            method=self.solver.method,
            times=scenario.dt * np.arange(1, len(self.qdot) + 1),
            q=q,
            qdot=np.array(self.qdot).reshape(-1, n),
            position_error=np.linalg.norm(errors[:, :3], axis=1),
            orientation_error=np.linalg.norm(errors[:, 3:], axis=1),
            clearance=clearance[:, 0],
            clearance_by_part={
                p: clearance[:, 1 + i] for i, p in enumerate([*self.parts, "robot"])
            },
            active=self.active,
            active_names=self.names,
            multipliers=self.multipliers,
            status=self.status,
            tick_time=np.array(self.tick_time),
            agreement=self.agreement if shadowed else None,
            backend=getattr(self.solver, "solver", ""),
        )


def simulate(
    scenario: Scenario,
    solver: IKSolver,
    start: Begin,
    shadow: IKSolver | None = None,
    progress: Callable[[], object] = lambda: None,
    halt: bool = False,
) -> Run:
    """Integrate the path with ``solver`` from theta(0), W(0) (explicit Euler at the
    scenario's rate, :func:`dampath.compare.drive`). With ``shadow`` (the other method),
    it solves every tick's problem too and their agreement is recorded. ``progress()`` is
    called after every tick. With ``halt``, the run ends at its first tick that is not
    solved (a screening run: it has failed). The loop runs with the cyclic garbage
    collector paused (:func:`dampath.realtime.gc_paused`)."""
    for method in (solver, shadow):
        if method is not None:
            method.reset(start.working_set)
    recorder = _Recorder(scenario, solver, progress, halt)
    with gc_paused():  # as a controller's loop runs (dampath.realtime)
        q = drive(
            solver,
            start.q,
            scenario.reference,
            scenario.dt,
            scenario.ticks,
            shadow,
            recorder.observe,
        )
    return recorder.run(q, shadow is not None)


def run(
    scenario: Scenario,
    methods: list[str],
    solver_name: str | None = None,
    progress: Callable[[str, int], AbstractContextManager[Any]] | None = None,
    remote: Callable[[IKSolver], Any] | None = None,
) -> tuple[StartReport, list[Run]]:
    """START, then a run of each of ``methods``. With both, the QP's run is shadowed by the
    working-set method (tick-by-tick agreement), and the divergence of the two runs is put
    into that agreement. ``progress(method, ticks)`` gives a context whose ``update()`` is
    called after every tick (a tqdm bar, say). ``remote(local)``: the solver whose ticks the
    one method's run takes instead of ``local``'s (a service's: the CLI's ``--via``), with
    ``step``, ``reset``, ``distances``, ``robot``, ``method`` and ``solver``; START and the
    checks stay here, with ``local``."""
    solvers = {m: make_solver(scenario, m, solver_name) for m in METHODS}
    start = optimal_start(scenario, solvers["qp"], solvers["working-set"])
    check_start(start, scenario)
    if remote is not None:
        (method,) = methods
        with (progress or no_progress)(method, scenario.ticks) as bar:
            return start, [simulate(scenario, remote(solvers[method]), start, None, bar.update)]
    both = set(methods) == set(METHODS)
    runs = []
    for method in methods:
        shadow = solvers["working-set"] if both and method == "qp" else None
        with (progress or no_progress)(method, scenario.ticks) as bar:
            runs.append(simulate(scenario, solvers[method], start, shadow, bar.update))
    if both:
        qp, ws = (next(r for r in runs if r.method == m) for m in METHODS)
        assert qp.agreement is not None
        qp.agreement.divergence = divergence(qp.q, ws.q)
    return start, runs


class _Silent:
    def update(self, count: int = 1) -> None:
        """No progress to show."""


@contextmanager
def no_progress(method: str, ticks: int) -> Iterator[_Silent]:
    """A progress context that shows nothing."""
    yield _Silent()
