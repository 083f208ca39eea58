"""Signed distances between the robot (links and payload) and the scene, and their rows dd/dq.

A *monitored pair* is a robot body (a link, or the carried payload) against a scene part
(``link3/bowl``) or against another robot body (``dam_segment/link2``). Its distance is the
smallest signed distance between the body and the part's convex solids (negative when they
overlap: minus the penetration depth), with the two witness points and the unit normal from
the body towards the other side, all in the world frame (m). For a pair closer than the
detection distance it also gives the row ``dd/dq`` (1/m per unit joint velocity, shape
``(n,)``):

    dd/dq = -n^T J_body(p_body)                      (scene part: fixed)
    dd/dq =  n^T (J_other(p_other) - J_body(p_body))  (two robot bodies)

with ``J(p)`` the 3 x n world Jacobian of the point ``p`` fixed to the body.

Filtering, once, when the engine is built (``docs/scene.md``):

- a body and a solid that can never come within the detection distance (from a reach ball
  around the robot's root: the chain's link lengths and prismatic travel) are not paired;
- a payload is not paired with the link that holds it nor with that link's parent (adjacent
  bodies: their distance is set by the one joint between them).

Per call, a broad phase in numpy discards the solids of a part that cannot be the nearest
(their lower bound exceeds the part's best upper bound); the rest go to coal in one native
call (``pinocchio.computeDistances`` over the active pairs).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from dampath.errors import InputError
from dampath.robots.robot import Robot
from dampath.scene import PayloadConfig, Scene, Solid

GJK_TOLERANCE = 1e-9  # m; coal's default is 1e-6


@dataclass(frozen=True)
class DistanceReport:
    """Distances of every monitored pair at one configuration (world frame, m).

    ``distance`` (P,), ``point_body`` and ``point_other`` (P, 3), ``normal`` (P, 3) unit,
    from the body towards the other side. ``near`` (k,) indexes the pairs closer than the
    detection distance, and ``rows`` (k, n) holds their dd/dq in the same order.
    ``exact`` (P,) is False for far pairs measured to one solid only (an upper bound).
    ``source`` (P,) is the index of the collision pair (in ``engine.geometry``) that gave
    each distance: the nearest solid, for diagnostics.
    """

    names: tuple[str, ...]
    distance: np.ndarray
    point_body: np.ndarray
    point_other: np.ndarray
    normal: np.ndarray
    near: np.ndarray
    rows: np.ndarray
    exact: np.ndarray
    source: np.ndarray

    def minimum(self) -> tuple[str, float]:
        """The closest pair's name and its distance (m)."""
        k = int(np.argmin(self.distance))
        return self.names[k], float(self.distance[k])

    def per_part(self, parts: Iterable[str]) -> dict[str, tuple[str, float]]:
        """For each scene part, and ``"robot"`` for payload-to-link pairs, the closest
        monitored pair and its distance (m)."""
        known = set(parts)
        best: dict[str, tuple[str, float]] = {}
        for name, distance in zip(self.names, self.distance, strict=True):
            other = name.split("/", 1)[1]
            key = other if other in known else "robot"
            if key not in best or distance < best[key][1]:
                best[key] = (name, float(distance))
        return best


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
    else:
        shape.computeLocalAABB()
        box = shape.aabb_local
        centre, half = 0.5 * (box.min_ + box.max_), 0.5 * (box.max_ - box.min_)
        ends, outer, inner = np.array([centre, centre]), float(np.linalg.norm(half)), None
    return BodyBounds(np.array([placement.act(e) for e in ends]), float(outer), inner)


def convex_shape(solid: Solid) -> coal.Convex:
    """The coal convex polyhedron of a scene solid."""
    points = coal.StdVec_Vec3s()
    points.extend([np.array(v, dtype=float) for v in solid.vertices])
    triangles = coal.StdVec_Triangle()
    triangles.extend([coal.Triangle(*map(int, t)) for t in solid.triangles])
    return coal.Convex(points, triangles)


