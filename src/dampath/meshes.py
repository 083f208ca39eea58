"""Triangle meshes of the model's own collision geometry, for pictures: the robot's bodies
(links and payload, in their geometry frames) and the scene's parts (world frame).

Every picture of dampath (the 3-D viewer, the animation) is drawn from these, which are
built from the same shapes the distance engine measures, so that a picture cannot disagree
with the model. A capsule is drawn as its exact surface, sampled in rings.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from dampath.errors import RobotModelError
from dampath.scene import Scene, Solid
from dampath.state import TickState


@dataclass(frozen=True)
class Mesh:
    """``vertices`` (k, 3) in m and ``faces`` (t, 3) vertex indices."""

    vertices: np.ndarray
    faces: np.ndarray

    def triangles(self) -> np.ndarray:
        """The triangles as points (t, 3, 3)."""
        return self.vertices[self.faces]


def _rings(profile: np.ndarray, segments: int) -> Mesh:
    """A surface of revolution about z through the (rho, z) points of ``profile``."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    rho, z = profile[:, 0], profile[:, 1]
    vertices = np.stack(
        [
            np.outer(rho, np.cos(phi)),
            np.outer(rho, np.sin(phi)),
            np.repeat(z[:, None], segments, 1),
        ],
        axis=-1,
    ).reshape(-1, 3)
    faces = []
    for i in range(len(profile) - 1):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            faces += [(a, b, b + segments), (a, b + segments, a + segments)]
    return Mesh(vertices, np.array(faces))


def shape_mesh(shape: coal.CollisionGeometry, segments: int = 16) -> Mesh:
    """The surface of a coal shape in its own frame (capsule, sphere, cylinder, box,
    convex or triangle mesh)."""
    if isinstance(shape, coal.Capsule | coal.Sphere):
        r = shape.radius
        h = shape.halfLength if isinstance(shape, coal.Capsule) else 0.0
        theta = np.linspace(-np.pi / 2, np.pi / 2, segments // 2 + 1)
        lower = [(r * np.cos(t), -h + r * np.sin(t)) for t in theta if t <= 0]
        upper = [(r * np.cos(t), h + r * np.sin(t)) for t in theta if t >= 0]
        return _rings(np.array(lower + upper), segments)
    if isinstance(shape, coal.Cylinder):
        r, h = shape.radius, shape.halfLength
        return _rings(np.array([(0.0, -h), (r, -h), (r, h), (0.0, h)]), segments)
    if isinstance(shape, coal.Box):
        x, y, z = np.asarray(shape.halfSide, dtype=float)
        corners = np.array(
            [[sx * x, sy * y, sz * z] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
        )
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        return Mesh(corners, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]))
    if isinstance(shape, coal.ConvexBase):
        points = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
        faces = [[p[0], p[1], p[2]] for p in (shape.polygons(i) for i in range(shape.num_polygons))]
        return Mesh(points, np.array(faces, dtype=int).reshape(-1, 3))
    if isinstance(shape, coal.BVHModelBase):
        tris = [shape.tri_indices(i) for i in range(shape.num_tris)]
        faces = np.array([[t[0], t[1], t[2]] for t in tris], dtype=int).reshape(-1, 3)
        return Mesh(np.asarray(shape.vertices(), dtype=float).reshape(-1, 3), faces)
    raise RobotModelError(f"cannot draw a coal {type(shape).__name__}")


@dataclass(frozen=True)
class Body:
    """A robot body to draw: its name, the (Pinocchio) joint that moves it, its mesh in its
    geometry frame, and whether it is the payload."""

    name: str
    joint: int
    mesh: Mesh
    payload: bool = False


def body_meshes(objects: list[pin.GeometryObject], payload: str | None = None) -> list[Body]:
    """The meshes of the robot's bodies (links then payload, as the distance engine holds
    them); ``payload`` the payload's name, if it carries one."""
    return [Body(o.name, o.parentJoint, shape_mesh(o.geometry), o.name == payload) for o in objects]


def body_poses(state: TickState, objects: list[pin.GeometryObject], q: np.ndarray) -> np.ndarray:
    """World poses (B, 4, 4) of the bodies' geometry frames at ``q``."""
    state.update(q)
    local = np.array([o.placement.homogeneous for o in objects])
    joints = np.array([o.parentJoint for o in objects])
    return state.poses[joints] @ local


def part_meshes(scene: Scene) -> dict[str, Mesh]:
    """Per scene part, its solids merged into one mesh (world), every face wound
    anticlockwise seen from outside its solid."""
    meshes = {}
    for part in scene.parts:
        counts = np.cumsum([0] + [len(solid.vertices) for solid in part.solids])
        vertices = np.vstack([solid.vertices for solid in part.solids])
        faces = np.vstack([outward(s) + c for s, c in zip(part.solids, counts, strict=False)])
        meshes[part.name] = Mesh(vertices, faces)
    return meshes


def outward(solid: Solid) -> np.ndarray:
    """The faces (t, 3) of a convex solid wound so that their normals point outwards."""
    faces = np.array(solid.triangles)
    a, b, c = np.moveaxis(solid.vertices[faces], 1, 0)
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - solid.centre) < 0.0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    return faces


def refine(triangles: np.ndarray, longest: float) -> np.ndarray:
    """Triangles (t, 3, 3) split at the middle of their longest edge until no edge is
    longer than ``longest`` (m): the same surface, in pieces small enough to be sorted by
    depth (the painter's algorithm of :mod:`dampath.animate`)."""
    done = []
    while len(triangles):
        edges = np.linalg.norm(triangles - np.roll(triangles, -1, axis=1), axis=2)
        small = edges.max(axis=1) <= longest
        done.append(triangles[small])
        triangles, first = triangles[~small], edges[~small].argmax(axis=1)
        order = (first[:, None] + np.arange(3)) % 3  # the longest edge from vertex 0 to 1
        a, b, c = np.moveaxis(np.take_along_axis(triangles, order[:, :, None], axis=1), 1, 0)
        middle = 0.5 * (a + b)
        triangles = np.concatenate([np.stack([a, middle, c], 1), np.stack([middle, b, c], 1)])
    return np.concatenate(done) if done else np.zeros((0, 3, 3))
