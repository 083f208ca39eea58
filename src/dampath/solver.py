"""The interface both methods share: ``build`` a tick's problem, ``solve`` it, ``step`` = both.

An :class:`IKSolver` holds the robot (placed in the scene's world frame), the distance
engine, the tick state, the weight matrix, the objectives, the task and the limits. Per tick,
``build(q, xdot_d, dt, target)`` updates the state once and asks every part for its share of
the :class:`~dampath.problem.TickProblem`; ``solve(problem)`` returns a
:class:`~dampath.result.StepResult`. User limits and objectives (the protocols of
:mod:`dampath.limits` and :mod:`dampath.objective`) are passed to the constructor and are
treated exactly as the built-ins.

Row ids (``docs/qp.md``): the joint limits of eq. (16) are 1..2n, then the velocity limits,
then the user's limits in the order given, each limit a block of ``len(limit.names)`` ids,
then the distance rows.
"""

from __future__ import annotations

import abc
import operator
import time
from collections.abc import Iterable, Sequence

import numpy as np

from dampath import kernels
from dampath.config import IKConfig
from dampath.distances import DistanceEngine, DistanceReport
from dampath.errors import ConfigError, InputError, NumericalError, as_positive, as_vector, short
from dampath.limits import DistanceLimits, JointLimits, Limit, Rows, VelocityLimits
from dampath.objective import Checked, Objective, paper_objectives, total, weight_matrix
from dampath.problem import TickProblem
from dampath.result import StepResult
from dampath.robots.robot import Robot
from dampath.scene import Scene
from dampath.state import TickState
from dampath.task import PoseTask, check_target

#: The largest twist component (m/s, rad/s) and the range of tick periods (s) a tick accepts.
MAX_TWIST = 1000.0
MIN_PERIOD, MAX_PERIOD = 1e-6, 1.0


