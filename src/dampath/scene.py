"""The scene: named obstacle parts made of convex solids, named frames, where the robot stands
and what it carries. Generic: it knows no plant. Scene *builders* (:mod:`dampath.scenes`,
the channel head among them) turn a YAML file's ``geometry`` into parts and frames.

Every obstacle is a :class:`Part` of convex :class:`Solid` s (vertices and triangles, m,
world frame), so that every collision library sees the same shapes. The payload is a box
held at the robot's tool frame.
"""

from __future__ import annotations

import hashlib
import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
import pinocchio as pin
import pydantic

from dampath.config import Angles3, Model, Vector3, bounded
from dampath.errors import ConfigError

#: A length of a box (m), in (0, 100], and of a payload (m), in (0, 10].
Length = bounded(0.0, 100.0, open_low=True)
PayloadLength = bounded(0.0, 10.0, open_low=True)


@dataclass(frozen=True)
class Solid:
    """A convex solid: ``vertices`` (k, 3) in m, ``triangles`` (t, 3) vertex indices.

    ``centre`` (3,) lies inside the solid and every vertex is within ``radius`` (m) of it.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    centre: np.ndarray
    radius: float


@dataclass(frozen=True)
class Part:
    """A named obstacle made of convex solids, in the world frame. ``riders``: the robot
    bodies that run on it and are not checked against it (a carriage on its mast)."""

    name: str
    solids: tuple[Solid, ...]
    riders: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Payload:
    """What the robot carries, held at the tool frame: a box of ``size`` (3,) m along its own
    x, y, z, or, with an ``outline`` ((k, 2) m: x, z corners of a convex polygon), a plate of
    that outline, ``size[1]`` thick along y (``size``: its bounding box). ``placement``: the
    4x4 pose of its frame (the box's centre) in the tool frame."""

    name: str
    size: np.ndarray
    placement: np.ndarray
    outline: np.ndarray | None = None
    mass: float = 0.0  # kg (0: not given)

    def centre_of_mass(self) -> np.ndarray:
        """Its centre of mass (3,) in its own frame (m), of a uniform box or plate."""
        if self.outline is None:
            return np.zeros(3)
        _, (x, z) = polygon_area_centroid(self.outline)
        return np.array([x, 0.0, z])

    def narrowest_section_diagonal(self) -> float:
        """Diagonal (m) of its bounding box's smallest cross-section: the shape it must pass
        lengthwise (conservative for a plate)."""
        return section_diagonal(self.size)

    def solid(self, pose: np.ndarray | None = None) -> Solid:
        """The payload as a convex solid, in its own frame or placed at ``pose`` (4x4)."""
        if self.outline is None:
            return box(-0.5 * self.size, 0.5 * self.size, pose)
        half = 0.5 * self.size[1]
        face = [
            np.column_stack([self.outline[:, 0], np.full(len(self.outline), y), self.outline[:, 1]])
            for y in (-half, half)
        ]
        solid = prism(face[0], face[1])
        if pose is None:
            return solid
        return Solid(
            solid.vertices @ pose[:3, :3].T + pose[:3, 3],
            solid.triangles,
            pose[:3, :3] @ solid.centre + pose[:3, 3],
            solid.radius,
        )


def section_diagonal(size: np.ndarray | tuple[float, ...]) -> float:
    """The diagonal (m) of the smallest cross-section of a box of ``size`` (3,) (m): the
    bore it needs to pass lengthwise."""
    return math.hypot(*sorted(float(x) for x in size)[:2])


def polygon_area_centroid(outline: np.ndarray) -> tuple[float, np.ndarray]:
    """A simple polygon's area (m^2) and centroid (2,) from its corners (k, 2), in order
    (either winding), by the shoelace formula."""
    x, y = outline[:, 0], outline[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    centroid = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * area)
    return float(abs(area)), centroid


#: The parts whose solids were checked, by id, each with a weak reference (an id is
#: reused once its part is gone): a scene made from another one's parts checks none again.
_CHECKED: dict[int, weakref.ref] = {}


def _was_checked(part: Part) -> bool:
    ref = _CHECKED.get(id(part))
    return ref is not None and ref() is part


def check_solid(solid: Solid, where: str) -> None:
    """A solid must be finite and have volume: at least 4 vertices not in one plane, and
    triangles that index them."""
    v = np.asarray(solid.vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.isfinite(v).all():
        raise ConfigError(f"{where}: vertices must be finite, at least 4 points in 3-d")
    spread = np.linalg.svd(v - v.mean(axis=0), compute_uv=False)
    if spread[-1] <= 1e-9 * max(1.0, spread[0]):
        raise ConfigError(f"{where} is degenerate: its vertices lie in a plane or a line")
    t = np.asarray(solid.triangles)
    if t.ndim != 2 or t.shape[1] != 3 or t.min(initial=0) < 0 or t.max(initial=0) >= len(v):
        raise ConfigError(f"{where}: triangles must index its vertices")


def pose_from_xyz_rpy(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> np.ndarray:
    """4x4 pose: translation ``xyz`` (m), rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (rad),
    Pinocchio's (and URDF's) roll-pitch-yaw convention."""
    pose = np.eye(4)
    pose[:3, :3] = pin.rpy.rpyToMatrix(*(float(a) for a in rpy))
    pose[:3, 3] = xyz
    return pose


def prism(inner: np.ndarray, outer: np.ndarray) -> Solid:
    """The convex solid between polygon ``inner`` (k, 3) and polygon ``outer`` (k, 3)."""
    k = len(inner)
    fan = [(0, i, i + 1) for i in range(1, k - 1)]
    sides = []
    for i in range(k):
        j = (i + 1) % k
        sides += [(i, j, k + j), (i, k + j, k + i)]
    triangles = np.array(fan + [(k + a, k + c, k + b) for a, b, c in fan] + sides)
    vertices = np.vstack([inner, outer])
    centre = vertices.mean(axis=0)
    radius = float(np.max(np.linalg.norm(vertices - centre, axis=1)))
    return Solid(vertices, triangles, centre, radius)


def box(low: np.ndarray, high: np.ndarray, pose: np.ndarray | None = None) -> Solid:
    """A box between corners ``low`` and ``high`` (m) of its own frame, placed at ``pose``
    (4x4; default: the world frame)."""
    x0, y0, z0 = low
    x1, y1, z1 = high
    face = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0]])
    solid = prism(face, face + [0.0, 0.0, z1 - z0])
    if pose is None:
        return solid
    vertices = solid.vertices @ pose[:3, :3].T + pose[:3, 3]
    centre = pose[:3, :3] @ solid.centre + pose[:3, 3]
    return Solid(vertices, solid.triangles, centre, solid.radius)


