"""The interface both methods share: ``build`` a tick's problem, ``solve`` it, ``step`` = both.

An :class:`IKSolver` holds the robot (placed in the scene's world frame), the distance
engine, the tick state, the weight matrix, the objectives, the task and the limits. Per tick,
``build(q, xdot_d, dt, target)`` updates the state once and asks every part for its share of
the :class:`~dampath.problem.TickProblem`; ``solve(problem)`` returns a
:class:`~dampath.result.StepResult`. User limits and objectives (the protocols of
:mod:`dampath.limits` and :mod:`dampath.objective`) are passed to the constructor and are
treated exactly as the built-ins.

Row ids (``docs/qp.md``): the joint limits of eq. (16) are 1..2n, then the velocity limits
(2n+1..4n), then the user's limits in the order given, each limit a block of
``len(limit.names)`` ids, then the distance rows.

The contract of every call (``docs/robustness.md``, "The tick"): inputs are checked before
anything is computed (real, finite numbers in range, of the right shape, in any layout), a
call that raises leaves what the solver carries from tick to tick (the working set, the
warm start) as it was, and a solver serves one call at a time: a call made while another
runs (from a second thread) raises :class:`~dampath.errors.ConcurrencyError`.

Its size (over 400 lines): what both methods share, each check beside what it guards.
"""

from __future__ import annotations

import abc
import functools
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar

import numpy as np

from dampath import kernels
from dampath.clearance import DistanceReport
from dampath.config import IKConfig
from dampath.distances import DistanceEngine
from dampath.errors import (
    ConcurrencyError,
    ConfigError,
    InputError,
    NumericalError,
    as_array,
    as_period,
    as_twist,
    row_id,
    row_ids,
)
from dampath.limits import DistanceLimits, JointLimits, Limit, Rows, VelocityLimits
from dampath.objective import Checked, Objective, paper_objectives, total, weight_matrix
from dampath.problem import TickProblem
from dampath.result import StepResult, StepStatus
from dampath.robots.robot import Robot
from dampath.scene import Scene
from dampath.state import TickState
from dampath.task import PoseTask, check_target

#: How far past a joint limit (rad or m) q may be and still count as inside: the rounding
#: of a tick's integration. Beyond it a tick is ``recovering``.
LIMIT_SLACK = 1e-6

F = TypeVar("F", bound=Callable[..., Any])


def exclusive(method: F) -> F:
    """A solver method that runs only while no other call of the same solver does: the
    solver's state (the tick state, the engine's cache, the carried working set) is one
    tick's, and two threads sharing it would mix their ticks' answers. A second call is a
    :class:`ConcurrencyError`, at once, never a wait."""

    @functools.wraps(method)
    def guarded(self: IKSolver, *args: Any, **kwargs: Any) -> Any:
        if not self._busy.acquire(blocking=False):
            raise ConcurrencyError(
                f"{type(self).__name__}.{method.__name__} was called while another call of "
                "this solver runs (a second thread, or a call from inside an objective or a "
                "limit): a solver serves one call at a time; make one solver per thread"
            )
        try:
            return method(self, *args, **kwargs)
        finally:
            self._busy.release()

    return guarded  # type: ignore[return-value]


