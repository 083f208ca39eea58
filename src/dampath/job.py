"""A job: a sequence of stages run one after the other by the same robot, as a crew runs an
installation: take a segment at the manway, carry it, seat it, release it, return.

Every stage has its own scene: the plant, what the tool holds (``holds``, a segment or
nothing) and the segments seated so far (``seated``), each a fixed part ``seated_<name>``,
checked against every robot body, the gripper's too (a plate just let go of or about to be
taken is 5 mm off the gripper's box: ``docs/robot.md``, "The gripper"). A stage may lower
the safety distance d_s (``safety_distance``, m: the last centimetres into a seat whose gap
is smaller than d_s). A stage moves the tool
along a ``path`` of waypoints (:class:`~dampath.path.ToolPath`, times from the stage's
start), or makes a ``transfer`` to a configuration: a joint-space path planned around the
obstacles (:mod:`dampath.planner`) that the tick follows, the tool on its forward
kinematics and the self-motion pulled to it by a :class:`~dampath.objective.Posture` term.

Each stage is run as a :class:`~dampath.scenario.Scenario` (``simulate``); START (section
3.3) runs at the first stage's start, and every later stage starts from where the last one
ended, its W(0) the QP's active set there (row ids change with the scene).

Its size (over 400 lines): the job file's schema and its checks, and the stage's scene
and settings built from them as the job runs, are one unit.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path
from typing import Annotated, Any

import coal
import numpy as np
import pinocchio as pin
import pydantic

from dampath import kernels
from dampath.checks import Verdict, judge
from dampath.compare import divergence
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
from dampath.distances import convex_shape, payload_clearance
from dampath.distances.engine import check_robot_in
from dampath.errors import ConfigError, ScenarioError
from dampath.methods import METHODS
from dampath.objective import Posture
from dampath.path import Edge, JointPath, MotionLimits, ToolPath
from dampath.planner import Planner
from dampath.robots import UrdfRobot, load_robot
from dampath.robots.robot import Robot
from dampath.scenario import (
    MAX_TICKS,
    Scenario,
    ScenarioConfig,
    StartConfig,
    TolerancesConfig,
    WaypointConfig,
    check_held,
    check_ticks,
    check_times,
    check_workspace,
)
from dampath.scene import Part, Payload, PayloadConfig, Scene, Solid, pose_from_xyz_rpy
from dampath.scenes import load_scene
from dampath.simulate import Run, no_progress, simulate
from dampath.solver import IKSolver
from dampath.start import StartReport, check_start, optimal_start

Name = Annotated[str, pydantic.Field(min_length=1, max_length=64)]


class SegmentConfig(Model):
    """A piece the job handles: ``payload`` a payload file (relative to the job file), and
    where its frame sits when seated: ``xyz`` (m) and ``rpy`` (rad) in the scene's frame
    ``frame``."""

    payload: str
    frame: str = "world"
    xyz: Vector3
    rpy: Angles3 = (0.0, 0.0, 0.0)


class TransferConfig(Model):
    """How transfers are planned and followed. Each edge is rest to rest and time-optimal
    (``path.Edge``) under: ``velocity_scale`` (in (0, 1]) times each joint's velocity limit,
    ``acceleration`` (in (0, 20]) and ``jerk`` (in (0, 200]), the same number for every
    joint in its unit (rad/s^2 and rad/s^3; m/s^2 and m/s^3 for the platform); a posture
    term of ``weight`` (units of H per rad^2, in (0, 1000]); free configurations keep d_s +
    ``margin`` (m, in [0, 0.1]) and stay ``revolute_margin`` (rad, in [0, 0.5]) and
    ``prismatic_margin`` (m, in [0, 0.1]) inside the joint limits where the transfer's ends
    do (default 0: the shipped jobs' taught ends ride the limits, docs/plants.md), or the
    IK file's ``joint_limits.margin_rad`` and ``margin_m`` where those are wider; the
    planner's random ``seed`` and its budget of configuration ``checks`` per transfer."""

    velocity_scale: bounded(0.0, 1.0, open_low=True) = 0.5
    acceleration: bounded(0.0, 20.0, open_low=True) = 1.0
    jerk: bounded(0.0, 200.0, open_low=True) = 5.0
    weight: bounded(0.0, 1000.0, open_low=True) = 10.0
    margin: bounded(0.0, 0.1) = 0.01
    revolute_margin: bounded(0.0, 0.5) = 0.0
    prismatic_margin: bounded(0.0, 0.1) = 0.0
    seed: Annotated[int, pydantic.Field(ge=0)] = 0
    checks: Annotated[int, pydantic.Field(ge=1000, le=10_000_000)] = 500_000


class StageConfig(Model):
    """One stage: its ``name``, the ``segment`` it works on (for the summary), what the
    tool ``holds``, the segments ``seated``, an optional ``safety_distance`` (m, in
    [0, 1]); and either a ``path`` (at least two tool waypoints, the first at time 0) or a
    ``transfer`` (a configuration, m and rad), with optionally its ``via`` configurations
    (a path planned before, ``dampath plan``'s: the transfer then follows them instead of
    planning its own)."""

    name: Name
    segment: Name
    holds: str | None = None
    seated: tuple[str, ...] = ()
    safety_distance: bounded(0.0, 1.0) | None = None
    path: Annotated[tuple[WaypointConfig, ...], pydantic.Field(min_length=2)] | None = None
    transfer: tuple[bounded(-1000.0, 1000.0), ...] | None = None
    via: (
        Annotated[tuple[tuple[bounded(-1000.0, 1000.0), ...], ...], pydantic.Field(max_length=1000)]
        | None
    ) = None

    @pydantic.model_validator(mode="after")
    def _consistent(self) -> StageConfig:
        if (self.path is None) == (self.transfer is None):
            raise ValueError(f"stage {self.name!r}: give a path or a transfer, not both")
        if self.via is not None and self.transfer is None:
            raise ValueError(f"stage {self.name!r}: via is a transfer's, and it has none")
        if self.via is not None and any(len(v) != len(self.transfer) for v in self.via):
            raise ValueError(
                f"stage {self.name!r}: every via needs {len(self.transfer)} values, as transfer"
            )
        if self.holds is not None and self.holds in self.seated:
            raise ValueError(f"stage {self.name!r}: {self.holds!r} is held and seated")
        if self.path is not None:
            check_times(self.path)
        return self


class JobConfig(Model):
    """A job file: ``robot``, ``scene`` and ``ik`` as in a scenario file, the control rate
    ``rate_hz`` (Hz, in [1, 10000]), START's settings at the first stage, the ``segments``
    by name, the ``stages`` in order, the ``tolerances`` of the tool's path and the
    ``transfer`` settings."""

    robot: str | UrdfRobot
    scene: str
    ik: str
    rate_hz: bounded(1.0, 10_000.0) = 1000.0
    start: StartConfig
    segments: dict[Name, SegmentConfig] = {}
    stages: Annotated[tuple[StageConfig, ...], pydantic.Field(min_length=1, max_length=1000)]
    tolerances: TolerancesConfig = TolerancesConfig()
    transfer: TransferConfig = TransferConfig()

    @pydantic.model_validator(mode="after")
    def _known_segments(self) -> JobConfig:
        names: dict[str, int] = {}
        for k, stage in enumerate(self.stages):
            for name in (stage.segment, stage.holds, *stage.seated):
                if name is not None and name not in self.segments:
                    known = ", ".join(self.segments) or "none"
                    raise ValueError(f"stages[{k}]: unknown segment {name!r} (known: {known})")
            if stage.name in names:
                raise ValueError(
                    f"stages[{k}]: name {stage.name!r} is already stages[{names[stage.name]}]'s"
                )
            names[stage.name] = k
            if stage.path is not None:
                try:
                    check_ticks(stage.path[-1].time, self.rate_hz)
                except ValueError as exc:
                    raise ValueError(f"stages[{k}] ({stage.name}): {exc}") from None
        return self


@dataclass(frozen=True)
class Resume:
    """Where a stage after the first starts: q (n,) and its W(0) (row ids)."""

    q: np.ndarray
    working_set: tuple[int, ...]


@dataclass
class StageRun:
    """A stage's runs (one per method) and their verdicts (``judge``), in the same order."""

    index: int
    config: StageConfig
    scenario: Scenario | None
    runs: list[Run]
    verdicts: list[Verdict]


class Job:
    """A loaded job: its configuration, robot, plant scene, IK settings, the payloads of
    its segments, their ``seats`` (4x4, world) and seated solids; transfers are planned
    once, on first use."""

    def __init__(
        self,
        config: JobConfig,
        source: Path,
        *,
        robot: Robot | None = None,
        plant: Scene | None = None,
        ik: IKConfig | None = None,
        payloads: dict[str, Payload] | None = None,
    ) -> None:
        """The job of ``config`` read from ``source``; ``robot``, ``plant``, ``ik`` and
        ``payloads`` (by segment), when given, stand for what its files name (a planner's
        candidate job, made in memory; every check still runs)."""
        self.config, self.source = config, source
        self.robot = robot or load_robot(config.robot, source.parent)
        self.robot.check_within_limits(config.start.seed, f"{source}: field 'start.seed'")
        self.plant = plant or load_scene(source.parent / config.scene)
        self.ik = ik or load(IKConfig, source.parent / config.ik)
        given = payloads or {}
        self.payloads = {
            name: given[name]
            if name in given
            else load(PayloadConfig, source.parent / s.payload).to_payload()
            for name, s in config.segments.items()
        }
        self.seats = {
            name: self.plant.frame(s.frame) @ pose_from_xyz_rpy(s.xyz, s.rpy)
            for name, s in config.segments.items()
        }
        self.seated = {name: self.payloads[name].solid(pose) for name, pose in self.seats.items()}
        self.placed = self.robot.placed(self.plant.base_pose)
        self._plans: dict[int, list[np.ndarray]] = {}
        check_robot_in(self.robot, self.plant, str(source))
        for name, payload in self.payloads.items():
            check_held(self.robot, payload, config.start.seed, f"{source}: segments.{name}")
        self._check_seats()
        for k, stage in enumerate(config.stages):
            if stage.transfer is not None:
                self.robot.check_within_limits(stage.transfer, f"{source}: stages[{k}].transfer")
                for i, via in enumerate(stage.via or ()):
                    self.robot.check_within_limits(via, f"{source}: stages[{k}].via[{i}]")
        if any(stage.transfer is not None for stage in config.stages):
            self._check_transfer_speed()

    def _check_seats(self) -> None:
        """Every seated segment clear of the plant, and of every segment seated with it in
        a stage; else a ConfigError naming the pair and the depth (m)."""
        for name, payload in self.payloads.items():
            placed = dataclasses.replace(self.plant, payload=payload)
            part, distance = payload_clearance(
                placed, self.seats[name] @ pin.SE3(payload.placement).inverse().homogeneous
            )
            if distance < 0.0:
                raise ConfigError(
                    f"{self.source}: segments.{name} seated is {-distance:.4f} m deep in the "
                    f"plant's {part} ({name}/{part})"
                )
        together = {
            tuple(sorted(pair)) for s in self.config.stages for pair in combinations(s.seated, 2)
        }
        for a, b in sorted(together):
            distance = solid_distance(self.seated[a], self.seated[b])
            if distance < 0.0:
                raise ConfigError(
                    f"{self.source}: segments {a} and {b} seated together overlap by "
                    f"{-distance:.4f} m ({a}/{b})"
                )

    def motion_limits(self) -> MotionLimits:
        """The transfers' limits (``transfer``'s, with the robot's velocity limits)."""
        transfer, n = self.config.transfer, self.robot.n
        return MotionLimits(
            transfer.velocity_scale * self.robot.velocity_limits,
            np.full(n, transfer.acceleration),
            np.full(n, transfer.jerk),
        )

    def _check_transfer_speed(self) -> None:
        """The transfer's limits must let a move across each joint's whole range fit a run
        (``MAX_TICKS`` at the job's rate); else a ConfigError naming the joint."""
        ranges = self.robot.limits.upper - self.robot.limits.lower
        limits, rate = self.motion_limits(), self.config.rate_hz
        for j in range(ranges.size):
            step = np.zeros(ranges.size)
            step[j] = ranges[j]
            seconds = Edge(np.zeros(ranges.size), step, limits).duration
            if seconds * rate > MAX_TICKS:
                raise ConfigError(
                    f"{self.source}: field 'transfer.velocity_scale' "
                    f"{self.config.transfer.velocity_scale:g}: a transfer across "
                    f"{self.robot.joint_names[j]}'s range ({ranges[j]:.3g}) would take "
                    f"{seconds:.0f} s, more than a run's {MAX_TICKS} ticks at {rate:g} Hz"
                )

    def digest(self) -> str:
        """A fingerprint of what a job's run is drawn from (``summary.json``'s
        ``job_digest``): the plant's geometry, the robot, the stages and the segments
        (their solids, grips and seats)."""
        digest = hashlib.sha256(self.plant.digest().encode())
        limits = [self.robot.limits.lower.tolist(), self.robot.limits.upper.tolist()]
        digest.update(
            json.dumps([self.robot.name, limits, self.config.model_dump(mode="json")]).encode()
        )
        for name, payload in self.payloads.items():
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(payload.solid().vertices).tobytes())
            digest.update(np.ascontiguousarray(payload.placement).tobytes())
        return digest.hexdigest()[:16]

    @classmethod
    def from_yaml(cls, path: str | Path) -> Job:
        path = as_path(path)
        return cls(validate(JobConfig, read_yaml(path), str(path)), path)

    def scene(self, stage: StageConfig) -> Scene:
        """The plant with the stage's seated segments and payload."""
        parts = tuple(Part(f"seated_{name}", (self.seated[name],)) for name in stage.seated)
        payload: Payload | None = None if stage.holds is None else self.payloads[stage.holds]
        return dataclasses.replace(self.plant, parts=(*self.plant.parts, *parts), payload=payload)

    def ik_config(self, stage: StageConfig) -> IKConfig:
        if stage.safety_distance is None:
            return self.ik
        distances = self.ik.distances.model_copy(update={"safety_distance": stage.safety_distance})
        return self.ik.model_copy(update={"distances": distances})

    def scenario(self, k: int, q: np.ndarray) -> tuple[Scenario, list[Posture]]:
        """Stage ``k`` as a scenario from configuration ``q``, and its extra objectives."""
        stage, config = self.config.stages[k], self.config
        scene, ik = self.scene(stage), self.ik_config(stage)
        objectives: list[Posture] = []
        if stage.path is not None:
            poses = [scene.frame(w.frame) @ pose_from_xyz_rpy(w.xyz, w.rpy) for w in stage.path]
            try:
                check_workspace(scene, poses)
            except ConfigError as exc:
                raise ConfigError(f"stages[{k}] ({stage.name}): {exc}") from None
            path: Any = ToolPath(poses, [w.time for w in stage.path])
            waypoints = stage.path
        else:
            vias = [q, *self._plan(k, q, scene, ik)[1:]]
            objectives = [Posture(config.transfer.weight, q)]
            dt = 1.0 / config.rate_hz
            path = JointPath(self.placed, vias, self.motion_limits(), objectives[0], dt)
            try:
                check_ticks(path.duration, config.rate_hz)
            except ValueError as exc:
                raise ConfigError(
                    f"stages[{k}] ({stage.name}): the planned transfer ({len(vias) - 1} "
                    f"edges) is too long at transfer.velocity_scale "
                    f"{config.transfer.velocity_scale:g}: {exc}"
                ) from None
            waypoints = _ends(path)
        return self._scenario(scene, ik, path, waypoints, f"stages[{k}]"), objectives

    def plant_scenario(self, path: ToolPath) -> Scenario:
        """The plant alone (no payload, no seated segment) along ``path``, with the job's
        IK settings: what pictures of the whole job are drawn in (however long the job:
        this scenario is never run)."""
        return self._scenario(self.plant, self.ik, path, _ends(path), None)

    def _scenario(
        self, scene: Scene, ik: IKConfig, path: Any, waypoints: tuple, where: str | None
    ) -> Scenario:
        """A stage (``where``) as a scenario, validated; or, ``where`` None, the scenario a
        job's pictures are drawn in, made of validated fields as they are."""
        config = self.config
        fields = {"robot": config.robot, "scene": config.scene, "ik": config.ik}
        fields |= {"rate_hz": config.rate_hz, "start": config.start, "path": waypoints}
        fields["tolerances"] = config.tolerances
        if where is None:
            scenario_config = ScenarioConfig.model_construct(**fields)
        else:
            scenario_config = validate(ScenarioConfig, fields, f"{self.source}: {where}")
        return Scenario(scenario_config, self.robot, scene, ik, path, self.source)

    def planned(self, k: int) -> list[np.ndarray] | None:
        """Stage ``k``'s transfer as it was planned or given (configurations, from where it
        started to its goal), once its scenario was made; else None."""
        return self._plans.get(k)

    def _plan(self, k: int, q: np.ndarray, scene: Scene, ik: IKConfig) -> list[np.ndarray]:
        """Stage ``k``'s transfer from ``q``: its ``via`` configurations where it has them,
        else planned on first use; kept."""
        stage = self.config.stages[k]
        if k not in self._plans and stage.via is not None:
            vias = [np.array(v, dtype=float) for v in stage.via]
            self._plans[k] = [q, *vias, np.array(stage.transfer, dtype=float)]
        if k not in self._plans:
            transfer = self.config.transfer
            keep = ik.distances.safety_distance + transfer.margin  # m, what OMPL's path keeps
            probe = METHODS["qp"](self.robot, scene, _probing(ik, keep))
            tick = ik.joint_limits  # the tick's own margin, where wider: a plan stays outside it
            margin = self.robot.by_kind(
                max(transfer.revolute_margin, tick.margin_rad),
                max(transfer.prismatic_margin, tick.margin_m),
            )
            planner = Planner(
                lambda x: float(probe.distances(x).distance.min()),
                self.robot.limits.lower + margin,
                self.robot.limits.upper - margin,
                keep,
                ik.distances.safety_distance - 1e-6,
                checks=transfer.checks,
            )
            try:
                self._plans[k] = planner.plan(q, np.array(stage.transfer), transfer.seed + k)
            except ScenarioError as exc:
                raise ScenarioError(f"stages[{k}] ({stage.name}): {exc}") from None
        return self._plans[k]