class PayloadConfig(Model):
    """What the tool holds: a box of ``size`` (m, each in (0, 10]) along the tool's x, y, z
    before ``rpy``, or a plate: ``outline`` (3 to 64 corners (x, z), m, |c| <= 10, of a
    convex polygon, in order) and ``thickness`` (m, in (0, 10]) along y. Its frame (the
    box's centre) at ``xyz`` (m, |x| <= 1000) in the tool frame, turned by ``rpy`` (rad,
    |a| <= 10). Its ``mass`` (kg, in (0, 1000]), uniform, for the loads (none: 0 kg)."""

    name: Annotated[str, pydantic.Field(min_length=1, max_length=64)] = "payload"
    size: tuple[PayloadLength, PayloadLength, PayloadLength] | None = None
    outline: (
        Annotated[
            tuple[tuple[bounded(-10.0, 10.0), bounded(-10.0, 10.0)], ...],
            pydantic.Field(min_length=3, max_length=64),
        ]
        | None
    ) = None
    thickness: PayloadLength | None = None
    xyz: Vector3 = (0.0, 0.0, 0.0)
    rpy: Angles3 = (0.0, 0.0, 0.0)
    mass: bounded(0.0, 1000.0, open_low=True) | None = None

    @pydantic.model_validator(mode="after")
    def _one_shape(self) -> PayloadConfig:
        if (self.size is None) == (self.outline is None) or (self.outline is None) != (
            self.thickness is None
        ):
            raise ValueError("a payload is a box (size) or a plate (outline and thickness)")
        if self.outline is not None and not convex_polygon(np.array(self.outline)):
            raise ValueError(f"payload {self.name!r}: outline must be a convex polygon in order")
        return self

    def to_payload(self) -> Payload:
        pose = pose_from_xyz_rpy(self.xyz, self.rpy)
        mass = 0.0 if self.mass is None else float(self.mass)
        if self.outline is None:
            return Payload(self.name, np.array(self.size), pose, mass=mass)
        outline = np.array(self.outline, dtype=float)
        extent = np.ptp(outline, axis=0)
        size = np.array([extent[0], self.thickness, extent[1]])
        return Payload(self.name, size, pose, outline, mass)


def convex_polygon(points: np.ndarray) -> bool:
    """Whether the 2-d ``points`` (k, 2), in order, are the corners of a convex polygon with
    area (every turn the same way)."""
    edges = np.roll(points, -1, axis=0) - points
    turns = (
        edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
        - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    )
    return bool(np.all(turns > 1e-12) or np.all(turns < -1e-12))


class BoxConfig(Model):
    """A box of ``size`` (m, each in (0, 100]) centred at ``xyz`` (m, |x| <= 1000), turned
    by ``rpy`` (rad, |a| <= 10)."""

    size: tuple[Length, Length, Length]
    xyz: Vector3
    rpy: Angles3 = (0.0, 0.0, 0.0)

    def pose(self) -> np.ndarray:
        return pose_from_xyz_rpy(self.xyz, self.rpy)