def payload_object(robot: Robot, payload: PayloadConfig) -> pin.GeometryObject:
    """The payload box fixed to the tool frame, as a Pinocchio geometry object."""
    tool = robot.model.frames[robot.tool_frame_id]
    placement = tool.placement * pin.SE3(payload.placement())
    shape = coal.Box(*payload.size)
    return pin.GeometryObject(payload.name, tool.parentJoint, robot.tool_frame_id, placement, shape)


def reach_balls(robot: Robot, geometry: pin.GeometryModel) -> tuple[np.ndarray, np.ndarray]:
    """Per geometry object, a ball (centre (3,), radius) that holds it at any q in the limits.

    The centre is the root joint's origin; the radius adds, along the chain to the object's
    joint, the fixed offsets between joint origins and the travel of prismatic joints, then
    the object's own extent from its joint origin.
    """
    model = robot.model
    root = model.jointPlacements[1].translation
    reach = np.zeros(model.njoints)
    for j in range(1, model.njoints):
        offset = (
            0.0 if model.parents[j] == 0 else np.linalg.norm(model.jointPlacements[j].translation)
        )
        k = j - 1
        travel = (
            max(abs(robot.limits.lower[k]), abs(robot.limits.upper[k]))
            if robot.is_prismatic[k]
            else 0.0
        )
        reach[j] = reach[model.parents[j]] + offset + travel
    radii = []
    for obj in geometry.geometryObjects:
        bounds = body_bounds(obj.geometry, obj.placement)
        extent = float(np.max(np.linalg.norm(bounds.ends, axis=1))) + bounds.outer
        radii.append(reach[obj.parentJoint] + extent)
    return np.tile(root, (len(radii), 1)), np.array(radii)


@dataclass(frozen=True)
class PairTable:
    """The candidate (body, solid-or-body) pairs of a geometry model, grouped into
    monitored pairs. Arrays have one entry per collision pair of ``geometry``."""

    names: tuple[str, ...]  # monitored pair names, (P,)
    group: np.ndarray  # monitored pair of each collision pair, (C,)
    body: np.ndarray  # geometry index of the robot body (the pair's first), (C,)
    other: np.ndarray  # geometry index of the other side (scene solid or robot body), (C,)
    is_self: np.ndarray  # both sides are robot bodies, (C,)