class IKSolver(abc.ABC):
    """Velocity IK of ``robot`` in ``scene`` (``None``: no obstacles, and the world is the
    robot's base frame, or the world a placed robot stands in) with ``config`` (default
    :class:`~dampath.config.IKConfig`), extra ``limits`` and ``objectives``."""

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
        self._busy = threading.Lock()  # held by the call that runs (``exclusive``)
        self.config = config or IKConfig()
        self.scene = scene
        if scene is not None:  # the robot's base where the scene puts it
            self.robot = robot.placed(scene.base_pose)
        else:  # a placed robot stays where it is; else the world is its base frame
            self.robot = robot if robot.base_pose is not None else robot.placed(np.eye(4))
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
        self.state = TickState(self.robot)
        self.M = weight_matrix(self.robot, self.config.weights)
        payload = scene.payload if scene is not None else None
        for k, objective in enumerate(objectives):
            if not isinstance(objective, Objective):
                raise InputError(f"objectives[{k}] ({objective!r}) has no evaluate(state)")
        builtin = paper_objectives(self.robot, self.config.objective, payload)
        checked = [Checked(objective, self.robot.n) for objective in objectives]
        self.objectives: list[Objective] = [*builtin, *checked]
        task = self.config.task
        self.task = PoseTask(
            self.robot, task.gain, task.max_position_error, task.max_orientation_error
        )
        self.velocity = self._velocity()  # (n,) rad/s or m/s: no answer is faster
        self._speeds = (-self.velocity, self.velocity)
        self.limits = self._limits(list(limits))
        sizes = [len(limit.names) for limit in self.limits]
        self._first_ids = np.concatenate([[1], 1 + np.cumsum(sizes)[:-1]]).astype(int).tolist()
        self._user = {id(limit) for limit in limits}
        self._probe: TickState | None = None
        joints = self.config.joint_limits
        band = self.robot.by_kind(joints.recovery_band_rad, joints.recovery_band_m)
        self.band = np.maximum(band, LIMIT_SLACK)  # (n,) rad or m past a limit a tick takes
        lower, upper = self.robot.limits.lower, self.robot.limits.upper
        self._taken = (lower - self.band, upper + self.band)
        self._inside = (lower - LIMIT_SLACK, upper + LIMIT_SLACK)
        self._prepare()

    @abc.abstractmethod
    def _prepare(self) -> None:
        """What a method sets up beyond the shared parts (its backend, its carried state)."""

    @exclusive
    def reset(self, working_set: Iterable[int] = ()) -> None:
        """Start the next tick from the rows ``working_set`` (ids), forgetting what the
        method carried: the working-set method's W(k-1) (START's W(0) for a run), the QP's
        warm start (DAQP's first working set). A run starts with it, so that its ticks do
        not depend on what the solver did before. Every id must be one of this solver's
        rows (:meth:`row_name`), else InputError and nothing changes."""
        ids = frozenset(row_ids(working_set))
        for i in sorted(ids):
            self._name(i, "working_set")  # InputError for an id that is no row
        self._reset(ids)

    def row_name(self, row: int) -> str:
        """The name of the row of id ``row`` (``joint4/max``, ``link3/bowl~2``), or
        InputError when this solver has no such row: ids 1.. of the fixed rows (joint,
        velocity and user limits), then the distance rows, rank by rank, up to the most
        collision pairs a monitored pair has."""
        return self._name(row_id(row, "row"), "row")

    def _name(self, row: int, what: str) -> str:
        """:meth:`row_name` of the int ``row``; its error names ``what``."""
        for first, limit in zip(self._first_ids, self.limits, strict=True):
            local = row - first
            if isinstance(limit, DistanceLimits):
                if 0 <= local < len(limit.names) * self._ranks:
                    return limit.row_name(local)
            elif 0 <= local < len(limit.names):
                return limit.names[local]
        last = self._first_ids[-1] + len(self.limits[-1].names) - 1
        if self.engine is not None:
            last = self._first_ids[-1] + len(self.engine.names) * self._ranks - 1
        raise InputError(f"{what}: no row of id {row}; ids are 1..{last}")

    @property
    def _ranks(self) -> int:
        """The most contacts one monitored pair can have: its collision pairs."""
        group = self.engine.pairs.group if self.engine is not None else np.zeros(0, int)
        return int(np.bincount(group).max(initial=1)) if group.size else 1

    @abc.abstractmethod
    def _reset(self, working_set: frozenset[int]) -> None:
        """Set the carried state for the next tick."""

    def _velocity(self) -> np.ndarray:
        """The velocity limits (n,), rad/s or m/s: the robot's, or the configuration's
        where lower; a configured value above the robot's is a ConfigError."""
        robot, given = self.robot, self.config.joint_limits.velocity
        if given is None:
            return robot.velocity_limits.copy()
        if len(given) != robot.n:
            raise ConfigError(
                f"field 'joint_limits.velocity' must hold {robot.n} values, got {list(given)}"
            )
        velocity = np.array(given, dtype=float)
        above = np.flatnonzero(velocity > robot.velocity_limits)
        if above.size:
            k = int(above[0])
            unit = robot.unit(k) + "/s"
            raise ConfigError(
                f"field 'joint_limits.velocity[{k}]': {velocity[k]:g} {unit} is above "
                f"{robot.joint_names[k]}'s limit {robot.velocity_limits[k]:g} {unit} (the "
                "robot model's): a file may lower a velocity limit, never raise it"
            )
        return velocity

    def _limits(self, user: list[Limit]) -> list[Limit]:
        """Joint limits, velocity limits, the user's, distance rows; names unique."""
        cfg = self.config.joint_limits
        margin = self.robot.by_kind(cfg.margin_rad, cfg.margin_m)
        narrow = np.flatnonzero(self.robot.limits.upper - self.robot.limits.lower <= 2 * margin)
        if narrow.size:
            k = int(narrow[0])
            field = "margin_m" if self.robot.is_prismatic[k] else "margin_rad"
            raise ConfigError(
                f"field 'joint_limits.{field}' {margin[k]:g}: twice it leaves "
                f"{self.robot.joint_names[k]} no range inside its limits "
                f"[{self.robot.limits.lower[k]:g}, {self.robot.limits.upper[k]:g}]"
            )
        joints = JointLimits(self.robot, cfg.gain, self.velocity, cfg.recovery_speed, margin)
        limits: list[Limit] = [joints, VelocityLimits(self.robot, self.velocity)]
        for k, limit in enumerate(user):
            if not isinstance(limit, Limit):
                raise InputError(f"limits[{k}] ({limit!r}) needs names and rows(state, dt)")
        limits += user
        if self.engine is not None:
            dist = self.config.distances
            limits.append(
                DistanceLimits(
                    self.engine.names,
                    dist.safety_distance,
                    dist.gain,
                    self.velocity,
                    cfg.recovery_speed,
                )
            )
        names = [name for limit in limits for name in limit.names]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise InputError(f"row names must be unique across limits, repeated: {repeated}")
        return limits

    def check_q(self, q: object) -> np.ndarray:
        """``q`` as a configuration this solver takes: shape (n,), real and finite (rad and
        m, any layout), and within the joint limits widened by the recovery band
        (``band``, rad or m: ``joint_limits.recovery_band_rad`` and ``_m``), else
        InputError naming the joint."""
        q = self.robot.check_q(q)
        if kernels.inside(q, *self._taken):
            return q
        lower, upper = self.robot.limits.lower, self.robot.limits.upper
        excess = np.maximum(lower - q, q - upper)
        k = int(np.argmax(excess - self.band))
        unit = self.robot.unit(k)
        raise InputError(
            f"q: {self.robot.joint_names[k]} = {q[k]:.6g} {unit} is {excess[k]:.3g} {unit} "
            f"outside its limits [{lower[k]:.6g}, {upper[k]:.6g}], beyond the recovery band "
            f"{self.band[k]:g} {unit} (joint_limits.recovery_band_{unit})"
        )

    @exclusive
    def build(self, q: object, xdot_d: object, dt: object, target: object = None) -> TickProblem:
        """The problem at ``q`` (n,; rad and m, within the joint limits or the recovery band
        past them) for desired twist ``xdot_d`` (6,; each component at most ``MAX_TWIST``
        m/s or rad/s), period ``dt`` (s, in [``MIN_PERIOD``, ``MAX_PERIOD``]) and optional
        desired pose ``target`` (4x4, world frame: :meth:`fk`; within
        ``task.max_position_error`` and ``max_orientation_error`` of the tool)."""
        return self._build(q, xdot_d, dt, target)

    def _build(self, q: object, xdot_d: object, dt: object, target: object) -> TickProblem:
        xdot_d = as_twist(xdot_d)
        dt = as_period(dt)
        target = None if target is None else check_target(target)
        q = self.check_q(q)
        recovering = not kernels.inside(q, *self._inside)
        state = self._measured(q)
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
            recovering,
        )
        if not kernels.finite(problem.c, rows.G, rows.h):
            raise NumericalError(
                f"the tick at q = {state.q.tolist()} has a non-finite gradient or row"
            )
        return problem

    def _measured(self, q: np.ndarray) -> TickState:
        """The tick's state at ``q``: its kinematics pass, then its distances (the engine
        reads the state); either failing leaves the state at no configuration."""
        state = self.state.update(q)
        if self.engine is not None:
            start = time.perf_counter()
            try:
                state.distances = self.engine.measure(state)
            except BaseException:
                state.forget()
                raise
            state.timings["distances"] = time.perf_counter() - start
        return state

    def _rows(self, limit: Limit, state: TickState, dt: float) -> Rows:
        """A limit's rows (local ids); a user limit's rows are checked and copied into
        dampath's layout."""
        rows = limit.rows(state, dt)
        if id(limit) in self._user:
            return check_rows(limit, rows, self.robot.n)
        return rows

    @exclusive
    def solve(self, problem: TickProblem) -> StepResult:
        """The tick's answer to ``problem``, as :meth:`build` made it or changed since
        (checked again: :meth:`TickProblem.checked`); ``timings`` gain ``solve`` and
        ``total``."""
        if not isinstance(problem, TickProblem):
            raise InputError(f"solve takes a TickProblem, got {type(problem).__name__}")
        return self._answer(problem.checked(self.robot.n))

    def _answer(self, problem: TickProblem) -> StepResult:
        """The method's answer, its status ``recovering`` where the problem is a recovery,
        and no joint faster than its velocity limit: an answer past one by a backend's
        tolerance is put back on it (a non-finite one is ``infeasible``, qdot = 0)."""
        start = time.perf_counter()
        result = self._solve(problem)
        if problem.recovering and result.status in (StepStatus.SOLVED, StepStatus.TASK_RELAXED):
            result.status = StepStatus.RECOVERING
        if not kernels.inside(result.qdot, *self._speeds):
            if np.isfinite(result.qdot).all():
                result.qdot = np.clip(result.qdot, *self._speeds)
            else:  # never from a checked problem: the guard behind the checks
                result.qdot = np.zeros_like(result.qdot)
                result.status = StepStatus.INFEASIBLE
        result.timings["solve"] = time.perf_counter() - start
        result.timings["total"] = sum(result.timings.values())
        return result

    @abc.abstractmethod
    def _solve(self, problem: TickProblem) -> StepResult:
        """The method itself."""

    @exclusive
    def step(self, q: object, xdot_d: object, dt: object, target: object = None) -> StepResult:
        """One tick: :meth:`build`, then :meth:`solve`."""
        return self._answer(self._build(q, xdot_d, dt, target))

    def fk(self, q: object) -> np.ndarray:
        """4x4 pose of the tool at ``q`` in the world frame: the frame of ``target``
        (``robot.fk_base`` is in the robot's base frame)."""
        return self.robot.fk(q)

    def jacobian(self, q: object) -> np.ndarray:
        """The tool's Jacobian (6, n) at ``q``, world-aligned at the tool origin, rows
        [linear (m/s); angular (rad/s)]: the task's J."""
        return self.robot.jacobian(q)

    @exclusive
    def objective(self, q: object) -> float:
        """H(q), the sum of the objectives."""
        return total(self.objectives, self._kinematics(q))[0]

    @exclusive
    def gradient(self, q: object) -> np.ndarray:
        """grad H(q), shape (n,), analytic."""
        return total(self.objectives, self._kinematics(q))[1]

    @exclusive
    def distances(self, q: object) -> DistanceReport | None:
        """The distance report at ``q`` (None without a scene); ``q`` as a tick takes it
        (:meth:`check_q`)."""
        q = self.check_q(q)
        return None if self.engine is None else self.engine.compute(q)

    def _kinematics(self, q: object) -> TickState:
        """A state at ``q`` without distances, apart from the tick's own."""
        if self._probe is None:
            self._probe = TickState(self.robot)
        return self._probe.update(self.check_q(q))


