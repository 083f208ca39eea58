"""A plan's inputs (PLAN.yaml, validated at the edge) and the poses of the job they define:
where a segment is taken at the manway and pulled out, and where it is carried, seated and
released in the nozzle (docs/scenario.md, "Plans"; docs/plants.md, "The whole job").

Conventions (SI units: m, rad, s):

- **A grip** holds a plate by its face, ``grip.from_end`` from one end of its length, in
  the middle of its width there: tool z along the plate's normal, tool x along its length,
  the plate's mid-plane ``grip.pad`` plus half its thickness along tool z. Grip ``a`` is
  near the plate's -x end, ``b`` near its +x end.
- **The hand-over** at the manway: the plate lengthwise in the bore, its far end
  ``handover.depth`` past the mouth, its cross-section's box centred on the axis, the tool
  x along the axis (into the channel head when the plate lies along the tool's -x, as
  grip ``b``'s does, else out) and the tool z at ``roll`` about the axis from the bore
  frame's x; pulled out by ``handover.pull_out`` along the axis.
- **The seat**: each plate seated at the dam's roll (``dam.DamSegment.seat``), its
  mid-plane at ``seat_depth`` of the nozzle's ring; the pre-seat pose ``seat.pre_seat``
  before it along the axis, the carry's waypoint ``approach`` further out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
import pinocchio as pin
import pydantic

from dampath.config import Angles3, Model, Vector3, bounded
from dampath.dam import ALUMINIUM, DamSegment, cut_dam
from dampath.errors import ConfigError
from dampath.job import TransferConfig
from dampath.robots import UrdfRobot
from dampath.scenario import TolerancesConfig
from dampath.scene import Payload, PayloadConfig, Scene

Name = Annotated[str, pydantic.Field(min_length=1, max_length=64)]
Seconds = bounded(0.0, 600.0, open_low=True)
#: Rolls (rad, each in [-2 pi, 2 pi]) tried instead of equal steps: a narrowed search.
Rolls = Annotated[tuple[bounded(-2 * math.pi, 2 * math.pi), ...], pydantic.Field(min_length=1)]


class CutConfig(Model):
    """A dam cut from the nozzle's bore (``dam.cut_dam``): ``segments`` (2 to 9) plates of
    ``thickness`` (m, in (0, 0.2]) and ``density`` (kg/m^3, in [100, 25000]), ``seal_gap``
    to the bore and ``joint_gap`` at each chord (m, in [0, 0.05]); ``bore_diameter`` (m, in
    (0, 5]; default: the plant's nozzle's)."""

    segments: Annotated[int, pydantic.Field(ge=2, le=9)] = 3
    thickness: bounded(0.0, 0.2, open_low=True) = 0.05
    density: bounded(100.0, 25_000.0) = ALUMINIUM
    seal_gap: bounded(0.0, 0.05) = 0.005
    joint_gap: bounded(0.0, 0.05) = 0.003
    bore_diameter: bounded(0.0, 5.0, open_low=True) | None = None


class GivenSegmentConfig(Model):
    """A segment given by its payload files (one per grip to try, relative to PLAN.yaml)
    and its seated pose in the seat's frame (``xyz`` m, ``rpy`` rad)."""

    payloads: Annotated[tuple[str, ...], pydantic.Field(min_length=1, max_length=8)]
    xyz: Vector3
    rpy: Angles3 = (0.0, 0.0, 0.0)


class DamConfig(Model):
    """The dam: ``cut`` from the bore, or ``segments`` given; the install ``order`` (the
    removal's is its reverse; default: the sides, then the strips)."""

    cut: CutConfig | None = None
    segments: dict[Name, GivenSegmentConfig] | None = None
    order: tuple[Name, ...] | None = None

    @pydantic.model_validator(mode="after")
    def _one_kind(self) -> DamConfig:
        if (self.cut is None) == (self.segments is None):
            raise ValueError("dam: give cut or segments, not both")
        return self


