"""An independent second distance engine over the same shapes, through python-fcl.

It re-creates every body and solid of a :class:`~dampath.distances.DistanceEngine` as fcl
objects and measures every monitored pair by brute force over all of its solids (no broad
phase), so that a comparison checks coal, the shapes handed to it and the broad phase at
once. It is a check, not the per-tick path: it is much slower.
"""

from __future__ import annotations

import coal
import fcl
import numpy as np
import pinocchio as pin

from dampath.distances import DistanceEngine
from dampath.errors import RobotModelError
from dampath.scene import Solid, box


def convex_solid(shape: coal.Convex) -> Solid:
    """A coal convex (a held plate, say) as a solid: its points and its triangles."""
    vertices = np.asarray(shape.points(), dtype=float)
    triangles = np.array(
        [[shape.polygons(k)[i] for i in range(3)] for k in range(shape.num_polygons)]
    )
    return Solid(vertices, triangles, vertices.mean(axis=0), 0.0)


def fcl_shape(shape: coal.CollisionGeometry) -> fcl.CollisionGeometry:
    """The fcl twin of a coal capsule, sphere, box or convex (same local frame)."""
    if isinstance(shape, coal.Convex):
        return fcl_convex(convex_solid(shape))
    if isinstance(shape, coal.Capsule):
        return fcl.Capsule(shape.radius, 2.0 * shape.halfLength)
    if isinstance(shape, coal.Sphere):
        return fcl.Sphere(shape.radius)
    if isinstance(shape, coal.Box):
        return fcl.Box(*(2.0 * np.asarray(shape.halfSide)))
    raise RobotModelError(f"no fcl twin for a coal {type(shape).__name__}")


def fcl_mesh(vertices: np.ndarray, triangles: np.ndarray) -> fcl.BVHModel:
    """A triangle mesh. Between two meshes fcl measures triangle to triangle exactly, where
    its GJK (convex shapes, capsules) errs by up to 5e-4 m and has no tolerance to set."""
    mesh = fcl.BVHModel()
    mesh.beginModel(len(vertices), len(triangles))
    mesh.addSubModel(np.asarray(vertices, dtype=float), np.asarray(triangles, dtype=np.int32))
    mesh.endModel()
    return mesh


def fcl_convex(solid: Solid) -> fcl.Convex:
    faces = np.hstack([np.full((len(solid.triangles), 1), 3), solid.triangles]).ravel()
    return fcl.Convex(solid.vertices.astype(float), len(solid.triangles), faces.astype(np.int32))


def core_mesh(shape: coal.CollisionGeometry) -> tuple[fcl.BVHModel, float]:
    """A mesh and a radius whose Minkowski sum is the shape: a capsule is its axis segment
    (a degenerate triangle) plus its radius, a sphere its centre plus its radius, a box its
    surface plus zero, a convex its surface plus zero. Distance to the shape = distance to
    the mesh - radius."""
    if isinstance(shape, coal.Convex):
        solid = convex_solid(shape)
        return fcl_mesh(solid.vertices, solid.triangles), 0.0
    if isinstance(shape, coal.Capsule):
        tip = np.array([0.0, 0.0, shape.halfLength])
        return fcl_mesh(np.array([-tip, tip, tip]), np.array([[0, 1, 2]])), shape.radius
    if isinstance(shape, coal.Sphere):
        return fcl_mesh(np.zeros((3, 3)), np.array([[0, 1, 2]])), shape.radius
    if isinstance(shape, coal.Box):
        half = np.asarray(shape.halfSide, dtype=float)
        surface = box(-half, half)
        return fcl_mesh(surface.vertices, surface.triangles), 0.0
    raise RobotModelError(f"no fcl twin for a coal {type(shape).__name__}")


class FclDistances:
    """Monitored-pair distances of ``engine``'s robot and scene, computed with python-fcl.

    Each pair is first tested for overlap with the bodies and solids as fcl shapes
    (``collide``); a separated pair is then measured exactly, mesh to mesh, between the
    body's core (:func:`core_mesh`) and the solid's surface, less the body's radius.
    """

    def __init__(self, engine: DistanceEngine) -> None:
        self.engine = engine
        self._shapes = [fcl_shape(o.geometry) for o in engine.body_objects()]
        cores = [core_mesh(o.geometry) for o in engine.body_objects()]
        self._cores = [mesh for mesh, _ in cores]
        self._radii = [radius for _, radius in cores]
        self._solid_shapes = [fcl_convex(s) for s in engine.solids]
        self._solid_surfaces = [fcl_mesh(s.vertices, s.triangles) for s in engine.solids]
        self._request = fcl.DistanceRequest()
        self._collide = fcl.CollisionRequest()

    def compute(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per monitored pair (same order as the engine): the distance (m) over its
        separated solids, and whether any of its solids overlaps the body."""
        engine = self.engine
        model, data = engine.robot.model, engine.robot.data
        gdata = pin.GeometryData(engine.geometry)
        pin.updateGeometryPlacements(model, data, engine.geometry, gdata, engine.robot.check_q(q))
        poses = [
            fcl.Transform(gdata.oMg[b].rotation, gdata.oMg[b].translation)
            for b in range(engine.n_bodies)
        ]
        best = np.full(len(engine.names), np.inf)
        overlap = np.zeros(len(engine.names), dtype=bool)
        pairs = engine.pairs
        for group, body, other, is_self in zip(
            pairs.group, pairs.body, pairs.other, pairs.is_self, strict=True
        ):
            if is_self:
                shape, surface, pose = self._shapes[other], self._cores[other], poses[other]
                radius = self._radii[body] + self._radii[other]
            else:
                radius = self._radii[body]
                k = other - engine.n_bodies
                shape, surface, pose = (
                    self._solid_shapes[k],
                    self._solid_surfaces[k],
                    fcl.Transform(),
                )
            a = fcl.CollisionObject(self._shapes[body], poses[body])
            if fcl.collide(
                a, fcl.CollisionObject(shape, pose), self._collide, fcl.CollisionResult()
            ):
                overlap[group] = True
                continue
            a_core = fcl.CollisionObject(self._cores[body], poses[body])
            b_surface = fcl.CollisionObject(surface, pose)
            distance = fcl.distance(a_core, b_surface, self._request, fcl.DistanceResult())
            best[group] = min(best[group], distance - radius)
        return best, overlap


def least_along(exact: DistanceEngine, path: list[np.ndarray], step: float = 0.01) -> float:
    """The least clearance (m) along the straight edges of ``path`` (configurations),
    measured every ``step`` (rad or m, per joint) by ``exact`` (an engine measuring every
    pair) and at every fourth of those points by python-fcl as well; asserts that
    python-fcl finds no overlap."""
    check = FclDistances(exact)
    least = np.inf
    for a, b in zip(path[:-1], path[1:], strict=True):
        count = int(np.ceil(np.abs(b - a).max() / step))
        for k, s in enumerate(np.linspace(0.0, 1.0, count + 1)):
            q = a + s * (b - a)
            least = min(least, float(exact.compute(q).distance.min()))
            if k % 4 == 0:
                distance, overlap = check.compute(q)
                assert not overlap.any(), q
                least = min(least, float(distance.min()))
    return float(least)
