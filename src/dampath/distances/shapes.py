"""Shapes of the distance engine: the coal twins of scene solids and of the payload, and the
conservative bounds of robot bodies that the broad phase and the reach filter use."""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from dampath.kept import KeptByIdentity
from dampath.robots.robot import Robot
from dampath.scene import Payload, Scene, Solid


@dataclass(frozen=True)
class BodyBounds:
    """Conservative bounds of a robot body around a core segment in its joint frame.

    Every point of the body is within ``outer`` (m) of the segment ``ends`` (2, 3); when
    ``inner`` is not None, the ball of radius ``inner`` around every point of the segment
    lies inside the body.
    """

    ends: np.ndarray
    outer: float
    inner: float | None


def body_bounds(shape: coal.CollisionGeometry, placement: pin.SE3) -> BodyBounds:
    """Bounds of a coal shape placed at ``placement`` in its joint frame."""
    if isinstance(shape, coal.Capsule):
        half = np.array([[0, 0, -shape.halfLength], [0, 0, shape.halfLength]])
        ends, outer, inner = half, shape.radius, shape.radius
    elif isinstance(shape, coal.Sphere):
        ends, outer, inner = np.zeros((2, 3)), shape.radius, shape.radius
    elif isinstance(shape, coal.Box):
        half_sides = np.asarray(shape.halfSide, dtype=float)
        axis = int(np.argmax(half_sides))
        inner = float(np.min(np.delete(half_sides, axis)))
        ends = np.zeros((2, 3))
        ends[:, axis] = [-(half_sides[axis] - inner), half_sides[axis] - inner]
        others = np.delete(half_sides, axis)
        outer = float(np.sqrt(np.sum(others**2) + inner**2))
    elif isinstance(shape, coal.ConvexBase):  # a segment along its longest side, as a box's
        points = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
        low, high = points.min(axis=0), points.max(axis=0)
        axis = int(np.argmax(high - low))
        centre, half = 0.5 * (low + high), 0.5 * (high - low)
        shorter = float(np.min(np.delete(half, axis)))
        ends = np.array([centre, centre])
        ends[:, axis] += [-(half[axis] - shorter), half[axis] - shorter]
        outer = float(np.max(_to_segment(points, ends)))
        inner = None
    else:
        shape.computeLocalAABB()
        box = shape.aabb_local
        centre, half = 0.5 * (box.min_ + box.max_), 0.5 * (box.max_ - box.min_)
        ends, outer, inner = np.array([centre, centre]), float(np.linalg.norm(half)), None
    return BodyBounds(np.array([placement.act(e) for e in ends]), float(outer), inner)


def _to_segment(points: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distances (k,) of ``points`` (k, 3) to the segment between ``ends`` (2, 3)."""
    axis = ends[1] - ends[0]
    length = float(axis @ axis)
    t = (
        np.zeros(len(points))
        if length == 0.0
        else np.clip((points - ends[0]) @ axis / length, 0, 1)
    )
    return np.linalg.norm(points - (ends[0] + t[:, None] * axis), axis=1)


def convex_shape(solid: Solid) -> coal.Convex:
    """The coal convex polyhedron of a scene solid."""
    points = coal.StdVec_Vec3s()
    points.extend([np.array(v, dtype=float) for v in solid.vertices])
    triangles = coal.StdVec_Triangle()
    triangles.extend([coal.Triangle(*map(int, t)) for t in solid.triangles])
    return coal.Convex(points, triangles)


def payload_object(robot: Robot, payload: Payload) -> pin.GeometryObject:
    """The payload box fixed to the tool frame, as a Pinocchio geometry object."""
    tool = robot.model.frames[robot.tool_frame_id]
    placement = tool.placement * pin.SE3(payload.placement)
    return pin.GeometryObject(
        payload.name, tool.parentJoint, robot.tool_frame_id, placement, payload_shape(payload)
    )


def payload_shape(payload: Payload) -> coal.CollisionGeometry:
    """coal's shape of the payload in its own frame: a box, or the plate's polyhedron."""
    return coal.Box(*payload.size) if payload.outline is None else convex_shape(payload.solid())


#: coal's twin of a scene solid (:func:`convex_shape`), made once while it is among the
#: last 8192 used: every distance engine of a plant, and every payload clearance in it,
#: shares it (a coal shape is not changed by a distance query).
kept_shape = KeptByIdentity(convex_shape, 8192)


def payload_clearance(scene: Scene, pose: np.ndarray) -> tuple[str, float]:
    """The scene part nearest to the payload box held at tool pose ``pose`` (4x4, world),
    and the signed distance (m): negative when the payload would be inside it. Exact: the
    solids are measured nearest bound first, ``|c_s - c_p| - r_s - r_p`` (their centres and
    radii), and a solid whose bound is not below the least distance found is not measured."""
    if scene.payload is None:
        return "", np.inf
    box = payload_shape(scene.payload)
    placed = pose @ scene.payload.placement
    transform = coal.Transform3s(placed[:3, :3], placed[:3, 3])
    request, identity = coal.DistanceRequest(), coal.Transform3s()
    held = scene.payload.solid(placed)
    solids = [(part.name, solid) for part in scene.parts for solid in part.solids]
    if not solids:
        return "", np.inf
    centres = np.array([solid.centre for _, solid in solids])
    radii = np.array([solid.radius for _, solid in solids])
    bounds = np.linalg.norm(centres - held.centre, axis=1) - radii - held.radius
    best = ("", np.inf)
    for k in np.argsort(bounds, kind="stable"):
        if bounds[k] >= best[1]:
            break
        name, solid = solids[k]
        result = coal.DistanceResult()
        distance = coal.distance(box, transform, kept_shape(solid), identity, request, result)
        if distance < best[1]:
            best = (name, float(distance))
    return best