class IKSolver(abc.ABC):
    """Velocity IK of ``robot`` in ``scene`` (``None``: no obstacles, the world is the
    robot's base frame) with ``config`` (default :class:`~dampath.config.IKConfig`), extra
    ``limits`` and ``objectives``."""

    #: The method's name in results and files.
    method = ""

    def __init__(
        self,
        robot: Robot,
        scene: Scene | None = None,
        config: IKConfig | None = None,
        *,
        limits: Sequence[Limit] = (),
        objectives: Sequence[Objective] = (),
    ) -> None:
        self.config = config or IKConfig()
        self.scene = scene
        self.robot = robot.placed(scene.base_pose) if scene is not None else robot
        dist = self.config.distances
        self.engine = (
            DistanceEngine(
                self.robot,
                scene,
                dist.detection_distance,
                seam_band=dist.seam_band,
                margin=dist.coherence_margin,
            )
            if scene is not None
            else None
        )
        self.state = TickState(self.robot, self.engine)
        self.M = weight_matrix(self.robot, self.config.weights)
        payload = scene.payload if scene is not None else None
        for k, objective in enumerate(objectives):
            if not isinstance(objective, Objective):
                raise InputError(f"objectives[{k}] ({objective!r}) has no evaluate(state)")
        builtin = paper_objectives(self.robot, self.config.objective, payload)
        checked = [Checked(objective, self.robot.n) for objective in objectives]
        self.objectives: list[Objective] = [*builtin, *checked]
        self.task = PoseTask(self.robot, self.config.task.gain)
        self.limits = self._limits(list(limits))
        sizes = [len(limit.names) for limit in self.limits]
        self._first_ids = np.concatenate([[1], 1 + np.cumsum(sizes)[:-1]]).astype(int).tolist()
        self._user = {id(limit) for limit in limits}
        self._probe: TickState | None = None
        self._prepare()

    @abc.abstractmethod
    def _prepare(self) -> None:
        """What a method sets up beyond the shared parts (its backend, its carried state)."""

    def reset(self, working_set: Iterable[int] = ()) -> None:
        """Start the next tick from the rows ``working_set`` (ids), forgetting what the
        method carried: the working-set method's W(k-1) (START's W(0) for a run), the QP's
        warm start (DAQP's first working set). A run starts with it, so that its ticks do
        not depend on what the solver did before."""
        try:
            ids = frozenset(operator.index(i) for i in working_set)
        except TypeError:
            raise InputError(
                f"working_set must hold integer row ids, got {short(working_set)}"
            ) from None
        self._reset(ids)

    @abc.abstractmethod
    def _reset(self, working_set: frozenset[int]) -> None:
        """Set the carried state for the next tick."""

    def _limits(self, user: list[Limit]) -> list[Limit]:
        """Joint limits, velocity limits, the user's, distance rows; names unique."""
        n, cfg = self.robot.n, self.config
        limits: list[Limit] = [JointLimits(self.robot, cfg.joint_limits.gain)]
        if cfg.joint_limits.velocity is not None:
            if len(cfg.joint_limits.velocity) != n:
                raise ConfigError(
                    f"field 'joint_limits.velocity' must hold {n} values, "
                    f"got {list(cfg.joint_limits.velocity)}"
                )
            limits.append(VelocityLimits(self.robot, np.array(cfg.joint_limits.velocity)))
        for k, limit in enumerate(user):
            if not isinstance(limit, Limit):
                raise InputError(f"limits[{k}] ({limit!r}) needs names and rows(state, dt)")
        limits += user
        if self.engine is not None:
            dist = cfg.distances
            limits.append(DistanceLimits(self.engine.names, dist.safety_distance, dist.gain))
        names = [name for limit in limits for name in limit.names]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise InputError(f"row names must be unique across limits, repeated: {repeated}")
        return limits

    def build(self, q: object, xdot_d: object, dt: object, target: object = None) -> TickProblem:
        """The problem at ``q`` (n,) for desired twist ``xdot_d`` (6,; each component at most
        ``MAX_TWIST`` m/s or rad/s), period ``dt`` (s, in [``MIN_PERIOD``, ``MAX_PERIOD``])
        and optional desired pose ``target`` (4x4, within 1000 m of the origin)."""
        xdot_d = as_vector("xdot_d", xdot_d, 6, MAX_TWIST)
        dt = as_positive("dt", dt, "seconds", MAX_PERIOD, MIN_PERIOD)
        target = None if target is None else check_target(target)
        state = self.state.update(q)
        start = time.perf_counter()
        value, grad = total(self.objectives, state)
        jac, b = self.task.rows(state, xdot_d, target)
        middle = time.perf_counter()
        rows = Rows.stack(
            [self._rows(limit, state, dt) for limit in self.limits], self.robot.n, self._first_ids
        )
        k_h = self.config.objective.k_h
        problem = TickProblem(
            state.q,
            self.M,
            k_h * grad,
            jac,
            b,
            rows,
            value,
            grad,
            k_h,
            state.distances,
            {
                **state.timings,
                "objective": middle - start,
                "assembly": time.perf_counter() - middle,
            },
        )
        if not kernels.finite(problem.c, rows.G, rows.h):
            raise NumericalError(
                f"the tick at q = {state.q.tolist()} has a non-finite gradient or row"
            )
        return problem

    def _rows(self, limit: Limit, state: TickState, dt: float) -> Rows:
        """A limit's rows (local ids); a user limit's rows are checked."""
        rows = limit.rows(state, dt)
        if id(limit) in self._user:
            check_rows(limit, rows, self.robot.n)
        return rows

    def solve(self, problem: TickProblem) -> StepResult:
        """The tick's answer to ``problem``; ``timings`` gain ``solve`` and ``total``."""
        start = time.perf_counter()
        result = self._solve(problem)
        result.timings["solve"] = time.perf_counter() - start
        result.timings["total"] = sum(result.timings.values())
        return result

    @abc.abstractmethod
    def _solve(self, problem: TickProblem) -> StepResult:
        """The method itself."""

    def step(self, q: object, xdot_d: object, dt: object, target: object = None) -> StepResult:
        """One tick: :meth:`build`, then :meth:`solve`."""
        return self.solve(self.build(q, xdot_d, dt, target))

    def objective(self, q: object) -> float:
        """H(q), the sum of the objectives."""
        return total(self.objectives, self._kinematics(q))[0]

    def gradient(self, q: object) -> np.ndarray:
        """grad H(q), shape (n,), analytic."""
        return total(self.objectives, self._kinematics(q))[1]

    def distances(self, q: object) -> DistanceReport | None:
        """The distance report at ``q`` (None without a scene)."""
        return None if self.engine is None else self.engine.compute(q)

    def _kinematics(self, q: object) -> TickState:
        """A state at ``q`` without distances, apart from the tick's own."""
        if self._probe is None:
            self._probe = TickState(self.robot)
        return self._probe.update(q)


def check_rows(limit: Limit, rows: Rows, n: int) -> None:
    """A user limit's rows must have consistent shapes and ids within its names."""
    what, count = type(limit).__name__, len(rows.names)
    shapes = [rows.G.shape, rows.h.shape, rows.ids.shape, rows.value.shape, rows.gain.shape]
    want = [(count, n), (count,), (count,), (count,), (count,)]
    if shapes != want or len(rows.family) != count:
        raise InputError(f"{what}.rows: G, h, ids, value, gain have shapes {shapes}, want {want}")
    if count and (rows.ids.min() < 0 or rows.ids.max() >= len(limit.names)):
        raise InputError(f"{what}.rows: ids {rows.ids.tolist()} outside 0..{len(limit.names) - 1}")