class GripConfig(Model):
    """Where a plate is held: ``from_end`` (m, in (0, 2]) from an end of its length, the
    tool ``pad`` (m, in [0, 0.2]) from its face; ``grips`` to try, of ``a`` and ``b``."""

    from_end: bounded(0.0, 2.0, open_low=True) = 0.14
    pad: bounded(0.0, 0.2) = 0.02
    grips: Annotated[tuple[str, ...], pydantic.Field(min_length=1, max_length=2)] = ("b", "a")

    @pydantic.field_validator("grips")
    @classmethod
    def _known(cls, grips: tuple[str, ...]) -> tuple[str, ...]:
        if not set(grips) <= {"a", "b"} or len(set(grips)) != len(grips):
            raise ValueError(f"grips {list(grips)}: each of 'a' and 'b' at most once")
        return grips


class HandoverConfig(Model):
    """The hand-over at the manway: its ``frame`` (z out along the bore's axis), the
    plate's far end ``depth`` (m, in [0, 2]) past the mouth, the ``pull_out`` (m, in (0,
    2]) along the axis, the ``rolls`` about it tried (1 to 72, equal steps from 0; or
    ``only`` those, rad), how
    far the take may be from that pose (``slack``, m, in [0, 0.05]; ``slack_angle``, rad,
    in [0, 0.2]: a configuration held off it by a joint limit or a damper is kept, the
    take then where its tool is), the bore's ``bore_diameter`` (m, in (0, 5]; default:
    the plant's manway's)."""

    frame: Name = "manway"
    depth: bounded(0.0, 2.0) = 0.40
    pull_out: bounded(0.0, 2.0, open_low=True) = 0.45
    rolls: Annotated[int, pydantic.Field(ge=1, le=72)] = 12
    only: Rolls | None = None
    slack: bounded(0.0, 0.05) = 0.01
    slack_angle: bounded(0.0, 0.2) = 0.035
    bore_diameter: bounded(0.0, 5.0, open_low=True) | None = None


class SeatConfig(Model):
    """The seat: its ``frame`` (z into the nozzle along its axis), ``depth`` (m from the
    mouth, in (0, 5]; default: from the plant's ring, the plate's face ``standoff`` m
    before it), the ``pre_seat`` distance (m, in (0, 1]) before the seat, the dam's
    ``rolls`` tried (1 to 72, equal steps from 0, or ``only`` those, rad; a cut dam's) and
    the carry's
    ``approach`` heights over the pre-seat pose tried (m, each in [0, 2])."""

    frame: Name = "nozzle"
    depth: bounded(0.0, 5.0, open_low=True) | None = None
    standoff: bounded(0.0, 0.05) = 0.002
    pre_seat: bounded(0.0, 1.0, open_low=True) = 0.133
    rolls: Annotated[int, pydantic.Field(ge=1, le=72)] = 24
    only: Rolls | None = None
    approach: Annotated[tuple[bounded(0.0, 2.0), ...], pydantic.Field(min_length=1)] = (
        0.25,
        0.35,
        0.45,
    )


class SafetyConfig(Model):
    """The safety distances d_s (m, in [0, 1]): of the ``carry`` (every stage but these;
    default: the IK file's) and of the ``insert`` (insertion, release, take, withdrawal)."""

    carry: bounded(0.0, 1.0) | None = None
    insert: bounded(0.0, 1.0) = 0.001


class TimesConfig(Model):
    """Each stage's time (s, in (0, 600]): ``pull_out``, ``carry`` (to the approach
    waypoint), ``approach`` (to the pre-seat pose), ``insert``, ``release`` (and withdraw),
    ``into_manway`` and ``hand_over`` (removal's)."""

    pull_out: Seconds = 2.0
    carry: Seconds = 4.0
    approach: Seconds = 2.0
    insert: Seconds = 3.0
    release: Seconds = 3.0
    into_manway: Seconds = 3.0
    hand_over: Seconds = 2.0


class SpeedsConfig(Model):
    """Stage times from speeds instead: the tool's mean ``linear`` (m/s, in (0, 2]) and
    ``angular`` (rad/s, in (0, 5]) speed over each path segment (``stage_time``)."""

    linear: bounded(0.0, 2.0, open_low=True)
    angular: bounded(0.0, 5.0, open_low=True)


