"""A scenario: a robot in a scene following a tool path; the optimal start (START of
section 3.3) and the simulation of one or both methods. Result files are written by
:mod:`dampath.report`.

The path is a list of tool waypoints in SE(3), each given in a named frame of the scene
(``world``, ``manway``, ``nozzle``) with a time (s). Between two waypoints the tool moves on
a straight line and turns about a fixed axis (``R_a exp(s log(R_a^T R_b))``), both with the
quintic rest-to-rest profile ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``: the tool starts and
ends every segment at rest, so the path starts and ends at rest and its velocity is
continuous.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Protocol

import numpy as np
import pinocchio as pin
import pydantic

from dampath import kernels
from dampath.compare import Agreement, TickComparison, divergence, drive
from dampath.config import (
    Angles3,
    IKConfig,
    Model,
    Vector3,
    as_path,
    bounded,
    load,
    read_yaml,
    validate,
)
from dampath.distances import DistanceReport, payload_clearance
from dampath.distances.engine import check_robot_in
from dampath.distances.pairs import self_pairs
from dampath.distances.shapes import payload_object
from dampath.errors import ConfigError, ScenarioError
from dampath.methods import METHODS, make
from dampath.qp import VelocityIK
from dampath.realtime import gc_paused
from dampath.result import StepResult
from dampath.robots import Robot, UrdfRobot, load_robot
from dampath.scene import Payload, Scene, pose_from_xyz_rpy
from dampath.scenes import load_scene
from dampath.solver import IKSolver
from dampath.working_set import WorkingSetIK, solve_equality

#: The most ticks a scenario may ask for (about 17 minutes at 1 kHz).
MAX_TICKS = 1_000_000


class WaypointConfig(Model):
    """A tool pose at ``time`` (s, in [0, 3600]): ``xyz`` (m, |x| <= 1000) and ``rpy``
    (rad, |a| <= 10) in the scene's frame ``frame``."""

    time: bounded(0.0, 3600.0)
    frame: str = "world"
    xyz: Vector3
    rpy: Angles3 = (0.0, 0.0, 0.0)


class StartConfig(Model):
    """START: from ``seed`` (q near the start pose, inside the joint limits), a gradient
    flow on the self-motion at the start pose, ``k_h`` (1/s, in (0, 1000]) for
    ``settle_time`` (s, in (0, 600]) at step ``dt`` (s, in (0, 1]), until |qdot| <
    ``tolerance`` (rad/s, in (0, 1])."""

    seed: tuple[bounded(-1000.0, 1000.0), ...]
    k_h: bounded(0.0, 1000.0, open_low=True) = 10.0
    settle_time: bounded(0.0, 600.0, open_low=True) = 15.0
    dt: bounded(0.0, 1.0, open_low=True) = 0.01
    tolerance: bounded(0.0, 1.0, open_low=True) = 1e-6

    @pydantic.model_validator(mode="after")
    def _enough_steps(self) -> StartConfig:
        if self.settle_time / self.dt > MAX_TICKS:
            raise ValueError(
                f"start: settle_time {self.settle_time} s at dt {self.dt} s is more than "
                f"{MAX_TICKS} steps"
            )
        return self


class TolerancesConfig(Model):
    """How closely the tool must follow the path: ``position`` (m, in (0, 1]),
    ``orientation`` (rad, in (0, pi])."""

    position: bounded(0.0, 1.0, open_low=True) = 1e-3
    orientation: bounded(0.0, math.pi, open_low=True) = math.radians(0.1)


class ScenarioConfig(Model):
    """A scenario file: ``robot`` a built-in name or a URDF (:class:`UrdfRobot`); ``scene``
    and ``ik`` name YAML files relative to this one; ``rate_hz`` the control rate (Hz, in
    [1, 10000]); the path lasts at least one tick and at most ``MAX_TICKS``."""

    robot: str | UrdfRobot
    scene: str
    ik: str
    rate_hz: bounded(1.0, 10_000.0) = 1000.0
    start: StartConfig
    path: Annotated[tuple[WaypointConfig, ...], pydantic.Field(min_length=2, max_length=1000)]
    tolerances: TolerancesConfig = TolerancesConfig()

    @pydantic.model_validator(mode="after")
    def _times_increase(self) -> ScenarioConfig:
        check_times(self.path)
        check_ticks(self.path[-1].time, self.rate_hz)
        return self