#: m: how far past what a transfer keeps its probe measures pairs exactly (:func:`_probing`).
PROBE_REACH = 0.01


def _probing(ik: IKConfig, keep: float) -> IKConfig:
    """``ik`` with the detection distance a transfer's validity needs, ``keep`` (m, what
    the path keeps) + ``PROBE_REACH``, where that is nearer than the IK file's: OMPL asks
    only whether a configuration keeps ``keep``, and every pair nearer than the
    detection distance is measured exactly, the others reported no nearer than it, so
    the answers are the same, and fewer pairs are measured (a random configuration has
    no coherence to spare a measure)."""
    reach = keep + PROBE_REACH
    if reach >= ik.distances.detection_distance:
        return ik
    distances = ik.distances.model_copy(update={"detection_distance": reach})
    return ik.model_copy(update={"distances": distances})


def _ends(path: Any) -> tuple[WaypointConfig, ...]:
    """A computed path's first and last tool points as waypoints (world), for the
    scenario's configuration; the path itself is what the run follows. Made as they are
    (computed, not read: a file's bounds, such as 3600 s, do not apply; the ticks are
    checked where the path is made)."""
    return tuple(
        WaypointConfig.model_construct(
            time=float(t), frame="world", xyz=tuple(map(float, p[:3, 3])), rpy=(0.0, 0.0, 0.0)
        )
        for t, p in zip((0.0, path.duration), (path.poses[0], path.poses[-1]), strict=True)
    )


