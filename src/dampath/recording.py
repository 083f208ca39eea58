"""A finished run read back for pictures: the scenario that made it, and per method the
configuration, the active rows and the smallest clearance at each frame.

Frames are taken by time, never by tick count: frame k shows the run at ``t = k / fps``
(s), ``round(duration * fps)`` frames in all, each the configuration of the tick nearest
its time. A frame's active rows and clearance are those of the tick that reached that
configuration (at ``t = 0``, START's working set and clearance).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dampath.distances import DistanceEngine
from dampath.errors import ScenarioError
from dampath.meshes import Body, Mesh, body_meshes, outward
from dampath.scenario import Scenario, ToolPath


@dataclass(frozen=True)
class Track:
    """One method's run at the frames: ``times`` (F,) s, ``q`` (F, n), ``active`` the names
    of the active rows, ``clearance`` (F,) the smallest distance (m), exact below
    ``detection`` (m) and a lower bound from there on (the distance engine's); the warnings
    drawn: ``warned_parts`` the scene parts with an active distance row, ``warned_joints``
    the (Pinocchio) joint indices at a position limit."""

    method: str
    times: np.ndarray
    q: np.ndarray
    active: list[tuple[str, ...]]
    clearance: np.ndarray
    warned_parts: list[frozenset[str]]
    warned_joints: list[frozenset[int]]
    detection: float


@dataclass(frozen=True)
class View:
    """Where a picture looks from: ``eye`` and ``target`` (m, world), z up; the scene parts
    in ``translucent`` are drawn so that what lies behind them shows (a cut-away)."""

    eye: np.ndarray
    target: np.ndarray
    translucent: tuple[str, ...] = ()


@dataclass(frozen=True)
class Piece:
    """A job's segment at the frames: its ``mesh`` in its own frame, ``poses`` (F, 4, 4,
    world) and whether it is there (``shown``, F: held or seated; not before it is taken or
    after it is handed over)."""

    name: str
    mesh: Mesh
    poses: np.ndarray
    shown: np.ndarray


@dataclass
class Recording:
    """A run folder read back: the scenario, its engine (the geometry drawn) and tracks;
    for a job, its segments (``pieces``), drawn apart from the robot."""

    folder: Path
    scenario: Scenario
    engine: DistanceEngine
    tracks: list[Track]
    fps: float
    pieces: list[Piece] = field(default_factory=list)

    def bodies(self) -> list[Body]:
        """The robot's bodies to draw, links then payload, in the engine's order."""
        payload = self.scenario.scene.payload
        return body_meshes(self.engine.body_objects(), payload.name if payload else None)

    @property
    def view(self) -> View:
        """The scene builder's view when it has one, else 3 m out from the path's centre."""
        builder = self.scenario.scene.builder
        if hasattr(builder, "view"):
            eye, target, translucent = builder.view()
            return View(np.asarray(eye, float), np.asarray(target, float), tuple(translucent))
        target = np.mean([pose[:3, 3] for pose in self.scenario.path.poses], axis=0)
        return View(target + 3.0 * np.array([0.6, -0.7, 0.38]), target)


def load_recording(folder: Path, fps: float = 25.0) -> Recording:
    """The run in ``folder`` (what ``dampath simulate`` wrote) at ``fps`` frames per second.
    A folder without a run, or with a run made in another scene or robot than its scenario
    file now describes, is a :class:`ScenarioError`."""
    if not (isinstance(fps, int | float) and math.isfinite(fps) and 1.0 <= fps <= 120.0):
        raise ScenarioError(f"fps must be a number in [1, 120], got {fps!r}")
    summary = _summary(folder)
    try:
        scenario = Scenario.from_yaml(summary["scenario"])
    except ScenarioError as exc:
        raise ScenarioError(f"{str(folder)!r}: its scenario cannot be read: {exc}") from None
    if (scenario.scene.digest(), scenario.robot.name) != (
        summary["scene_digest"],
        summary["robot"],
    ):
        raise ScenarioError(
            f"{str(folder)!r} was made in another scene or robot than "
            f"{summary['scenario']!r} describes now; simulate it again"
        )
    robot = scenario.robot.placed(scenario.scene.base_pose)
    engine = DistanceEngine(robot, scenario.scene)
    names = _active_names(folder / "trajectory.csv")
    frames = max(1, round(scenario.path.duration * fps))
    times = np.arange(frames) / fps
    start = (tuple(summary["start"]["working_set_names"]), summary["start"]["clearance_m"])
    arrays = np.load(folder / "trajectory.npz")
    tracks = []
    for method in summary["methods"]:
        key = method.replace("-", "_")
        q, clearance = arrays[f"{key}_q"], arrays[f"{key}_clearance"]
        if q.ndim != 2 or q.shape[1] != robot.n or len(clearance) != len(q) - 1:
            raise ScenarioError(
                f"{str(folder)!r}: {method}'s arrays do not fit a {robot.n}-joint run"
            )
        ticks = np.minimum(np.rint(times / scenario.dt).astype(int), len(q) - 1)
        active = [names[method][k - 1] if k else start[0] for k in ticks]
        near = np.array([clearance[k - 1] if k else start[1] for k in ticks], dtype=float)
        tracks.append(_track(method, times, q[ticks], active, near, scenario, robot))
    return Recording(folder, scenario, engine, tracks, float(fps))


def load_job_recording(folder: Path, fps: float = 25.0) -> Recording:
    """The job run in ``folder`` (what ``dampath job`` wrote) at ``fps`` frames per second:
    the plant, the robot per method, and the segments, held or seated as the stages say
    (those of the first method's run)."""
    from dampath.job import Job  # a job is read back only here

    summary = json.loads((folder / "summary.json").read_text())
    job = Job.from_yaml(summary["job"])
    arrays = np.load(folder / "trajectory.npz")
    keys = [method.replace("-", "_") for method in summary["methods"]]
    duration = float(arrays[f"{keys[0]}_time"][-1])
    q = arrays[f"{keys[0]}_q"]
    ends = [job.placed.fk(q[0]), job.placed.fk(q[-1])]
    scenario = job.plant_scenario(ToolPath(ends, [0.0, duration]))
    times = np.arange(max(1, round(duration * fps))) / fps
    tracks, pieces = [], []
    for method, key in zip(summary["methods"], keys, strict=True):
        q, clearance = arrays[f"{key}_q"], arrays[f"{key}_clearance"]
        ticks = np.minimum(np.rint(times * job.config.rate_hz).astype(int), len(q) - 1)
        names = [tuple(str(a).split()) for a in arrays[f"{key}_active"]]
        active = [names[k - 1] if k else () for k in ticks]
        near = np.array([clearance[k - 1] if k else math.inf for k in ticks], dtype=float)
        tracks.append(_track(method, times, q[ticks], active, near, scenario, job.placed))
        if not pieces:
            stages = arrays[f"{key}_stage"][np.maximum(ticks - 1, 0)]
            pieces = _pieces(job, [job.config.stages[int(k)] for k in stages], q[ticks])
    engine = DistanceEngine(job.placed, job.plant)
    return Recording(folder, scenario, engine, tracks, float(fps), pieces)


def _pieces(job: Any, stages: list[Any], q: np.ndarray) -> list[Piece]:
    """Each segment at the frames: on the tool where the frame's stage holds it, at its
    seat where it is seated, not shown otherwise."""
    tool = np.array([job.placed.fk(x) for x in q])
    pieces = []
    for name, payload in job.payloads.items():
        held = np.array([stage.holds == name for stage in stages])
        shown = held | np.array([name in stage.seated for stage in stages])
        poses = np.where(held[:, None, None], tool @ payload.placement, job.seats[name])
        solid = payload.solid()
        pieces.append(Piece(name, Mesh(solid.vertices, outward(solid)), poses, shown))
    return pieces


def _summary(folder: Path) -> dict:
    """summary.json of a run folder, checked to be one."""
    files = [folder / name for name in ("summary.json", "trajectory.npz", "trajectory.csv")]
    if not all(path.is_file() for path in files):
        raise ScenarioError(
            f"{str(folder)!r} holds no run (summary.json, trajectory.npz and trajectory.csv)"
        )
    try:
        summary = json.loads(files[0].read_text())
        for key in ("scenario", "scene_digest", "robot", "methods", "start"):
            summary[key]  # noqa: B018 - a KeyError names the missing field
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ScenarioError(f"{str(files[0])!r} is not a dampath run summary ({exc})") from None
    return summary


def _active_names(path: Path) -> dict[str, list[tuple[str, ...]]]:
    """Per method, the names of the active rows at each tick (from trajectory.csv)."""
    out: dict[str, list[tuple[str, ...]]] = {}
    with open(path, newline="") as handle:
        for row in csv.DictReader(handle):
            out.setdefault(row["method"], []).append(tuple(row["active_names"].split()))
    return out


def _track(method, times, q, active, clearance, scenario, robot) -> Track:
    parts = set(scenario.scene.part_names)
    joints = {name: robot.model.getJointId(name) for name in robot.joint_names}
    warned = [warnings(names, parts, joints) for names in active]
    detection = scenario.ik_config.distances.detection_distance
    return Track(
        method,
        times,
        q,
        active,
        clearance,
        [w[0] for w in warned],
        [w[1] for w in warned],
        detection,
    )


def warnings(
    names: tuple[str, ...], parts: set[str], joints: dict[str, int]
) -> tuple[frozenset[str], frozenset[int]]:
    """From active row names, the scene parts with a distance row (``link3/bowl``,
    ``link3/bowl~2``) and the joints at a position limit (``joint4/max``)."""
    warned_parts, warned_joints = set(), set()
    for name in names:
        first, _, second = name.partition("/")
        if second in ("min", "max") and first in joints:
            warned_joints.add(joints[first])
        elif second.split("~")[0] in parts:
            warned_parts.add(second.split("~")[0])
    return frozenset(warned_parts), frozenset(warned_joints)
