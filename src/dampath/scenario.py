"""A scenario: a robot in a scene following a tool path, as a scenario file gives it
(its schema, its checks, :class:`Scenario`). The path is a list of tool waypoints in SE(3),
each given in a named frame of the scene (``world``, ``manway``, ``nozzle``) with a time (s),
followed as a :class:`~dampath.path.ToolPath`. START is :mod:`dampath.start`'s, the runs
:mod:`dampath.simulate`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import pinocchio as pin
import pydantic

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
from dampath.distances import payload_clearance
from dampath.distances.engine import check_robot_in
from dampath.distances.pairs import self_pairs
from dampath.distances.shapes import payload_object
from dampath.errors import ConfigError
from dampath.kept import KeptByIdentity
from dampath.methods import fingerprint, make
from dampath.path import Reference, ToolPath
from dampath.robots import Robot, UrdfRobot, load_robot
from dampath.scene import Payload, Scene, pose_from_xyz_rpy
from dampath.scenes import load_scene
from dampath.solver import IKSolver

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
        """:func:`dampath.methods.fingerprint` of the scenario's robot, scene and IK
        settings."""
        return fingerprint(self.robot, self.scene, self.ik_config)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The path's twist (6,) and pose (4x4) at time ``t`` (s), as :func:`drive` takes
        them."""
        pose, twist = self.path.at(t)
        return twist, pose


def _held_geometry(robot: Robot, payload: Payload) -> tuple[pin.GeometryModel, list[int]]:
    """The robot's geometry with ``payload`` held (last), its collision pairs those of the
    payload and each body no tick watches against it; those bodies."""
    geometry = robot.geometry.copy()
    geometry.addGeometryObject(payload_object(robot, payload))
    held = geometry.ngeoms - 1
    bodies = [geometry.geometryObjects[i] for i in range(geometry.ngeoms)]
    watched = {b for a, b in self_pairs(robot, bodies, held) if a == held}
    unwatched = [b for b in range(held) if b not in watched and bodies[b].parentJoint != 0]
    for b in unwatched:
        geometry.addCollisionPair(pin.CollisionPair(held, b))
    return geometry, unwatched


#: :func:`_held_geometry`, made once per robot and payload while among the last 64 used.
_unwatched = KeptByIdentity(_held_geometry, 64)


def check_held(robot: Robot, payload: Payload, q: object, where: str) -> None:
    """The payload held at the tool must be clear, at configuration ``q``, of every robot
    body that the distance engine does not watch against it: those on the tool frame's
    joint (the gripper: the plate rests off its box, ``docs/robot.md``), those on the joint
    before it, and those it would touch at every configuration
    (:func:`dampath.distances.pairs.self_pairs`). Else a ConfigError naming the pair and the
    depth (m)."""
    q = robot.check_within_limits(q, where)
    geometry, unwatched = _unwatched(robot, payload)
    if not unwatched:
        return
    bodies = geometry.geometryObjects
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


def make_solver(scenario: Scenario, method: str, solver_name: str | None = None) -> IKSolver:
    """The solver of ``method`` for the scenario (:func:`dampath.methods.make`), its QP
    backend overridden when given."""
    return make(scenario.robot, scenario.scene, scenario.ik_config, method, solver_name)