def solid_distance(a: Solid, b: Solid) -> float:
    """The signed distance (m) between two convex solids (world): negative when they
    overlap (minus the penetration depth)."""
    identity, request = coal.Transform3s(), coal.DistanceRequest()
    shapes = convex_shape(a), convex_shape(b)
    result = coal.DistanceResult()
    return float(coal.distance(shapes[0], identity, shapes[1], identity, request, result))


Progress = Callable[[str, int], AbstractContextManager[Any]]


def run_job(
    job: Job, methods: list[str], progress: Progress | None = None
) -> tuple[StartReport, list[StageRun]]:
    """START at the first stage, then every stage with each method (the QP shadowed by the
    working-set method when both run), until a stage fails its checks (``judge``): the
    stages run, each with the runs it had. A stage that does not start where the robot is
    (its first waypoint more than the tolerances away) is a ScenarioError."""
    start = job_start(job)
    stages = [StageRun(k, s, None, [], []) for k, s in enumerate(job.config.stages)]
    both = set(methods) == set(METHODS)
    for method in methods:
        begin: StartReport | Resume = start
        for stage in stages:
            scenario, run, verdict = run_stage(
                job, stage.index, begin, method, both and method == "qp", progress
            )
            stage.scenario = scenario
            stage.runs.append(run)
            stage.verdicts.append(verdict)
            if not verdict.ok:
                break  # as a crew stops the job: the later stages are not run
            begin = Resume(run.q[-1], ())
    for stage in stages:
        if both and len(stage.runs) == 2:
            qp, ws = (next(r for r in stage.runs if r.method == m) for m in METHODS)
            assert qp.agreement is not None
            qp.agreement.divergence = divergence(qp.q, ws.q)
    return start, [stage for stage in stages if stage.runs]