def check_ticks(duration: float, rate_hz: float) -> int:
    """The ticks of a run of ``duration`` (s) at ``rate_hz`` (Hz): 1 to ``MAX_TICKS``, else
    a ValueError saying so."""
    ticks = round(duration * rate_hz)
    if not 1 <= ticks <= MAX_TICKS:
        raise ValueError(
            f"rate_hz {rate_hz} Hz over the path's {duration:.6g} s gives {ticks} ticks; "
            f"a run takes 1 to {MAX_TICKS}"
        )
    return ticks


def check_times(path: tuple[WaypointConfig, ...]) -> None:
    """A path's times start at 0 s and increase, else a ValueError naming the waypoint."""
    times = [w.time for w in path]
    if times[0] != 0.0:
        raise ValueError(f"path[0].time must be 0 s, got {times[0]}")
    for k in range(1, len(times)):
        if not times[k] > times[k - 1]:
            raise ValueError(
                f"path[{k}].time {times[k]} s must be later than path[{k - 1}].time "
                f"{times[k - 1]} s"
            )


def quintic(times: np.ndarray, t: float) -> tuple[int, float, float]:
    """At time ``t`` (s, clamped to ``times``), the segment ``k`` of ``times`` (increasing,
    s) it falls in, and the rest-to-rest profile s = 10 tau^3 - 15 tau^4 + 6 tau^5 of that
    segment and its rate ds/dt (1/s)."""
    t = min(max(t, float(times[0])), float(times[-1]))
    k = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
    span = times[k + 1] - times[k]
    tau = (t - times[k]) / span
    return k, tau**3 * (10 - 15 * tau + 6 * tau**2), 30 * tau**2 * (1 - tau) ** 2 / span


class ToolPath:
    """Waypoint poses (4x4, world) at ``times`` (s); see the module docstring."""

    def __init__(self, poses: list[np.ndarray], times: list[float]) -> None:
        self.poses = poses
        self.times = np.asarray(times, dtype=float)
        self.duration = float(self.times[-1])
        self._rotvec = [
            pin.log3(a[:3, :3].T @ b[:3, :3]) for a, b in zip(poses[:-1], poses[1:], strict=True)
        ]

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired tool pose (4x4) and twist ``[v; omega]`` (6,) at time ``t`` (s)."""
        k, s, ds = quintic(self.times, t)
        a, b, phi = self.poses[k], self.poses[k + 1], self._rotvec[k]
        pose = np.eye(4)
        pose[:3, :3] = a[:3, :3] @ pin.exp3(s * phi)
        pose[:3, 3] = a[:3, 3] + s * (b[:3, 3] - a[:3, 3])
        twist = np.concatenate([ds * (b[:3, 3] - a[:3, 3]), ds * (a[:3, :3] @ phi)])
        return pose, twist


class Reference(Protocol):
    """What a run follows: ``at(t)`` the tool's pose (4x4, world) and twist (6,) at t (s),
    over ``duration`` (s), from ``poses[0]`` to ``poses[-1]``: a :class:`ToolPath`, or a
    job's joint-space transfer."""

    poses: list[np.ndarray]
    duration: float

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...


class Begin(Protocol):
    """Where a run starts: ``q`` (n,) and W(0) ``working_set`` (row ids)."""

    @property
    def q(self) -> np.ndarray: ...

    @property
    def working_set(self) -> tuple[int, ...]: ...


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario: its configuration, robot, scene, IK settings and tool path."""

    config: ScenarioConfig
    robot: Robot
    scene: Scene
    ik_config: IKConfig
    path: Reference
    source: Path

    @property
    def dt(self) -> float:
        return 1.0 / self.config.rate_hz

    @property
    def ticks(self) -> int:
        return int(round(self.path.duration * self.config.rate_hz))

    @classmethod
    def from_yaml(cls, path: str | Path) -> Scenario:
        """Load and validate a scenario file and the files it names."""
        path = as_path(path)
        config = validate(ScenarioConfig, read_yaml(path), str(path))
        robot = load_robot(config.robot, path.parent)
        robot.check_within_limits(config.start.seed, f"{path}: field 'start.seed'")
        scene = load_scene(path.parent / config.scene)
        if scene.home_q is not None:
            robot.check_within_limits(scene.home_q, f"{config.scene}: field 'robot.home'")
        check_robot_in(robot, scene, str(path))
        if scene.payload is not None:
            check_held(robot, scene.payload, config.start.seed, f"{path}: at start.seed")
        ik_config = load(IKConfig, path.parent / config.ik)
        poses = [scene.frame(w.frame) @ pose_from_xyz_rpy(w.xyz, w.rpy) for w in config.path]
        check_workspace(scene, poses)
        path_ = ToolPath(poses, [w.time for w in config.path])
        return cls(config, robot, scene, ik_config, path_, path)

    def digest(self) -> str:
        """A fingerprint of what a tick depends on: the robot (name and limits), the scene's
        geometry and the IK settings; equal for a server and a client of the same scenario."""
        text = json.dumps(
            [
                self.robot.name,
                self.robot.limits.lower.tolist(),
                self.robot.limits.upper.tolist(),
                self.scene.digest(),
                self.ik_config.model_dump(mode="json"),
            ]
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The path's twist (6,) and pose (4x4) at time ``t`` (s), as :func:`drive` takes
        them."""
        pose, twist = self.path.at(t)
        return twist, pose