class SearchConfig(Model):
    """The search: its random ``seed``, the screening ``rate_hz`` (Hz, in [50, 1000]), the
    IK ``ik_seeds`` per take pose (1 to 200), the take ``configurations`` tried per pose
    (1 to 10), the transfer seeds tried (``transfer_seeds``, 1 to 10) with a budget of
    ``transfer_checks`` configurations each (OMPL's, ``planner.Planner``), the
    ``verifications`` (1 to 5) at the job's rate before the plan gives up, and its budget
    of ``candidates`` (1 to 100,000 screened or run): a search that spends it stops, and
    its answer says that no plan was found within the budget, not that none exists."""

    seed: Annotated[int, pydantic.Field(ge=0)] = 0
    rate_hz: bounded(50.0, 1000.0) = 200.0
    ik_seeds: Annotated[int, pydantic.Field(ge=1, le=200)] = 16
    configurations: Annotated[int, pydantic.Field(ge=1, le=10)] = 2
    transfer_seeds: Annotated[int, pydantic.Field(ge=1, le=10)] = 2
    transfer_checks: Annotated[int, pydantic.Field(ge=1000, le=10_000_000)] = 100_000
    verifications: Annotated[int, pydantic.Field(ge=1, le=5)] = 2
    candidates: Annotated[int, pydantic.Field(ge=1, le=100_000)] = 3000