def job_start(job: Job) -> StartReport:
    """START (section 3.3) at the first stage's start, from ``start.seed``; checked."""
    first, _ = job.scenario(0, np.array(job.config.start.seed, dtype=float))
    qp0, ws0 = (METHODS[m](job.robot, first.scene, first.ik_config) for m in METHODS)
    start = optimal_start(first, qp0, ws0)
    check_start(start, first)
    return start


def run_stage(
    job: Job,
    k: int,
    begin: StartReport | Resume,
    method: str,
    shadowed: bool = False,
    progress: Progress | None = None,
    halt: bool = False,
    solvers: dict | None = None,
) -> tuple[Scenario, Run, Verdict]:
    """Stage ``k`` run by ``method`` from ``begin`` (START, or where the last stage ended:
    its W(0) is then the QP's active set at its first tick, ``resume``), shadowed by the
    working-set method when ``shadowed``; its scenario, run and verdict. With ``halt``,
    the run ends at its first tick that is not solved (``simulate``). ``solvers``: a cache
    of the solvers of stages without extra objectives, by method, scene and IK settings
    (a run resets its solver first; a planner's many short runs)."""
    scenario, objectives = job.scenario(k, begin.q)
    solver = stage_solver(job.robot, scenario, method, objectives, solvers)
    shadow = None
    if shadowed:
        shadow = METHODS["working-set"](job.robot, scenario.scene, scenario.ik_config)
    name = job.config.stages[k].name
    if not isinstance(begin, StartReport):
        probe = solver if method == "qp" else None
        begin = resume(scenario, probe, begin.q, f"stages[{k}] ({name})")
    prepare(scenario, solver, shadow, begin.q)
    with (progress or no_progress)(f"{method} {name}", scenario.ticks) as bar:
        run = simulate(scenario, solver, begin, shadow, bar.update, halt)
    return scenario, run, judge(run, job.robot, scenario)