class MountConfig(Model):
    """What holds the robot, part ``mount`` of the scene: ``boxes`` in the robot's base
    frame (m, rad), and the ``riders``, robot bodies that run on it (a carriage on its
    mast) and so are not checked against it; every other body is. ``anchor`` (m, base
    frame): where it holds on (the moment of the robot's weight is taken about it), with
    the ``anchor_moment`` it bears (N m, > 0); without them no moment is checked."""

    boxes: Annotated[dict[str, BoxConfig], pydantic.Field(min_length=1)]
    riders: tuple[str, ...] = ()
    anchor: Vector3 | None = None
    anchor_moment: bounded(0.0, 1e6, open_low=True) | None = None

    @pydantic.model_validator(mode="after")
    def _moment_about_an_anchor(self) -> MountConfig:
        if self.anchor_moment is not None and self.anchor is None:
            raise ValueError("mount.anchor_moment needs mount.anchor: the point it is about")
        return self

    def part(self, base_pose: np.ndarray) -> Part:
        """The mount as a scene part in the world frame."""
        solids = tuple(
            box(-0.5 * np.array(b.size), 0.5 * np.array(b.size), base_pose @ b.pose())
            for b in self.boxes.values()
        )
        return Part("mount", solids, frozenset(self.riders))


class PlacementConfig(Model):
    """Where the robot stands: the pose of its base frame in the world, ``base_xyz`` (m,
    |x| <= 1000) and ``base_rpy`` (rad, |a| <= 10, ``Rz(yaw) Ry(pitch) Rx(roll)``). ``home``
    is a configuration (Pinocchio order, m and rad) used to report clearances; it must lie
    inside the robot's joint limits. ``mount``: what holds the robot (:class:`MountConfig`)."""

    base_xyz: Vector3
    base_rpy: Angles3 = (0.0, 0.0, 0.0)
    home: tuple[bounded(-1000.0, 1000.0), ...] | None = None
    mount: MountConfig | None = None


@dataclass
class Scene:
    """Obstacle ``parts``, named ``frames`` (4x4, world; ``world`` is always one), the robot's
    ``base_pose`` (4x4), an optional ``payload``, an optional ``home`` configuration, and
    ``free_space(point) -> bool``, the builder's test of where the tool may go (default:
    anywhere). ``builder`` is the validated builder configuration the scene came from;
    ``anchor`` (3,) and ``anchor_moment`` the mount's (:class:`MountConfig`), if given."""

    parts: tuple[Part, ...]
    base_pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    frames: dict[str, np.ndarray] = field(default_factory=dict)
    payload: Payload | None = None
    home_q: np.ndarray | None = None
    free_space: Callable[[np.ndarray], bool] | None = None
    builder: Any = None
    anchor: np.ndarray | None = None  # m, world: where the mount holds on
    anchor_moment: float | None = None  # N m, what it bears

    def __post_init__(self) -> None:
        names = [part.name for part in self.parts]
        if len(set(names)) != len(names):
            raise ConfigError(f"scene part names must be unique, got {names}")
        for part in self.parts:
            if not part.solids:
                raise ConfigError(f"scene part {part.name!r} has no solids")
            if _was_checked(part):
                continue  # the same part of another scene (dataclasses.replace)
            for k, solid in enumerate(part.solids):
                check_solid(solid, f"scene part {part.name!r}, solid {k}")
            key = id(part)
            _CHECKED[key] = weakref.ref(part, lambda _, key=key: _CHECKED.pop(key, None))
        self.frames = {"world": np.eye(4), **self.frames}

    @property
    def part_names(self) -> list[str]:
        return [part.name for part in self.parts]

    def frame(self, name: str) -> np.ndarray:
        """4x4 pose in the world of a named frame."""
        if name not in self.frames:
            raise ConfigError(f"frame {name!r} is not one of {', '.join(self.frames)}")
        return self.frames[name]

    def home(self, n: int) -> np.ndarray:
        """The configured home configuration for a robot of ``n`` joints (m, rad)."""
        home = np.array(() if self.home_q is None else self.home_q, dtype=float)
        if home.shape != (n,) or not np.all(np.isfinite(home)):
            raise ConfigError(
                f"field 'robot.home' must hold {n} finite joint values, got {list(home)}"
            )
        return home

    def inside(self, point: np.ndarray) -> bool:
        """True when ``point`` (m, world) is where the builder lets the tool go."""
        return True if self.free_space is None else bool(self.free_space(np.asarray(point)))

    def digest(self) -> str:
        """A fingerprint of the geometry (parts, base pose, payload): equal only for the same
        scene, so that a recorded run is never drawn in another one."""
        digest = hashlib.sha256(np.ascontiguousarray(self.base_pose, dtype=float).tobytes())
        for part in self.parts:
            digest.update(part.name.encode())
            for solid in part.solids:
                digest.update(np.ascontiguousarray(solid.vertices, dtype=float).tobytes())
        if self.payload is not None:
            digest.update(np.ascontiguousarray(self.payload.solid().vertices).tobytes())
            digest.update(np.ascontiguousarray(self.payload.placement, dtype=float).tobytes())
        return digest.hexdigest()[:16]
