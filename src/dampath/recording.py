"""A finished run read back for pictures: the scenario that made it, and per method the
configuration, the active rows and the smallest clearance at each frame.

Frames are taken by time, never by tick count: frame k shows the run at ``t = k / fps``
(s), ``round(duration * fps)`` frames in all, each the configuration of the tick nearest
its time. A frame's active rows and clearance are those of the tick that reached that
configuration (at ``t = 0``, START's working set and clearance).

Its size (over 400 lines): two kinds of folder (a run's, a job's), every file of them
checked as it is read; the checks are most of it.
"""

from __future__ import annotations

import csv
import json
import math
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pydantic

from dampath.config import describe
from dampath.distances import DistanceEngine
from dampath.errors import DampathError, ScenarioError, as_positive
from dampath.meshes import Body, Mesh, body_meshes, outward
from dampath.path import ToolPath
from dampath.scenario import Scenario

#: Frames per second of the pictures: at least 1, at most 120.
FPS_RANGE = (1.0, 120.0)
#: The largest summary.json read (bytes), and the most an archive may hold unpacked.
MAX_SUMMARY_BYTES = 50_000_000
MAX_ARCHIVE_BYTES = 2_000_000_000


def check_fps(fps: object, name: str = "fps") -> float:
    """``fps`` as frames per second in ``FPS_RANGE``, or an InputError naming ``name``."""
    return as_positive(name, fps, "frames per second", high=FPS_RANGE[1], low=FPS_RANGE[0])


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
    A folder without a run, a damaged one (summary.json, trajectory.npz or trajectory.csv
    not as dampath writes them, arrays that do not fit the run), or a run made in another
    scene, robot or path than its scenario file now describes is a ScenarioError naming
    the file and what is wrong."""
    fps = check_fps(fps)
    folder = Path(folder)
    files = [folder / name for name in ("summary.json", "trajectory.npz", "trajectory.csv")]
    if not all(path.is_file() for path in files):
        raise ScenarioError(
            f"{str(folder)!r} holds no run (summary.json, trajectory.npz and trajectory.csv)"
        )
    summary = _summary(files[0], RunSummary)
    scenario = _source(folder, Scenario.from_yaml, summary.scenario)
    if (scenario.scene.digest(), scenario.robot.name, scenario.ticks) != (
        summary.scene_digest,
        summary.robot,
        summary.ticks,
    ):
        raise ScenarioError(
            f"{str(folder)!r} was made in another scene or robot, or along another path, than "
            f"{summary.scenario!r} describes now; simulate it again"
        )
    robot = scenario.robot.placed(scenario.scene.base_pose)
    ticks = scenario.ticks
    names = _active_names(files[2], list(summary.methods), ticks)
    arrays = _archive(files[1])
    frames = max(1, round(scenario.path.duration * fps))
    times = np.arange(frames) / fps
    start = (tuple(summary.start.working_set_names), summary.start.clearance)
    tracks = []
    for method in summary.methods:
        key = method.replace("-", "_")
        q = _numbers(files[1], arrays, f"{key}_q", (ticks + 1, robot.n))
        clearance = _numbers(files[1], arrays, f"{key}_clearance", (ticks,), finite=False)
        at = np.minimum(np.rint(times / scenario.dt).astype(int), ticks)
        active = [names[method][k - 1] if k else start[0] for k in at]
        near = np.array([clearance[k - 1] if k else start[1] for k in at], dtype=float)
        tracks.append(_track(method, times, q[at], active, near, scenario, robot))
    engine = DistanceEngine(robot, scenario.scene)
    return Recording(folder, scenario, engine, tracks, float(fps))


def load_job_recording(folder: Path, fps: float = 25.0) -> Recording:
    """The job run in ``folder`` (what ``dampath job`` wrote) at ``fps`` frames per second:
    the plant, the robot per method, and the segments, held or seated as the stages say
    (those of the first method's run). A damaged folder, or one made by another job than
    its job file now describes, is a ScenarioError naming the file and what is wrong."""
    from dampath.job import Job  # a job is read back only here

    fps = check_fps(fps)
    folder = Path(folder)
    files = [folder / name for name in ("summary.json", "trajectory.npz")]
    if not all(path.is_file() for path in files):
        raise ScenarioError(f"{str(folder)!r} holds no job run (summary.json, trajectory.npz)")
    summary = _summary(files[0], JobSummary)
    job = _source(folder, Job.from_yaml, summary.job)
    if job.digest() != summary.job_digest:
        raise ScenarioError(
            f"{str(folder)!r} was made by another job, plant or robot than {summary.job!r} "
            f"describes now; run the job again"
        )
    arrays = _archive(files[1])
    runs = {
        method: _job_arrays(files[1], arrays, method, m.ticks, job)
        for method, m in summary.methods.items()
    }
    first = next(iter(runs.values()))
    duration = float(first["time"][-1])
    ends = [job.placed.fk(first["q"][0]), job.placed.fk(first["q"][-1])]
    scenario = job.plant_scenario(ToolPath(ends, [0.0, duration]))
    times = np.arange(max(1, round(duration * fps))) / fps
    tracks, pieces = [], []
    for method, run in runs.items():
        q, clearance = run["q"], run["clearance"]
        ticks = np.minimum(np.rint(times * job.config.rate_hz).astype(int), len(q) - 1)
        names = [tuple(str(a).split()) for a in run["active"]]
        active = [names[k - 1] if k else () for k in ticks]
        near = np.array([clearance[k - 1] if k else math.inf for k in ticks], dtype=float)
        tracks.append(_track(method, times, q[ticks], active, near, scenario, job.placed))
        if not pieces:
            stages = run["stage"][np.maximum(ticks - 1, 0)]
            pieces = _pieces(job, [job.config.stages[int(k)] for k in stages], q[ticks])
    engine = DistanceEngine(job.placed, job.plant)
    return Recording(folder, scenario, engine, tracks, float(fps), pieces)


def _job_arrays(
    path: Path, arrays: dict[str, np.ndarray], method: str, ticks: int, job: Any
) -> dict[str, np.ndarray]:
    """A method's arrays of a job's trajectory.npz, each checked against ``ticks`` and the
    job: times that increase, finite configurations, stages of the job."""
    key, n = method.replace("-", "_"), job.robot.n
    out = {
        "time": _numbers(path, arrays, f"{key}_time", (ticks,)),
        "q": _numbers(path, arrays, f"{key}_q", (ticks + 1, n)),
        "clearance": _numbers(path, arrays, f"{key}_clearance", (ticks,), finite=False),
        "active": _array(path, arrays, f"{key}_active", (ticks,), "U", "text"),
        "stage": _array(path, arrays, f"{key}_stage", (ticks,), "iu", "whole numbers"),
    }
    if not (out["time"][0] > 0.0 and np.all(np.diff(out["time"]) > 0.0)):
        raise ScenarioError(f"{str(path)!r}: {key}_time does not increase from after 0 s")
    stages = len(job.config.stages)
    if out["stage"].min() < 0 or out["stage"].max() >= stages:
        raise ScenarioError(f"{str(path)!r}: {key}_stage names a stage outside 0..{stages - 1}")
    return out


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


class _Read(pydantic.BaseModel):
    """A part of a file dampath wrote, as it wrote it: strict types, other fields ignored."""

    model_config = pydantic.ConfigDict(extra="ignore", strict=True, frozen=True)


Text = Annotated[str, pydantic.Field(min_length=1, max_length=4096)]
Digest = Annotated[str, pydantic.Field(pattern=r"^[0-9a-f]{16}$")]
Ticks = Annotated[int, pydantic.Field(ge=1)]


class _Figures(_Read):
    ticks: Ticks


class _Start(_Read):
    """START's W(0) by name and its clearance (m): null in the file when not finite, with
    ``clearance_m_note`` ``+inf`` (no pair in reach)."""

    working_set_names: list[Annotated[str, pydantic.Field(max_length=200)]]
    clearance_m: Annotated[float, pydantic.Field(allow_inf_nan=False)] | None
    clearance_m_note: Literal["+inf"] | None = None

    @pydantic.model_validator(mode="after")
    def _noted(self) -> _Start:
        if self.clearance_m is None and self.clearance_m_note != "+inf":
            raise ValueError("start.clearance_m is null without clearance_m_note '+inf'")
        return self

    @property
    def clearance(self) -> float:
        return math.inf if self.clearance_m is None else self.clearance_m


Methods = Annotated[
    dict[Literal["qp", "working-set"], _Figures], pydantic.Field(min_length=1, max_length=2)
]


class RunSummary(_Read):
    """What pictures read of a run's summary.json."""

    scenario: Text
    robot: Text
    scene_digest: Digest
    ticks: Ticks
    methods: Methods
    start: _Start


class JobSummary(_Read):
    """What pictures read of a job's summary.json."""

    job: Text
    job_digest: Digest
    methods: Methods


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a JSON number")


def _summary(path: Path, model: type[pydantic.BaseModel]) -> Any:
    """summary.json at ``path``, validated as ``model``, or a ScenarioError saying what is
    wrong."""
    try:
        if path.stat().st_size > MAX_SUMMARY_BYTES:
            raise ValueError(f"larger than {MAX_SUMMARY_BYTES} bytes")
        data = json.loads(path.read_text(encoding="utf-8"), parse_constant=_refuse_constant)
        if not isinstance(data, dict):
            raise ValueError(f"a {type(data).__name__}, not an object")
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise ScenarioError(
            f"{str(path)!r} is not a summary dampath writes: {describe(exc)}"
        ) from None
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise ScenarioError(f"{str(path)!r} is not a summary dampath writes ({exc})") from None


def _source(folder: Path, load: Any, source: str) -> Any:
    """The scenario (or job) file a summary names, loaded; its errors name the folder."""
    try:
        return load(source)
    except DampathError as exc:
        raise ScenarioError(f"{str(folder)!r}: its {source!r} cannot be read: {exc}") from None


def _archive(path: Path) -> dict[str, np.ndarray]:
    """Every array of the npz archive at ``path`` (no pickled objects), or a ScenarioError:
    empty, truncated, not an archive, or larger than ``MAX_ARCHIVE_BYTES`` unpacked."""
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError("a single array, not an archive of arrays")
        with data:
            if sum(info.file_size for info in data.zip.infolist()) > MAX_ARCHIVE_BYTES:
                raise ValueError(f"more than {MAX_ARCHIVE_BYTES} bytes unpacked")
            return {name: data[name] for name in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        reason = str(exc) or type(exc).__name__
        raise ScenarioError(f"{str(path)!r} is not an archive dampath writes ({reason})") from None


def _array(
    path: Path, arrays: dict[str, np.ndarray], key: str, shape: tuple, kinds: str, what: str
) -> np.ndarray:
    """``arrays[key]`` of ``shape`` and a dtype of ``kinds`` (numpy's letters), or a
    ScenarioError naming the file, the key and what is wrong."""
    if key not in arrays:
        raise ScenarioError(f"{str(path)!r} has no array {key!r}")
    array = arrays[key]
    if array.dtype.kind not in kinds:
        raise ScenarioError(f"{str(path)!r}: {key} holds {array.dtype} values, not {what}")
    if array.shape != shape:
        raise ScenarioError(
            f"{str(path)!r}: {key} has shape {array.shape}, not {shape} as the run has"
        )
    return array


def _numbers(
    path: Path, arrays: dict[str, np.ndarray], key: str, shape: tuple, finite: bool = True
) -> np.ndarray:
    """A float array of ``shape``: finite, or (``finite`` False) no NaN (a clearance may be
    +inf: no pair in reach)."""
    array = _array(path, arrays, key, shape, "f", "numbers")
    bad = ~np.isfinite(array) if finite else np.isnan(array)
    if bad.any():
        k = int(np.flatnonzero(bad.ravel())[0])
        raise ScenarioError(f"{str(path)!r}: {key} holds {array.ravel()[k]} at entry {k}")
    return array


def _active_names(path: Path, methods: list[str], ticks: int) -> dict[str, list[tuple[str, ...]]]:
    """Per method, the names of the active rows at each of ``ticks`` ticks (from
    trajectory.csv), or a ScenarioError: not UTF-8 text, not CSV, a column missing, a row
    of another method or cut short, another count of ticks."""
    out: dict[str, list[tuple[str, ...]]] = {m: [] for m in methods}
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            missing = {"method", "active_names"} - set(reader.fieldnames or ())
            if missing:
                raise ValueError(f"no column {sorted(missing)[0]!r}")
            for line, row in enumerate(reader, start=2):
                if None in row or None in row.values() or row["method"] not in out:
                    raise ValueError(f"line {line} is not a row of {' or '.join(methods)}")
                out[row["method"]].append(tuple(row["active_names"].split()))
    except (OSError, ValueError, csv.Error) as exc:  # UnicodeDecodeError is a ValueError
        raise ScenarioError(f"{str(path)!r} is not a trajectory dampath writes ({exc})") from None
    for method, rows in out.items():
        if len(rows) != ticks:
            raise ScenarioError(
                f"{str(path)!r} holds {len(rows)} ticks of {method}, not the run's {ticks}"
            )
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