def check_rows(limit: Limit, rows: Rows, n: int) -> Rows:
    """A user limit's rows with consistent shapes, real numbers only and ids within its
    names, as plain float64 and int64 arrays (any layout is taken and copied), or
    InputError naming the limit."""
    what = type(limit).__name__
    if not isinstance(rows, Rows):
        raise InputError(f"{what}.rows must return Rows, got {type(rows).__name__}")
    count = len(rows.names)
    G = as_array(f"{what}.rows: G", rows.G, np.shape(rows.G))
    h, value, gain = (
        as_array(f"{what}.rows: {name}", getattr(rows, name), np.shape(getattr(rows, name)))
        for name in ("h", "value", "gain")
    )
    ids = np.asarray(rows.ids)
    shapes = [G.shape, h.shape, ids.shape, value.shape, gain.shape]
    want = [(count, n), (count,), (count,), (count,), (count,)]
    if shapes != want or len(rows.family) != count:
        raise InputError(f"{what}.rows: G, h, ids, value, gain have shapes {shapes}, want {want}")
    if ids.dtype.kind not in "iu":
        raise InputError(f"{what}.rows: ids must be integers, got {ids.dtype}")
    ids = np.array(ids, dtype=np.int64, order="C")
    if count and (ids.min() < 0 or ids.max() >= len(limit.names)):
        raise InputError(f"{what}.rows: ids {ids.tolist()} outside 0..{len(limit.names) - 1}")
    return Rows(ids, tuple(rows.names), G, h, value, gain, tuple(rows.family))