class DistanceEngine:
    """Monitored distances between a placed robot, its payload and a scene, through coal.

    ``robot`` must already stand in the world frame (``robot.placed(scene.base_pose)``);
    ``detection_distance`` (m) decides which pairs get a row dd/dq. A pair whose lower bound
    is within ``exact_within`` (m) gets its exact distance; a farther one is measured to the
    one solid of smallest lower bound only, an upper bound of its distance flagged
    ``exact = False`` in the report.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        detection_distance: float = 0.10,
        exact_within: float = 0.30,
        with_payload: bool = True,
    ) -> None:
        if not detection_distance > 0.0:
            raise InputError(f"detection_distance must be > 0 m, got {detection_distance}")
        if not exact_within >= detection_distance:
            raise InputError(
                f"exact_within must be >= detection_distance ({detection_distance} m), "
                f"got {exact_within}"
            )
        self.robot = robot
        self.scene = scene
        self.detection_distance = float(detection_distance)
        self.exact_within = float(exact_within)
        self.geometry = robot.geometry.copy()
        self.n_bodies = self.geometry.ngeoms
        if with_payload:
            self.geometry.addGeometryObject(payload_object(robot, scene.payload))
            self.n_bodies += 1
        self.solids: list[Solid] = []
        self.solid_part: list[str] = []
        for part in scene.parts:
            for k, solid in enumerate(part.solids):
                self.geometry.addGeometryObject(
                    pin.GeometryObject(
                        f"{part.name}.{k}", 0, 0, pin.SE3.Identity(), convex_shape(solid)
                    )
                )
                self.solids.append(solid)
                self.solid_part.append(part.name)
        self.pairs = self._build_pairs()
        self.geometry_data = pin.GeometryData(self.geometry)
        for request in self.geometry_data.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
        identity = pin.SE3.Identity()
        bounds = [body_bounds(o.geometry, identity) for o in self.body_objects()]
        self._ends = np.array([b.ends for b in bounds])  # (B, 2, 3) in geometry frames
        self._outer = np.array([b.outer for b in bounds])
        self._inner = np.array([np.nan if b.inner is None else b.inner for b in bounds])
        self._centres = np.array([s.centre for s in self.solids])[self._scene_solid_index()]
        self._radii = np.array([s.radius for s in self.solids])[self._scene_solid_index()]
        # collision pairs of a monitored pair are contiguous: per-pair minima by reduceat
        assert np.all(np.diff(self.pairs.group) >= 0)
        self._group_starts = np.searchsorted(self.pairs.group, np.arange(len(self.names)))
        self._self_groups = self.pairs.is_self[self._group_starts]  # measured exactly always
        self._active = np.zeros(len(self.pairs.group), dtype=bool)
        for k in range(len(self.pairs.group)):
            self.geometry_data.deactivateCollisionPair(k)

    @property
    def names(self) -> tuple[str, ...]:
        return self.pairs.names

    def body_objects(self) -> list[pin.GeometryObject]:
        return [self.geometry.geometryObjects[i] for i in range(self.n_bodies)]

    def _scene_solid_index(self) -> np.ndarray:
        """For every collision pair, the index of its scene solid (0 for self pairs)."""
        return np.where(self.pairs.is_self, 0, self.pairs.other - self.n_bodies)

    def _build_pairs(self) -> PairTable:
        objects = self.body_objects()
        centres, reach = reach_balls(self.robot, self.geometry)
        payload = objects[-1] if self.n_bodies > self.robot.geometry.ngeoms else None
        names: dict[str, int] = {}
        rows: list[tuple[int, int, int, bool]] = []

        def add(body: int, other: int, name: str, is_self: bool) -> None:
            group = names.setdefault(name, len(names))
            self.geometry.addCollisionPair(pin.CollisionPair(body, other))
            rows.append((group, body, other, is_self))

        for b, obj in enumerate(objects):
            for s, solid in enumerate(self.solids):
                gap = np.linalg.norm(solid.centre - centres[b]) - reach[b] - solid.radius
                if gap <= self.detection_distance:
                    add(b, self.n_bodies + s, f"{obj.name}/{self.solid_part[s]}", False)
        if payload is not None:
            holder = payload.parentJoint
            adjacent = {holder, self.robot.model.parents[holder]}
            for b, obj in enumerate(objects[:-1]):
                if obj.parentJoint not in adjacent:
                    add(self.n_bodies - 1, b, f"{payload.name}/{obj.name}", True)
        table = np.array(rows, dtype=int).reshape(-1, 4)
        return PairTable(
            tuple(names), table[:, 0], table[:, 1], table[:, 2], table[:, 3].astype(bool)
        )

    def compute(self, q: object) -> DistanceReport:
        """Distances of every monitored pair at configuration ``q`` (shape ``(n,)``)."""
        q = self.robot.check_q(q)
        model, data, gdata = self.robot.model, self.robot.data, self.geometry_data
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, self.geometry, gdata)
        self._activate(self._candidates())
        pin.computeDistances(self.geometry, gdata)
        best = self._nearest_per_pair()
        results = [gdata.distanceResults[int(k)] for k in best]
        distance = np.array([r.min_distance for r in results])
        point_body = np.array([r.getNearestPoint1() for r in results]).reshape(-1, 3)
        point_other = np.array([r.getNearestPoint2() for r in results]).reshape(-1, 3)
        normal = np.array([r.normal for r in results]).reshape(-1, 3)
        near = np.flatnonzero(distance < self.detection_distance)
        rows = np.zeros((near.size, self.robot.n))
        if near.size:
            pin.computeJointJacobians(model, data, q)
            for i, g in enumerate(near):
                k = best[g]
                rows[i] = normal[g] @ self._relative_jacobian(k, point_body[g], point_other[g])
        return DistanceReport(
            self.names,
            distance,
            point_body,
            point_other,
            normal,
            near,
            rows,
            self._exact.copy(),
            best,
        )

    def _relative_jacobian(self, pair: int, p_body: np.ndarray, p_other: np.ndarray) -> np.ndarray:
        """3 x n: velocity of the other witness point minus that of the body's."""
        body = self.geometry.geometryObjects[int(self.pairs.body[pair])]
        jac = -self._point_jacobian(body.parentJoint, p_body)
        if self.pairs.is_self[pair]:
            other = self.geometry.geometryObjects[int(self.pairs.other[pair])]
            jac += self._point_jacobian(other.parentJoint, p_other)
        return jac

    def _point_jacobian(self, joint: int, point: np.ndarray) -> np.ndarray:
        """3 x n world Jacobian of ``point`` (m, world) fixed to ``joint``'s body."""
        model, data = self.robot.model, self.robot.data
        jac = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
        r = point - data.oMi[joint].translation
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        return jac[:3] - skew @ jac[3:]

    def _candidates(self) -> np.ndarray:
        """Boolean mask of the collision pairs that may hold their monitored pair's minimum."""
        pairs = self.pairs
        placements = [self.geometry_data.oMg[b] for b in range(self.n_bodies)]
        rot = np.array([m.rotation for m in placements])
        trans = np.array([m.translation for m in placements])
        ends = np.einsum("bij,bkj->bki", rot, self._ends) + trans[:, None, :]
        a, b = ends[pairs.body, 0], ends[pairs.body, 1]
        axis = b - a
        t = np.einsum("ij,ij->i", self._centres - a, axis) / np.maximum(
            np.einsum("ij,ij->i", axis, axis), 1e-300
        )
        closest = a + np.clip(t, 0.0, 1.0)[:, None] * axis
        d_seg = np.linalg.norm(closest - self._centres, axis=1)
        outer, inner = self._outer[pairs.body], self._inner[pairs.body]
        lower = d_seg - outer - self._radii
        far = np.maximum(
            np.linalg.norm(a - self._centres, axis=1), np.linalg.norm(b - self._centres, axis=1)
        )
        upper = np.where(np.isnan(inner), far + outer, np.maximum(d_seg - inner, 0.0))
        best_upper = np.minimum.reduceat(upper, self._group_starts)[pairs.group]
        best_lower = np.minimum.reduceat(lower, self._group_starts)
        self._exact = (best_lower <= self.exact_within) | self._self_groups
        exact = self._exact[pairs.group] & (lower <= best_upper + 1e-12)
        return pairs.is_self | exact | (lower <= best_lower[pairs.group])

    def _activate(self, wanted: np.ndarray) -> None:
        for k in np.flatnonzero(wanted != self._active):
            if wanted[k]:
                self.geometry_data.activateCollisionPair(int(k))
            else:
                self.geometry_data.deactivateCollisionPair(int(k))
        self._active = wanted

    def _nearest_per_pair(self) -> np.ndarray:
        """Per monitored pair, the index of its active collision pair nearest in distance."""
        active = np.flatnonzero(self._active)
        results = self.geometry_data.distanceResults
        values = np.array([results[int(k)].min_distance for k in active])
        groups = self.pairs.group[active]
        pick = active[_first_per_group(values, groups)]
        return pick[np.argsort(self.pairs.group[pick])]


def _first_per_group(values: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Boolean mask picking, in every group, the entry of smallest value (ties: first)."""
    order = np.lexsort((values, groups))
    first = np.ones(order.size, dtype=bool)
    first[1:] = groups[order][1:] != groups[order][:-1]
    mask = np.zeros(values.size, dtype=bool)
    mask[order[first]] = True
    return mask
