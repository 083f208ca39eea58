"""Monitored pairs and the collision pairs behind them, filtered once when an engine is built.

A *monitored pair* is a robot body against a scene part (``link3/bowl``), the payload
against a link (``dam_segment/link2``) or a link against a link (``link3/link5``). Their
list depends only on the robot's bodies and the scene's part names, never on how a part is
tiled into solids: every body against every part in scene order (bodies fixed to the world,
such as a URDF's base link, cannot move and are left out), then the self pairs of
:func:`self_pairs`. A *collision pair* is one body against one solid (or against one other
body); a monitored pair's distance is the smallest over its collision pairs.

Filtering (``docs/scene.md``): a body and a solid that can never come within the detection
distance at any q inside the limits (reach balls) are not paired, so a monitored pair may
have no collision pair at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from dampath.distances.shapes import body_bounds
from dampath.robots.robot import Robot
from dampath.scene import Solid


@dataclass(frozen=True)
class PairTable:
    """Monitored pairs (P,) and collision pairs (C,).

    ``names`` (P,) the monitored pairs and ``reach`` (P,) a lower bound of each one's
    distance at any q inside the limits (m; from the reach balls, 0 for pairs of two robot
    bodies); per collision pair: ``group`` its monitored pair, ``body`` the robot body
    (geometry index), ``other`` the other side (geometry index of a solid, or of a body),
    ``is_self`` both sides are robot bodies. Collision pairs are sorted by group; scene pairs
    come first.
    """

    names: tuple[str, ...]
    reach: np.ndarray
    group: np.ndarray
    body: np.ndarray
    other: np.ndarray
    is_self: np.ndarray


def reach_balls(robot: Robot, bodies: list[pin.GeometryObject]) -> tuple[np.ndarray, np.ndarray]:
    """Per body, a ball (centre (3,), radius) that holds it at any q inside the limits.

    The centre is the root joint's origin; the radius adds, along the chain to the body's
    joint, the fixed offsets between joint origins and the travel of prismatic joints, then
    the body's own extent from its joint origin.
    """
    model = robot.model
    reach = np.zeros(model.njoints)
    for j in range(1, model.njoints):
        parent = model.parents[j]
        offset = 0.0 if parent == 0 else np.linalg.norm(model.jointPlacements[j].translation)
        k = model.joints[j].idx_q
        lo, hi = robot.limits.lower[k], robot.limits.upper[k]
        travel = max(abs(lo), abs(hi)) if robot.is_prismatic[k] else 0.0
        reach[j] = reach[parent] + offset + travel
    radii = []
    for obj in bodies:
        bounds = body_bounds(obj.geometry, obj.placement)
        extent = float(np.max(np.linalg.norm(bounds.ends, axis=1))) + bounds.outer
        radii.append(reach[obj.parentJoint] + extent)
    root = model.jointPlacements[1].translation
    return np.tile(root, (len(radii), 1)), np.array(radii)


def self_pairs(
    robot: Robot, bodies: list[pin.GeometryObject], payload: int | None, samples: int = 200
) -> list[tuple[int, int]]:
    """The pairs of robot bodies to monitor: the payload against every link, then every
    two links, in body order; but bodies on the same or adjacent joints (the distance
    between them is set by one joint), and pairs that touch at every one of ``samples``
    random configurations inside the limits (they meet at a joint through a link of no
    length, as the KAEROT's link 5 and link 7 do at the wrist: MoveIt's setup assistant
    leaves such "always in collision" pairs out the same way). Fixed bodies are left out."""
    model = robot.model

    def adjacent(a: int, b: int) -> bool:
        ja, jb = bodies[a].parentJoint, bodies[b].parentJoint
        return ja == jb or model.parents[ja] == jb or model.parents[jb] == ja

    moving = [b for b in range(len(bodies)) if bodies[b].parentJoint != 0]
    links = [b for b in moving if b != payload]
    candidates = [(payload, b) for b in links] if payload is not None else []
    candidates += [(a, b) for i, a in enumerate(links) for b in links[i + 1 :]]
    candidates = [(a, b) for a, b in candidates if not adjacent(a, b)]
    touching = _always_touching(robot, bodies, candidates, samples)
    return [pair for pair, always in zip(candidates, touching, strict=True) if not always]


def _always_touching(
    robot: Robot, bodies: list[pin.GeometryObject], pairs: list[tuple[int, int]], samples: int
) -> list[bool]:
    """Per pair, whether its bodies overlap at every sampled configuration (seeded). A
    pair found apart once is not measured again: after the first samples only the pairs
    that touch everywhere are left (the same answer, a fraction of the work)."""
    if not pairs:
        return []
    geometry = pin.GeometryModel()
    for obj in bodies:
        geometry.addGeometryObject(obj.copy())
    data = robot.model.createData()
    rng = np.random.default_rng(0)
    low, high = robot.limits.lower, robot.limits.upper
    left = list(range(len(pairs)))  # the pairs that have touched at every sample so far
    measured: list[int] = []
    for _ in range(samples):
        if measured != left:
            geometry.removeAllCollisionPairs()
            for k in left:
                geometry.addCollisionPair(pin.CollisionPair(*pairs[k]))
            geometry_data, measured = pin.GeometryData(geometry), list(left)
        q = rng.uniform(low, high)
        pin.computeDistances(robot.model, data, geometry, geometry_data, q)
        results = geometry_data.distanceResults
        left = [k for k, r in zip(measured, results, strict=True) if r.min_distance <= 0.0]
        if not left:
            break
    kept = set(left)
    return [k in kept for k in range(len(pairs))]


def build_pairs(
    robot: Robot,
    bodies: list[pin.GeometryObject],
    solids: list[Solid],
    solid_part: list[int],
    part_names: list[str],
    detection_distance: float,
    payload: int | None,
    riders: list[frozenset[str]] | None = None,
) -> PairTable:
    """The pair table of ``bodies`` (links, then the payload at index ``payload``) against
    ``solids`` (geometry indices after the bodies; ``solid_part`` the part index of each);
    ``riders[p]``: the bodies part p does not face (they run on it)."""
    count = len(bodies)
    riders = riders or [frozenset()] * len(part_names)
    moving = [b for b in range(count) if bodies[b].parentJoint != 0]
    group = np.full((count, len(part_names)), -1)  # monitored pair of (body, part)
    names = []
    for b in moving:
        for p, part in enumerate(part_names):
            if bodies[b].name not in riders[p]:
                group[b, p] = len(names)
                names.append(f"{bodies[b].name}/{part}")
    centres, reach = reach_balls(robot, bodies)
    solid_centres = np.array([s.centre for s in solids]).reshape(-1, 3)
    solid_radii = np.array([s.radius for s in solids])
    rows: list[tuple[int, int, int, bool]] = []
    lower = np.full(len(names), np.inf)
    part_of = np.array(solid_part, dtype=int)
    for b in moving:
        gaps = np.linalg.norm(solid_centres - centres[b], axis=1) - reach[b] - solid_radii
        faced = group[b, part_of] if len(part_of) else np.zeros(0, dtype=int)
        np.minimum.at(lower, faced[faced >= 0], gaps[faced >= 0])
        for s in np.flatnonzero((gaps <= detection_distance) & (faced >= 0)).tolist():
            rows.append((int(faced[s]), b, count + s, False))
    for a, b in self_pairs(robot, bodies, payload):
        rows.append((len(names), a, b, True))
        names.append(f"{bodies[a].name}/{bodies[b].name}")
    reach_lower = np.concatenate([np.maximum(lower, 0.0), np.zeros(len(names) - lower.size)])
    table = np.array(rows, dtype=int).reshape(-1, 4)
    group, body, other = (np.ascontiguousarray(table[:, i], dtype=np.int64) for i in range(3))
    return PairTable(tuple(names), reach_lower, group, body, other, table[:, 3].astype(bool))
