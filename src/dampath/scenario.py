"""The nozzle-dam scenario: the tool path, the optimal start (START of section 3.3) and the
simulation loop. Result files are written by :mod:`dampath.results`.

The path is a list of tool waypoints in SE(3), each given in a named frame of the scene
(``world``, ``manway``, ``nozzle``) with a time (s). Between two waypoints the tool moves on
a straight line and turns about a fixed axis (``R_a exp(s log(R_a^T R_b))``), both with the
quintic rest-to-rest profile ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``: the tool starts and
ends every segment at rest, so the path starts and ends at rest and its velocity is
continuous.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import pinocchio as pin
import pydantic

from dampath.config import IKConfig, Model, NonNegative, Positive, load, read_yaml, validate
from dampath.distances import payload_clearance
from dampath.errors import ConfigError
from dampath.problem import pose_error
from dampath.qp import VelocityIK
from dampath.result import StepStatus
from dampath.robots import kaerot
from dampath.scene import Scene, pose_from_xyz_rpy
from dampath.working_set import WorkingSetIK

Method = Literal["qp", "working-set"]


class WaypointConfig(Model):
    """A tool pose at ``time`` (s): ``xyz`` (m) and ``rpy`` (rad) in frame ``frame``."""

    time: NonNegative
    frame: Literal["world", "manway", "nozzle"] = "world"
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


class StartConfig(Model):
    """START: from ``seed`` (q near the start pose), a gradient flow on the self-motion at
    the start pose, ``k_h`` (1/s) for ``settle_time`` (s) at step ``dt`` (s), until
    |qdot| < ``tolerance`` (rad/s)."""

    seed: tuple[float, ...]
    k_h: Positive = 10.0
    settle_time: Positive = 15.0
    dt: Positive = 0.01
    tolerance: Positive = 1e-6


class TolerancesConfig(Model):
    """How closely the tool must follow the path: ``position`` (m), ``orientation`` (rad)."""

    position: Positive = 1e-3
    orientation: Positive = math.radians(0.1)


class ScenarioConfig(Model):
    """A scenario file: ``scene`` and ``ik`` name YAML files relative to this one."""

    scene: str
    ik: str
    rate_hz: Positive = 1000.0
    start: StartConfig
    path: Annotated[tuple[WaypointConfig, ...], pydantic.Field(min_length=2)]
    tolerances: TolerancesConfig = TolerancesConfig()

    @pydantic.model_validator(mode="after")
    def _times_increase(self) -> ScenarioConfig:
        times = [w.time for w in self.path]
        if times[0] != 0.0:
            raise ValueError(f"path[0].time must be 0 s, got {times[0]}")
        for k in range(1, len(times)):
            if not times[k] > times[k - 1]:
                raise ValueError(
                    f"path[{k}].time {times[k]} s must be later than path[{k - 1}].time "
                    f"{times[k - 1]} s"
                )
        return self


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
        t = min(max(t, 0.0), self.duration)
        k = min(int(np.searchsorted(self.times, t, side="right")) - 1, len(self.poses) - 2)
        span = self.times[k + 1] - self.times[k]
        tau = (t - self.times[k]) / span
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        ds = 30 * tau**2 * (1 - tau) ** 2 / span
        a, b, phi = self.poses[k], self.poses[k + 1], self._rotvec[k]
        pose = np.eye(4)
        pose[:3, :3] = a[:3, :3] @ pin.exp3(s * phi)
        pose[:3, 3] = a[:3, 3] + s * (b[:3, 3] - a[:3, 3])
        twist = np.concatenate([ds * (b[:3, 3] - a[:3, 3]), ds * (a[:3, :3] @ phi)])
        return pose, twist


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario: its configuration, scene, IK settings and tool path."""

    config: ScenarioConfig
    scene: Scene
    ik_config: IKConfig
    path: ToolPath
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
        path = Path(path)
        config = validate(ScenarioConfig, read_yaml(path), str(path))
        scene = Scene.from_yaml(path.parent / config.scene)
        ik_config = load(IKConfig, path.parent / config.ik)
        poses = [scene.frame(w.frame) @ pose_from_xyz_rpy(w.xyz, w.rpy) for w in config.path]
        check_workspace(scene, poses)
        return cls(config, scene, ik_config, ToolPath(poses, [w.time for w in config.path]), path)


