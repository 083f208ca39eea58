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

    Per monitored pair: ``distance`` (P,), ``point_body`` and ``point_other`` (P, 3),
    ``normal`` (P, 3) unit, from the body towards the other side; ``exact`` (P,), False for
    far pairs measured to one solid only (an upper bound); ``source`` (P,), the collision
    pair (index in ``engine.geometry``) of the nearest solid.

    Per *contact*, a collision pair closer than the detection distance and within the seam
    band of its monitored pair's minimum: ``contact_pair`` (k,) its index, ``contact_group``
    (k,) its monitored pair, ``contact_distance`` (k,) and ``rows`` (k, n) its dd/dq.
    """

    names: tuple[str, ...]
    distance: np.ndarray
    point_body: np.ndarray
    point_other: np.ndarray
    normal: np.ndarray
    exact: np.ndarray
    source: np.ndarray
    contact_pair: np.ndarray
    contact_group: np.ndarray
    contact_distance: np.ndarray
    rows: np.ndarray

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
    """The collision pairs of an engine's geometry model, grouped into monitored pairs.

    Arrays have one entry per collision pair (C,): scene pairs first, then the payload's
    pairs with links (``is_self``). Pairs of one monitored pair are contiguous.
    """

    names: tuple[str, ...]  # monitored pair names, (P,)
    group: np.ndarray  # monitored pair of each collision pair, (C,)
    body: np.ndarray  # geometry index of the robot body (the pair's first), (C,)
    other: np.ndarray  # geometry index of the other side (scene solid or robot body), (C,)
    is_self: np.ndarray  # both sides are robot bodies, (C,)


class BroadPhase:
    """Per call, the scene pairs that may hold their monitored pair's minimum distance.

    For a body with core segment [a, b] and a solid with centre c and radius r_s, with
    d_seg the distance from c to the segment: every point of the pair is at least
    ``lower = d_seg - outer - r_s`` apart, and the pair is at most
    ``upper = max(d_seg - inner, 0)`` apart (c lies inside the solid, the inner ball around
    the segment inside the body). A solid whose ``lower`` exceeds the best ``upper`` of its
    monitored pair by more than ``band`` cannot be within ``band`` of the nearest. A
    monitored pair whose best ``lower`` is beyond ``exact_within`` keeps only the solid of
    smallest ``lower``.
    """

    def __init__(
        self,
        bodies: list[pin.GeometryObject],
        solids: list[Solid],
        pairs: PairTable,
        exact_within: float,
        band: float = 0.0,
    ) -> None:
        scene = ~pairs.is_self
        self.count = int(scene.sum())  # scene pairs come first
        identity = pin.SE3.Identity()
        bounds = [body_bounds(o.geometry, identity) for o in bodies]
        self.body = pairs.body[: self.count]
        self.ends = np.array([b.ends for b in bounds])  # (B, 2, 3), geometry frames
        self.outer = np.array([b.outer for b in bounds])[self.body]
        self.inner = np.array([np.nan if b.inner is None else b.inner for b in bounds])[self.body]
        solid = pairs.other[: self.count] - len(bodies)
        self.centres = np.array([s.centre for s in solids])[solid].T.copy()  # (3, count)
        self.radii = np.array([s.radius for s in solids])[solid]
        group = pairs.group[: self.count]
        self.starts = np.flatnonzero(np.diff(group, prepend=-1))  # first pair of each group
        self.groups = group[self.starts]
        self.index = np.cumsum(np.diff(group, prepend=-1) != 0) - 1  # group order per pair
        self.exact_within = exact_within
        self.band = band

    def select(self, placements: list[pin.SE3]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mask (count,) of scene pairs to measure, the monitored pairs they belong to
        (per group start), and whether each of those will be exact.

        Arithmetic runs on 1-D coordinate arrays: gathers and row reductions of (k, 3)
        arrays cost several times more in numpy.
        """
        rot = np.array([m.rotation for m in placements])
        trans = np.array([m.translation for m in placements])
        ends = np.einsum("bij,bkj->kib", rot, self.ends) + trans.T[None]  # (2, 3, B)
        a = [ends[0, i].take(self.body) - self.centres[i] for i in range(3)]  # centre to a
        axis = [ends[1, i].take(self.body) - ends[0, i].take(self.body) for i in range(3)]
        along = -(a[0] * axis[0] + a[1] * axis[1] + a[2] * axis[2])
        length2 = axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]
        t = np.minimum(np.maximum(along / np.maximum(length2, 1e-300), 0.0), 1.0)
        d_seg = np.sqrt(sum((a[i] + t * axis[i]) ** 2 for i in range(3)))
        lower = d_seg - self.outer - self.radii
        far = np.sqrt(
            np.maximum(
                sum(a[i] ** 2 for i in range(3)), sum((a[i] + axis[i]) ** 2 for i in range(3))
            )
        )
        upper = np.where(np.isnan(self.inner), far + self.outer, np.maximum(d_seg - self.inner, 0))
        best_lower = np.minimum.reduceat(lower, self.starts)
        best_upper = np.minimum.reduceat(upper, self.starts)
        exact = best_lower <= self.exact_within
        index = self.index
        keep = exact[index] & (lower <= best_upper[index] + self.band + 1e-12)
        return keep | (lower <= best_lower[index]), self.groups, exact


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
        seam_band: float = 0.005,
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
        self.seam_band = float(seam_band)
        self.geometry = robot.geometry.copy()
        if with_payload:
            self.geometry.addGeometryObject(payload_object(robot, scene.payload))
        self.n_bodies = self.geometry.ngeoms
        self._joint = np.array([o.parentJoint for o in self.geometry.geometryObjects])
        self.solids = [solid for part in scene.parts for solid in part.solids]
        self.solid_part = [part.name for part in scene.parts for _ in part.solids]
        for k, solid in enumerate(self.solids):
            name = f"{self.solid_part[k]}.{k}"
            self.geometry.addGeometryObject(
                pin.GeometryObject(name, 0, 0, pin.SE3.Identity(), convex_shape(solid))
            )
        self.pairs = self._build_pairs(has_payload=with_payload)
        self.geometry_data = pin.GeometryData(self.geometry)
        for request in self.geometry_data.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
        # Proxies to coal's results, taken once: they follow every computeDistances, and
        # indexing a Python list is ~9x faster than indexing the bound std::vector.
        self._results = list(self.geometry_data.distanceResults)
        self.broad_phase = BroadPhase(
            self.body_objects(), self.solids, self.pairs, exact_within, self.seam_band
        )
        self._active = self.pairs.is_self.copy()  # payload-to-link pairs: always measured
        for k in np.flatnonzero(~self._active):
            self.geometry_data.deactivateCollisionPair(int(k))

    @property
    def names(self) -> tuple[str, ...]:
        return self.pairs.names

    def body_objects(self) -> list[pin.GeometryObject]:
        """The robot's geometry objects, links then payload (geometry indices 0..B-1)."""
        return [self.geometry.geometryObjects[i] for i in range(self.n_bodies)]

    def _build_pairs(self, has_payload: bool) -> PairTable:
        """Pairs every body with the solids in its reach and the payload with non-adjacent
        links (see the module docstring)."""
        objects = self.body_objects()
        centres, reach = reach_balls(self.robot, self.geometry)
        solid_centres = np.array([s.centre for s in self.solids])
        solid_radii = np.array([s.radius for s in self.solids])
        names: dict[str, int] = {}
        rows: list[tuple[int, int, int, bool]] = []

        def add(body: int, other: int, name: str, is_self: bool) -> None:
            self.geometry.addCollisionPair(pin.CollisionPair(body, other))
            rows.append((names.setdefault(name, len(names)), body, other, is_self))

        for b, obj in enumerate(objects):
            gaps = np.linalg.norm(solid_centres - centres[b], axis=1) - reach[b] - solid_radii
            for s in np.flatnonzero(gaps <= self.detection_distance):
                add(b, self.n_bodies + int(s), f"{obj.name}/{self.solid_part[s]}", False)
        if has_payload:
            payload = objects[-1]
            adjacent = {payload.parentJoint, self.robot.model.parents[payload.parentJoint]}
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
        pin.computeJointJacobians(self.robot.model, self.robot.data, q)
        return self.compute_current()

    def compute_current(self) -> DistanceReport:
        """Distances at the configuration of the robot's data, where
        ``pinocchio.computeJointJacobians`` has run (placements and joint Jacobians)."""
        model, data, gdata = self.robot.model, self.robot.data, self.geometry_data
        pin.updateGeometryPlacements(model, data, self.geometry, gdata)
        placements = [gdata.oMg[b] for b in range(self.n_bodies)]
        scene_mask, groups, group_exact = self.broad_phase.select(placements)
        wanted = self.pairs.is_self.copy()
        wanted[: scene_mask.size] = scene_mask
        self._activate(wanted)
        pin.computeDistances(self.geometry, gdata)
        active = np.flatnonzero(self._active)
        results = self._results
        values = np.array([results[k].min_distance for k in active.tolist()])
        best = self._nearest_per_pair(active, values)
        nearest = [results[k] for k in best.tolist()]
        distance = np.array([r.min_distance for r in nearest])
        exact = np.ones(len(self.names), dtype=bool)
        exact[groups] = group_exact
        group = self.pairs.group[active]
        is_contact = (values < self.detection_distance) & (
            values <= distance[group] + self.seam_band
        )
        contacts = active[is_contact]
        rows = self._rows(contacts)
        return DistanceReport(
            names=self.names,
            distance=distance,
            point_body=np.array([r.getNearestPoint1() for r in nearest]).reshape(-1, 3),
            point_other=np.array([r.getNearestPoint2() for r in nearest]).reshape(-1, 3),
            normal=np.array([r.normal for r in nearest]).reshape(-1, 3),
            exact=exact,
            source=best,
            contact_pair=contacts,
            contact_group=group[is_contact],
            contact_distance=values[is_contact],
            rows=rows,
        )

    def pair_name(self, pair: int) -> str:
        """``body/solid`` name of a collision pair, e.g. ``link3/bowl.123``."""
        objects = self.geometry.geometryObjects
        body, other = objects[int(self.pairs.body[pair])], objects[int(self.pairs.other[pair])]
        return f"{body.name}/{other.name}"

    def _rows(self, contacts: np.ndarray) -> np.ndarray:
        """dd/dq (k, n) of the contact collision pairs: ``n^T (J_other(p_other) -
        J_body(p_body))``, the other side's term only for payload-to-link pairs."""
        found = [self._results[k] for k in contacts.tolist()]
        normal = np.array([r.normal for r in found]).reshape(-1, 3)
        p_body = np.array([r.getNearestPoint1() for r in found]).reshape(-1, 3)
        rows = -self._point_rows(self._joint[self.pairs.body[contacts]], p_body, normal)
        own = self.pairs.is_self[contacts]
        if own.any():
            p_other = np.array([found[i].getNearestPoint2() for i in np.flatnonzero(own)])
            joints = self._joint[self.pairs.other[contacts[own]]]
            rows[own] += self._point_rows(joints, p_other, normal[own])
        return rows

    def _point_rows(
        self, joints: np.ndarray, points: np.ndarray, normals: np.ndarray
    ) -> np.ndarray:
        """``n^T J(p)`` (k, n) for points p (k, 3) fixed to ``joints`` (k,) along normals n:
        ``J(p) = J_v - [p - o]x J_w``, so ``n^T J(p) = n^T J_v - (n x (p - o))^T J_w``, one
        joint Jacobian per joint (Pinocchio's, world-aligned at the joint origin)."""
        model, data = self.robot.model, self.robot.data
        out = np.empty((len(joints), self.robot.n))
        if not len(joints):
            return out
        unique = np.unique(joints).tolist()
        origins = np.array([data.oMi[j].translation for j in unique])
        arm = points - origins[np.searchsorted(unique, joints)]
        n, r = normals.T, arm.T  # n x r, by components: np.cross costs more on small arrays
        moment = np.column_stack(
            [n[1] * r[2] - n[2] * r[1], n[2] * r[0] - n[0] * r[2], n[0] * r[1] - n[1] * r[0]]
        )
        for joint in unique:
            jac = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            jac = jac.reshape(6, -1)  # a one-joint model gets a (6,) vector from the binding
            pick = joints == joint
            out[pick] = normals[pick] @ jac[:3] - moment[pick] @ jac[3:]
        return out

    def _activate(self, wanted: np.ndarray) -> None:
        """Switch coal's active flags to ``wanted``, touching only the pairs that change."""
        for k in np.flatnonzero(wanted != self._active):
            if wanted[k]:
                self.geometry_data.activateCollisionPair(int(k))
            else:
                self.geometry_data.deactivateCollisionPair(int(k))
        self._active = wanted

    def _nearest_per_pair(self, active: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Per monitored pair (in order), the active collision pair of smallest distance."""
        groups = self.pairs.group[active]
        order = np.lexsort((values, groups))  # by group, then by distance
        first = np.ones(order.size, dtype=bool)
        first[1:] = groups[order][1:] != groups[order][:-1]
        return active[order[first]]


def payload_clearance(scene: Scene, pose: np.ndarray) -> tuple[str, float]:
    """The scene part nearest to the payload box held at tool pose ``pose`` (4x4, world),
    and the signed distance (m): negative when the payload would be inside it."""
    box = coal.Box(*scene.payload.size)
    placed = pose @ scene.payload.placement()
    transform = coal.Transform3s(placed[:3, :3], placed[:3, 3])
    request, identity = coal.DistanceRequest(), coal.Transform3s()
    best = ("", np.inf)
    for part in scene.parts:
        for solid in part.solids:
            result = coal.DistanceResult()
            distance = coal.distance(box, transform, convex_shape(solid), identity, request, result)
            if distance < best[1]:
                best = (part.name, float(distance))
    return best