def gripper_bodies(robot: Robot) -> frozenset[str]:
    """The names of the collision bodies on the tool frame's joint (what grips)."""
    joint = robot.model.frames[robot.tool_frame_id].parentJoint
    return frozenset(o.name for o in robot.geometry.geometryObjects if o.parentJoint == joint)


def check_held(robot: Robot, payload: Payload, q: object, where: str) -> None:
    """The payload held at the tool must be clear, at configuration ``q``, of every robot
    body that the distance engine does not watch against it (those on the tool frame's
    joint excepted: they grip it): the bodies on the joint before it, and those it would
    touch at every configuration (:func:`dampath.distances.pairs.self_pairs`). Else a
    ConfigError naming the pair and the depth (m)."""
    q = robot.check_within_limits(q, where)
    geometry = robot.geometry.copy()
    geometry.addGeometryObject(payload_object(robot, payload))
    held = geometry.ngeoms - 1
    bodies = [geometry.geometryObjects[i] for i in range(geometry.ngeoms)]
    watched = {b for a, b in self_pairs(robot, bodies, held) if a == held}
    grip = gripper_bodies(robot)
    unwatched = [
        b
        for b in range(held)
        if b not in watched and bodies[b].parentJoint != 0 and bodies[b].name not in grip
    ]
    for b in unwatched:
        geometry.addCollisionPair(pin.CollisionPair(held, b))
    if not unwatched:
        return
    data, geometry_data = robot.model.createData(), pin.GeometryData(geometry)
    pin.computeDistances(robot.model, data, geometry, geometry_data, q)
    depths = [r.min_distance for r in geometry_data.distanceResults]
    k = int(np.argmin(depths))
    if depths[k] < 0.0:
        raise ConfigError(
            f"{where}: the payload {payload.name!r} held at the tool is {-depths[k]:.4f} m "
            f"deep in {bodies[unwatched[k]].name} ({payload.name}/{bodies[unwatched[k]].name}), "
            f"a pair no tick could watch: place it off the arm (payload xyz, rpy)"
        )


def check_workspace(scene: Scene, poses: list[np.ndarray]) -> None:
    """Every waypoint's tool point must lie in the channel head's free space, and the
    payload held there must not be inside an obstacle."""
    for k, pose in enumerate(poses):
        where = np.array2string(pose[:3, 3], precision=3)
        if not scene.inside(pose[:3, 3]):
            raise ConfigError(f"path[{k}] at {where} m (world) leaves the workspace")
        part, distance = payload_clearance(scene, pose)
        if distance < 0.0 and scene.payload is not None:
            raise ConfigError(
                f"path[{k}] at {where} m (world): the {scene.payload.name} would be in "
                f"collision with the {part} ({-distance:.3f} m deep)"
            )


@dataclass(frozen=True)
class StartReport:
    """START: theta(0), W(0) and the optimality conditions there.

    First order (7)-(8): ``position_error`` (m) and ``orientation_error`` (rad) of f = x,
    ``boundary_residual`` max |R_i| over W (r_w = 0), ``projected_gradient`` |Z_w grad H|,
    ``multipliers`` mu_14 of W (>= 0; empty when [J; G_W] is rank deficient, ``regular``
    False). Second order (10): ``second_order`` the smallest eigenvalue of the reduced
    Hessian. ``clearance`` the smallest distance (m).
    """

    q: np.ndarray
    working_set: tuple[int, ...]
    working_names: tuple[str, ...]
    position_error: float
    orientation_error: float
    boundary_residual: float
    projected_gradient: float
    multipliers: tuple[float, ...]
    regular: bool
    second_order: float
    clearance: float
    settled: bool
    ticks: int

    def conditions_hold(self, tolerance: float = 1e-4) -> bool:
        """(7), (8) and (10) at ``tolerance`` (m, rad, and grad H units)."""
        first = max(self.position_error, self.orientation_error, self.boundary_residual)
        return bool(
            self.regular
            and first < tolerance
            and self.projected_gradient < tolerance
            and all(m >= -tolerance for m in self.multipliers)
            and self.second_order > 0.0
        )