def stage_solver(
    robot: Robot,
    scenario: Scenario,
    method: str,
    objectives: list[Posture] | None = None,
    solvers: dict | None = None,
) -> IKSolver:
    """A solver of ``method`` for ``scenario`` with its extra ``objectives``: from the cache
    ``solvers`` (by method, scene and IK settings) when it has no objectives and the cache
    has one, else made (and kept there)."""
    key = (method, scenario.scene.digest(), scenario.ik_config.model_dump_json())
    if solvers is not None and not objectives and key in solvers:
        return solvers[key]
    solver = METHODS[method](robot, scenario.scene, scenario.ik_config, objectives=objectives or [])
    if solvers is not None and not objectives:
        solvers[key] = solver
    return solver


def prepare(scenario: Scenario, solver: IKSolver, shadow: IKSolver | None, q: np.ndarray) -> None:
    """One untimed tick of the stage's solvers at its start, as a controller readies the
    next stage's solver while the robot rests: a fresh solver's first tick measures every
    pair and fills its caches (up to 2.6 ms seen, against 0.1 ms for the next); ``simulate``
    resets what the tick left."""
    twist, pose = scenario.reference(0.0)
    result = solver.step(q, twist, scenario.dt, pose)
    if shadow is not None:
        shadow.solve(result.problem)


def resume(scenario: Scenario, qp: IKSolver | None, q: np.ndarray, where: str) -> Resume:
    """Where a later stage starts: ``q``, which must put the tool on the stage's first
    pose, and the active set of the first tick of ``qp`` (a QP solver of the stage; one is
    made when None) as W(0)."""
    if qp is None:
        qp = METHODS["qp"](scenario.robot, scenario.scene, scenario.ik_config)
    twist, pose = scenario.reference(0.0)
    error = kernels.pose_error(qp.fk(q), pose)
    tol = scenario.config.tolerances
    if np.linalg.norm(error[:3]) > tol.position or np.linalg.norm(error[3:]) > tol.orientation:
        raise ScenarioError(
            f"{where} starts "
            f"{1e3 * np.linalg.norm(error[:3]):.1f} mm and "
            f"{math.degrees(np.linalg.norm(error[3:])):.2f} deg from where the tool is"
        )
    active = qp.step(q, twist, scenario.dt, pose).active
    return Resume(q, tuple(int(i) for i in active))