def check_workspace(scene: Scene, poses: list[np.ndarray]) -> None:
    """Every waypoint's tool point must lie in the channel head's free space, and the
    payload held there must not be inside an obstacle."""
    for k, pose in enumerate(poses):
        where = np.array2string(pose[:3, 3], precision=3)
        if not scene.inside(pose[:3, 3]):
            raise ConfigError(f"path[{k}] at {where} m (world) leaves the workspace")
        part, distance = payload_clearance(scene, pose)
        if distance < 0.0:
            raise ConfigError(
                f"path[{k}] at {where} m (world): the {scene.payload.name} would be in "
                f"collision with the {part} ({-distance:.3f} m deep)"
            )


@dataclass(frozen=True)
class StartReport:
    """START: theta(0), W(0) and the optimality conditions there.

    First order (7)-(8): ``position_error`` (m) and ``orientation_error`` (rad) of f = x,
    ``boundary_residual`` max |R_i| over W (r_w = 0), ``projected_gradient`` |Z_w grad H|,
    ``multipliers`` mu_14 of W (>= 0). Second order (10): ``second_order`` the smallest
    eigenvalue of the reduced Hessian. ``clearance`` the smallest distance (m).
    """

    q: np.ndarray
    working_set: tuple[int, ...]
    position_error: float
    orientation_error: float
    boundary_residual: float
    projected_gradient: float
    multipliers: tuple[float, ...]
    second_order: float
    clearance: float
    settled: bool
    ticks: int

    def conditions_hold(self, tolerance: float = 1e-4) -> bool:
        """(7), (8) and (10) at ``tolerance`` (m, rad, and grad H units)."""
        first = max(self.position_error, self.orientation_error, self.boundary_residual)
        return bool(
            first < tolerance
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
    flow = VelocityIK(kaerot(), scenario.scene, _with_k_h(scenario.ik_config, start.k_h))
    q = qp.robot.check_q(start.seed)
    ticks = int(round(start.settle_time / start.dt))
    settled, used = False, ticks
    for tick in range(ticks):
        result = flow.step(q, np.zeros(6), start.dt, target=target)
        q = q + start.dt * result.qdot
        if np.abs(result.qdot).max() < start.tolerance:
            settled, used = True, tick + 1
            break
    problem, _ = qp.builder.build(q, np.zeros(6), scenario.dt, target)
    solved = qp.solve(problem)
    working = problem.rows.ids[solved.active]
    error = pose_error(qp.robot.fk(q), target)
    rows = solved.active
    J_ew = np.vstack([problem.J, problem.rows.G[rows]])
    _, singular, vt = np.linalg.svd(J_ew)
    null = vt[int(np.sum(singular > 1e-10)) :]
    equality = ws.solve(problem, frozenset(int(i) for i in working))
    values = -problem.rows.h[rows] * scenario.dt / _gains(qp, problem.rows.ids[rows])
    return StartReport(
        q=q,
        working_set=tuple(int(i) for i in working),
        position_error=float(np.linalg.norm(error[:3])),
        orientation_error=float(np.linalg.norm(error[3:])),
        boundary_residual=float(np.max(np.abs(values), initial=0.0)),
        projected_gradient=float(np.linalg.norm(null @ problem.grad_H)),
        multipliers=tuple(float(m) for m in equality.mu_14),
        second_order=ws.second_order(q, working),
        clearance=float(problem.distances.distance.min()) if problem.distances else math.inf,
        settled=settled,
        ticks=used,
    )


def _with_k_h(config: IKConfig, k_h: float) -> IKConfig:
    objective = config.objective.model_copy(update={"k_h": k_h})
    return config.model_copy(update={"objective": objective})


def _gains(ik: VelocityIK, ids: np.ndarray) -> np.ndarray:
    """The gain gamma of each row id: joint limits (ids 1..2n) or distances."""
    n = ik.robot.n
    limits, distances = ik.config.joint_limits.gain, ik.config.distances.gain
    return np.where(ids <= 2 * n, limits, distances)


@dataclass
class Run:
    """One method's trajectory, tick by tick (T ticks, ``q`` has T + 1 rows).

    ``position_error`` (m) and ``orientation_error`` (rad) of the tool against the path,
    ``clearance`` the smallest distance (m) and ``clearance_by_part`` per scene part (and
    ``robot``), all after each tick, at the new configuration; ``active`` and
    ``multipliers`` the ids and multipliers of each tick; ``tick_time`` (s) per tick.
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
    multipliers: list[tuple[float, ...]]
    status: list[str]
    tick_time: np.ndarray
    agreement: dict[str, np.ndarray] = field(default_factory=dict)


def simulate(
    scenario: Scenario,
    solver: VelocityIK | WorkingSetIK,
    start: StartReport,
    shadow: WorkingSetIK | None = None,
    progress: Callable[[], object] | None = None,
) -> Run:
    """Integrate the path with ``solver`` from theta(0), W(0) (explicit Euler at the
    scenario's rate). With ``shadow``, the working-set method also solves every tick's
    problem from the same state, and their agreement is recorded. ``progress()`` is called
    after every tick."""
    dt, ticks = scenario.dt, scenario.ticks
    parts = [p.name for p in scenario.scene.parts] + ["robot"]
    engine = solver.builder.engine
    if isinstance(solver, WorkingSetIK):
        solver.reset(start.working_set)
    carried = frozenset(start.working_set)
    q = start.q.copy()
    qs, qdots, errors, reports = [q], [], [], []
    active, multipliers, status, tick_time, same, velocity = [], [], [], [], [], []
    for k in range(ticks):
        pose, twist = scenario.path.at(k * dt)
        begin = time.perf_counter()
        result = solver.step(q, twist, dt, target=pose)
        tick_time.append(time.perf_counter() - begin)
        if shadow is not None:
            other = shadow.solve(result.problem, carried)
            carried = other.carried if other.status is StepStatus.SOLVED else carried
            same.append(np.array_equal(np.sort(result.active), np.sort(other.working_set)))
            velocity.append(float(np.abs(result.qdot - other.qdot).max()))
        if k:  # this tick's distances, at q_k, are the check of tick k - 1 (real geometry)
            reports.append(result.problem.distances)
        q = q + dt * result.qdot
        errors.append(pose_error(solver.robot.fk(q), scenario.path.at((k + 1) * dt)[0]))
        qs.append(q)
        qdots.append(result.qdot)
        active.append(tuple(int(i) for i in result.active))
        multipliers.append(tuple(float(m) for m in result.multipliers))
        status.append(str(result.status))
        if progress is not None:
            progress()
    reports.append(engine.compute(q))  # the last tick's check
    by_part = [report.per_part(parts[:-1]) for report in reports]
    errors_array = np.array(errors).reshape(-1, 6)
    return Run(
        method="qp" if isinstance(solver, VelocityIK) else "working-set",
        times=dt * np.arange(1, ticks + 1),
        q=np.array(qs),
        qdot=np.array(qdots).reshape(-1, solver.robot.n),
        position_error=np.linalg.norm(errors_array[:, :3], axis=1),
        orientation_error=np.linalg.norm(errors_array[:, 3:], axis=1),
        clearance=np.array([report.distance.min() for report in reports]),
        clearance_by_part={
            p: np.array([b.get(p, ("", math.inf))[1] for b in by_part]) for p in parts
        },
        active=active,
        multipliers=multipliers,
        status=status,
        tick_time=np.array(tick_time),
        agreement={"same_set": np.array(same), "velocity_difference": np.array(velocity)}
        if shadow is not None
        else {},
    )


def make_solver(
    scenario: Scenario, method: Method, solver_name: str | None
) -> VelocityIK | WorkingSetIK:
    """The solver of ``method`` for the scenario, its QP backend overridden when given."""
    config = scenario.ik_config
    if solver_name is not None:
        solver = config.solver.model_copy(update={"name": solver_name})
        config = config.model_copy(update={"solver": solver})
        config = IKConfig.model_validate(config.model_dump())  # re-validate the name
    cls = VelocityIK if method == "qp" else WorkingSetIK
    return cls(kaerot(), scenario.scene, config)