class MountConfig(Model):
    """Where the plan may place the mount, as moves of the plant's own: ``x`` and ``y``
    (m, world, each in [-0.5, 0.5]) and ``yaw`` (rad about the world's z at the base, each
    in [-0.5, 0.5]); every combination is a mount, tried nearest first
    (:func:`dampath.plan_mount.moves`), each searched in full with the search's budget,
    until one plans, or ``tries`` (1 to 100) have been searched. Default: the plant's
    mount only."""

    x: tuple[bounded(-0.5, 0.5), ...] = (0.0,)
    y: tuple[bounded(-0.5, 0.5), ...] = (0.0,)
    yaw: tuple[bounded(-0.5, 0.5), ...] = (0.0,)
    tries: Annotated[int, pydantic.Field(ge=1, le=100)] = 100

    @pydantic.field_validator("x", "y", "yaw")
    @classmethod
    def _some(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        if not values or len(set(values)) != len(values):
            raise ValueError(f"must list one move or more, each once, got {list(values)}")
        return values


class PlanConfig(Model):
    """PLAN.yaml: the ``robot``, the plant's ``scene`` file and the ``ik`` file (relative
    to PLAN.yaml), the job's ``rate_hz`` (Hz), the ``dam``, the ``grip``, the ``handover``
    at the manway, the ``seat``, the ``safety`` distances, the stage ``times`` or
    ``speeds``, the ``transfer`` settings (as a job file's), the ``tolerances``, the
    ``search`` and where the ``mount`` may go."""

    robot: str | UrdfRobot
    scene: str
    ik: str
    rate_hz: bounded(1.0, 10_000.0) = 1000.0
    dam: DamConfig
    grip: GripConfig = GripConfig()
    handover: HandoverConfig = HandoverConfig()
    seat: SeatConfig = SeatConfig()
    safety: SafetyConfig = SafetyConfig()
    times: TimesConfig = TimesConfig()
    speeds: SpeedsConfig | None = None
    transfer: TransferConfig = TransferConfig()
    tolerances: TolerancesConfig = TolerancesConfig()
    search: SearchConfig = SearchConfig()
    mount: MountConfig = MountConfig()


def moved_plant(data: dict, move: tuple[float, float, float], source: str) -> dict:
    """The plant file's content ``data`` with its robot's base moved by ``move`` = (dx, dy,
    dyaw): m along the world's x and y, rad about the world's z at the base (the yaw of
    ``base_rpy``, whose rotation is ``Rz(yaw) Ry(pitch) Rx(roll)``). ``data`` itself is
    left as it was."""
    if not any(move):
        return data
    robot = data.get("robot") if isinstance(data, dict) else None
    if not isinstance(robot, dict) or "base_xyz" not in robot:
        raise ConfigError(f"{source}: field 'mount': the plant has no robot.base_xyz to move")
    xyz = [float(v) for v in robot["base_xyz"]]
    rpy = [float(v) for v in robot.get("base_rpy", (0.0, 0.0, 0.0))]
    xyz[0], xyz[1], rpy[2] = xyz[0] + move[0], xyz[1] + move[1], rpy[2] + move[2]
    moved = {**robot, "base_xyz": [round(v, 9) for v in xyz]}
    moved["base_rpy"] = [round(v, 9) for v in rpy]
    return {**data, "robot": moved}


def move_record(move: tuple[float, float, float]) -> dict:
    """A move of the mount from the plant's, as plan.json gives it (m, m, deg)."""
    return {"dx_m": move[0], "dy_m": move[1], "dyaw_deg": deg(move[2])}


def move_words(move: tuple[float, float, float]) -> str:
    """A move of the mount in words: "moved +10.0 mm in x, -5.0 mm in y, turned +1.00 deg"
    (in the world; the turn about its z at the base)."""
    return (
        f"moved {1e3 * move[0]:+.1f} mm in x, {1e3 * move[1]:+.1f} mm in y, "
        f"turned {deg(move[2]):+.2f} deg"
    )


def payload_file(segment: str) -> str:
    """The name of a planned job's payload file for ``segment`` (beside its job files)."""
    return f"payload_{segment}.yaml"


def stage_time(poses: list[np.ndarray], speeds: SpeedsConfig | None, given: float) -> float:
    """A path segment's time (s): ``given``, or with ``speeds`` the time whose quintic
    profile's mean speed is the given one over the move from ``poses[0]`` to
    ``poses[1]`` (4x4), the larger of its linear and angular parts, rounded up to 0.1 s
    (at least 0.5 s)."""
    if speeds is None:
        return given
    a, b = poses
    move = float(np.linalg.norm(b[:3, 3] - a[:3, 3])) / speeds.linear
    turn = float(np.linalg.norm(pin.log3(a[:3, :3].T @ b[:3, :3]))) / speeds.angular
    return max(0.5, math.ceil(10 * max(move, turn) - 1e-9) / 10)


def grip_payload(segment: DamSegment, grip: str, config: GripConfig) -> PayloadConfig:
    """``segment``'s plate held by ``grip`` (``a`` or ``b``) as a payload (see the module
    docstring): its frame in the tool frame."""
    outline = segment.outline
    low, high = float(outline[:, 0].min()), float(outline[:, 0].max())
    x = low + config.from_end if grip == "a" else high - config.from_end
    if not low < x < high:
        raise ConfigError(
            f"field 'grip.from_end' {config.from_end} m: past the middle of {segment.name}, "
            f"{high - low:.3f} m long"
        )
    z_low, z_high = _across(outline, x)
    xyz = (-x, (z_low + z_high) / 2, config.pad + segment.thickness / 2)
    return PayloadConfig(
        name=f"{segment.name}_{grip}",
        outline=tuple(map(tuple, np.round(outline, 6).tolist())),
        thickness=segment.thickness,
        xyz=tuple(round(v, 6) for v in xyz),
        rpy=(math.pi / 2, 0.0, 0.0),
        mass=round(segment.mass, 3),
    )


def _across(outline: np.ndarray, x: float) -> tuple[float, float]:
    """The z range (m) of a convex polygon (k, 2) of (x, z) corners on the line at ``x``."""
    hits = []
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        if (a[0] - x) * (b[0] - x) <= 0 and a[0] != b[0]:
            hits.append(a[1] + (x - a[0]) * (b[1] - a[1]) / (b[0] - a[0]))
    return min(hits), max(hits)


def take_pose(frame: np.ndarray, payload: Payload, roll: float, depth: float) -> np.ndarray:
    """The tool's pose (4x4, world) that holds ``payload`` lengthwise in the bore of
    ``frame`` (4x4, z out along the axis), turned ``roll`` (rad) about it, its far end
    ``depth`` (m) past the mouth (the module docstring)."""
    z = np.array([math.cos(roll), math.sin(roll), 0.0])
    inward = payload.placement[0, 3] < 0  # the plate lies along -x of the tool
    x = np.array([0.0, 0.0, -1.0 if inward else 1.0])
    local = np.eye(4)
    local[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    corners = payload.solid(payload.placement).vertices @ local[:3, :3].T
    box_centre = (corners.min(axis=0) + corners.max(axis=0)) / 2
    local[:3, 3] = [-box_centre[0], -box_centre[1], depth - corners[:, 2].max()]
    return frame @ local


def along_axis(frame: np.ndarray, pose: np.ndarray, distance: float) -> np.ndarray:
    """``pose`` (4x4) moved by ``distance`` (m) along ``frame``'s z (4x4, world)."""
    moved = pose.copy()
    moved[:3, 3] += distance * frame[:3, 2]
    return moved


def tool_at(seat: np.ndarray, payload: Payload) -> np.ndarray:
    """The tool's pose (4x4) that puts ``payload``'s frame on ``seat`` (4x4)."""
    return seat @ np.linalg.inv(payload.placement)


def in_frame(frame: np.ndarray, pose: np.ndarray) -> tuple[list[float], list[float]]:
    """``pose`` (4x4, world) in ``frame`` (4x4) as xyz (m) and rpy (rad), rounded to 1e-9."""
    local = np.linalg.inv(frame) @ pose
    xyz = [round(float(v), 9) for v in local[:3, 3]]
    rpy = [round(float(v), 9) for v in pin.rpy.matrixToRpy(local[:3, :3])]
    return xyz, rpy


def bores(plant: Scene, config: PlanConfig) -> tuple[float, float, float]:
    """The manway's and the nozzle's bore diameters (m; the nozzle's NaN for a dam that
    is given, not cut) and the depth of the seat's face (m from the nozzle's mouth): from
    PLAN.yaml where given, else from the plant's builder (a channel head's: its ring's
    face); a ConfigError naming the field when neither gives one."""
    manway = getattr(plant.builder, "manway", None)
    nozzle = getattr(plant.builder, "nozzle", None)
    cut = config.dam.cut
    values: dict[str, Any] = {
        "handover.bore_diameter": config.handover.bore_diameter
        or getattr(manway, "bore_diameter", None),
        "dam.cut.bore_diameter": math.nan
        if cut is None
        else cut.bore_diameter or getattr(nozzle, "bore_diameter", None),
        "seat.depth": config.seat.depth or (None if nozzle is None else nozzle.ring.depth),
    }
    for field, value in values.items():
        if value is None:
            raise ConfigError(f"field '{field}': the plant does not give it, so PLAN.yaml must")
    return values["handover.bore_diameter"], values["dam.cut.bore_diameter"], values["seat.depth"]


def segment_order(names: list[str], order: tuple[str, ...] | None) -> list[str]:
    """The install order: ``order`` (every segment once), or the sides, then the strips."""
    if order is None:
        sides = [n for n in ("side_1", "side_2") if n in names]
        return sides + [n for n in names if n not in sides]
    if sorted(order) != sorted(names):
        raise ConfigError(
            f"field 'dam.order' {list(order)}: name every segment once ({', '.join(names)})"
        )
    return list(order)


def cut_segments(config: PlanConfig, nozzle_bore: float) -> list[DamSegment]:
    """The cut dam's segments (``dam.cut_dam``) for a bore of ``nozzle_bore`` (m)."""
    cut = config.dam.cut
    assert cut is not None
    return cut_dam(
        nozzle_bore,
        cut.segments,
        seal_gap=cut.seal_gap,
        joint_gap=cut.joint_gap,
        thickness=cut.thickness,
        density=cut.density,
    )


def deg(angle: float) -> float:
    """``angle`` (rad) in degrees, rounded to 6 digits, as plan.json records a roll."""
    return round(math.degrees(angle), 6)


@dataclass(frozen=True)
class Grip:
    """One way to hold a segment: its ``name``, the payload file's content and the payload."""

    name: str
    config: PayloadConfig
    payload: Payload


@dataclass
class Pick:
    """A segment's install as found: its grip, its roll at the manway (rad), the approach
    height (m), its stages (job-file dicts) and the configurations the removal returns to:
    at the take, pulled out, and after the withdrawal (each (n,))."""

    segment: str
    grip: Grip
    roll: float
    approach: float
    stages: list[dict]
    q_take: np.ndarray
    q_pulled: np.ndarray
    q_withdrawn: np.ndarray
    seed: np.ndarray
    take: np.ndarray
    pulled: np.ndarray
    pull_path: list[np.ndarray]
    arrival: dict | None = None