def optimal_start(scenario: Scenario, qp: VelocityIK, ws: WorkingSetIK) -> StartReport:
    """START: minimise H on the self-motion at the first waypoint, inside the limits and
    away from obstacles (the QP's own flow with zero twist, a raised k_h and the pose held
    by the task's feedback), then read off W(0) and the conditions (7), (8), (10)."""
    start = scenario.config.start
    target = scenario.path.poses[0]
    flow = VelocityIK(scenario.robot, scenario.scene, _flow_config(scenario.ik_config, start.k_h))
    q = qp.robot.check_q(start.seed)
    ticks = int(round(start.settle_time / start.dt))
    settled, used = False, ticks
    for tick in range(ticks):
        result = flow.step(q, np.zeros(6), start.dt, target=target)
        q = q + start.dt * result.qdot
        if np.abs(result.qdot).max() < start.tolerance:
            settled, used = True, tick + 1
            break
    error = kernels.pose_error(qp.fk(q), target)
    position, orientation = np.linalg.norm(error[:3]), np.linalg.norm(error[3:])
    if qp.task.beyond(position, orientation):
        raise ScenarioError(
            f"start pose not reached from start.seed: error {position:.4f} m, "
            f"{orientation:.4f} rad after START's {used} steps"
        )
    problem = qp.build(q, np.zeros(6), scenario.dt, target)
    solved = qp.solve(problem)
    index = {int(i): k for k, i in enumerate(problem.rows.ids)}
    rows = np.array([index[int(i)] for i in solved.active], dtype=int)
    J_ew = np.vstack([problem.J, problem.rows.G[rows]])
    _, singular, vt = np.linalg.svd(J_ew)
    null = vt[int(np.sum(singular > 1e-10)) :]
    equality = solve_equality(problem, rows)
    return StartReport(
        q=q,
        working_set=tuple(int(i) for i in solved.active),
        working_names=solved.active_names,
        position_error=float(np.linalg.norm(error[:3])),
        orientation_error=float(np.linalg.norm(error[3:])),
        boundary_residual=float(np.max(np.abs(problem.rows.value[rows]), initial=0.0)),
        projected_gradient=float(np.linalg.norm(null @ problem.grad_H)),
        multipliers=() if equality is None else tuple(equality.mu_14.tolist()),
        regular=equality is not None,
        second_order=ws.second_order(q, solved.active),
        clearance=float(problem.distances.distance.min()) if problem.distances else math.inf,
        settled=settled,
        ticks=used,
    )


def check_start(start: StartReport, scenario: Scenario) -> None:
    """The start must be reachable and free of collision, else one clear error."""
    tolerances = scenario.config.tolerances
    if start.clearance < 0.0:
        raise ScenarioError(
            f"start pose in collision: clearance {start.clearance:.4f} m after START"
        )
    if (
        start.position_error > tolerances.position
        or start.orientation_error > tolerances.orientation
    ):
        raise ScenarioError(
            f"start pose not reached from start.seed: error {start.position_error:.4f} m, "
            f"{start.orientation_error:.4f} rad"
        )


def _flow_config(config: IKConfig, k_h: float) -> IKConfig:
    """START's flow: the run's settings with ``k_h``, and a target as far as the seed's
    tool pose may be from the start pose (the flow pulls the tool there)."""
    objective = config.objective.model_copy(update={"k_h": k_h})
    task = config.task.model_copy(
        update={"max_position_error": 10.0, "max_orientation_error": math.pi}
    )
    return config.model_copy(update={"objective": objective, "task": task})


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

    def __init__(self, scenario: Scenario, solver: IKSolver, progress: Callable[[], object]):
        self.scenario, self.solver, self.progress = scenario, solver, progress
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
    ) -> None:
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
) -> Run:
    """Integrate the path with ``solver`` from theta(0), W(0) (explicit Euler at the
    scenario's rate, :func:`dampath.compare.drive`). With ``shadow`` (the other method),
    it solves every tick's problem too and their agreement is recorded. ``progress()`` is
    called after every tick. The loop runs with the cyclic garbage collector paused
    (:func:`dampath.realtime.gc_paused`)."""
    for method in (solver, shadow):
        if method is not None:
            method.reset(start.working_set)
    recorder = _Recorder(scenario, solver, progress)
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


def make_solver(scenario: Scenario, method: str, solver_name: str | None = None) -> IKSolver:
    """The solver of ``method`` for the scenario (:func:`dampath.methods.make`), its QP
    backend overridden when given."""
    return make(scenario.robot, scenario.scene, scenario.ik_config, method, solver_name)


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
