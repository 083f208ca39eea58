"""The distance engine: signed distances between the robot (links and payload) and the scene,
and their rows dd/dq, from a :class:`~dampath.state.TickState`.

Per call: the bodies are placed from the state's kinematics; the temporal-coherence bound
(:mod:`dampath.distances.coherence`) says which monitored pairs must be looked at again;
the broad phase bounds their collision pairs; coal measures, in one native call, the
candidates of the pairs that are near; every contact gets its row. Distances are signed
(negative when shapes overlap: minus the penetration depth); points and normals are in the
world frame (m).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from dampath import kernels
from dampath.clearance import DistanceReport
from dampath.distances.broad_phase import BroadPhase
from dampath.distances.coherence import Coherence
from dampath.distances.narrow_phase import narrow_phase
from dampath.distances.pairs import build_pairs
from dampath.distances.rows import contact_rows
from dampath.distances.shapes import body_bounds, kept_shape, payload_object
from dampath.errors import InputError, NumericalError, RobotModelError
from dampath.robots.robot import Robot
from dampath.scene import Scene
from dampath.state import TickState


def check_robot_in(robot: Robot, scene: Scene, where: str = "") -> None:
    """A robot in a scene with obstacles needs collision geometry: without it no distance
    could be measured, and every tick would pass through them (RobotModelError, prefixed
    with ``where``, the file, when given)."""
    if scene.parts and not robot.geometry.ngeoms:
        raise RobotModelError(
            f"{where + ': ' if where else ''}robot {robot.name!r} has no collision geometry, "
            f"so its distances to the scene's {len(scene.parts)} parts cannot be measured: "
            "give its links collision shapes (a URDF's <collision> elements)"
        )


class DistanceEngine:
    """Monitored distances between a placed robot, its payload and a scene, through coal.

    ``robot`` must already stand in the world frame (``robot.placed(scene.base_pose)``).
    Every monitored pair that could be within ``detection_distance`` (m) is measured exactly
    and its contacts get rows: its nearest solid, and every solid within ``seam_band`` (m) of
    it. A pair known to be farther is not measured: the report gives a lower bound of its
    distance. ``margin`` (m) is the coherence margin; ``coherent=False`` looks at every pair
    at every call (the reference the fast path is tested against).
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        detection_distance: float = 0.10,
        with_payload: bool = True,
        seam_band: float = 0.005,
        margin: float = 0.02,
        coherent: bool = True,
    ) -> None:
        if not detection_distance > 0.0:
            raise InputError(f"detection_distance must be > 0 m, got {detection_distance}")
        if not margin > 2.0 * seam_band:
            raise InputError(
                f"margin must exceed twice the seam band ({seam_band} m), got {margin}"
            )
        check_robot_in(robot, scene)
        self.robot, self.scene = robot, scene
        self.detection_distance, self.seam_band = float(detection_distance), float(seam_band)
        self.margin, self.coherent = float(margin), coherent
        geometry = robot.geometry.copy()
        payload = scene.payload if with_payload else None
        if payload is not None:
            geometry.addGeometryObject(payload_object(robot, payload))
        self.n_bodies = geometry.ngeoms
        bodies = [geometry.geometryObjects[i] for i in range(self.n_bodies)]
        self.solids = [solid for part in scene.parts for solid in part.solids]
        solid_part = [p for p, part in enumerate(scene.parts) for _ in part.solids]
        for k, solid in enumerate(self.solids):
            name = f"{scene.parts[solid_part[k]].name}.{k}"
            shape = kept_shape(solid)
            geometry.addGeometryObject(pin.GeometryObject(name, 0, 0, pin.SE3.Identity(), shape))
        self.pairs = build_pairs(
            robot,
            bodies,
            self.solids,
            solid_part,
            [part.name for part in scene.parts],
            self.detection_distance,
            self.n_bodies - 1 if payload is not None else None,
            [part.riders for part in scene.parts],
        )
        self.geometry = geometry
        self.narrow = narrow_phase(geometry, self.n_bodies, self.pairs)
        self.broad = BroadPhase(bodies, self.solids, self.pairs)
        self._joint = np.array([o.parentJoint for o in geometry.geometryObjects])
        self._body_joint = self._joint[: self.n_bodies]
        self._pair_joints = self._joint[np.stack([self.pairs.body, self.pairs.other])]  # (2, C)
        self._body_local = np.array([o.placement.homogeneous for o in bodies])  # (B, 4, 4)
        self._state: TickState | None = None
        self._setup_coherence(bodies)

    def forget(self) -> None:
        """Drop what the looks so far proved (the coherence bounds, the candidates, the
        records): the next call looks at every pair afresh, as a new engine's first does.
        The cache is exact, so no answer changes; a measurement that fails drops it, so
        that a failure can never leave a bound in it that does not hold."""
        self._setup_coherence(self.body_objects())

    def _setup_coherence(self, bodies: list[pin.GeometryObject]) -> None:
        """Per monitored pair: its collision pairs' range and its bodies; per body, the
        largest distance of its points from its origin."""
        pairs, count = self.pairs, len(self.pairs.names)
        groups = np.arange(count)
        self._start = np.searchsorted(pairs.group, groups, side="left").astype(np.int64)
        self._stop = np.searchsorted(pairs.group, groups, side="right").astype(np.int64)
        self._has_pairs = self._start < self._stop
        first = np.minimum(self._start, len(pairs.group) - 1)
        identity = pin.SE3.Identity()
        extent = np.array(
            [
                float(np.max(np.linalg.norm(b.ends, axis=1))) + b.outer
                for b in (body_bounds(o.geometry, identity) for o in bodies)
            ]
        )
        if len(pairs.group):
            body = pairs.body[first]
            other = np.where(pairs.is_self[first], pairs.other[first], -1)
        else:  # every monitored pair is out of reach everywhere: no collision pair at all
            body, other = np.zeros(count, dtype=np.int64), np.full(count, -1, dtype=np.int64)
        self.coherence = Coherence(body, other, extent, self.margin)
        empty = np.flatnonzero(~self._has_pairs)  # out of reach: their bound holds at any q
        zeros = (np.zeros((self.n_bodies, 3, 3)), np.zeros((self.n_bodies, 3)))
        self.coherence.looked(empty, *zeros, pairs.reach[empty], False)
        self._is_self_group = np.zeros(count, dtype=bool)
        self._is_self_group[pairs.group[pairs.is_self]] = True
        self._candidate_list = np.zeros(0, dtype=np.int64)  # the lookout's candidates
        # per collision pair: its distance at its last measurement, its body's pose then
        self.records = kernels.Records(pairs.body, pairs.is_self, pairs.group, extent, count)
        c = self.coherence
        self.lookout = kernels.Lookout(
            self._start,
            self._stop,
            self._is_self_group,
            self.broad.arrays(),
            (c.second, c.side_body, c.rotation, c.translation, c.lower, c.near),
            self.records,
            self.seam_band,
            self.margin,
            self.detection_distance,
            self.coherent,
        )

    @property
    def names(self) -> tuple[str, ...]:
        """The monitored pairs, ``body/part`` or ``payload/link``."""
        return self.pairs.names

    def body_objects(self) -> list[pin.GeometryObject]:
        """The robot's geometry objects, links then payload (geometry indices 0..B-1)."""
        return [self.geometry.geometryObjects[i] for i in range(self.n_bodies)]

    def pair_name(self, pair: int) -> str:
        """``body/solid`` name of a collision pair, e.g. ``link3/bowl.123``."""
        objects = self.geometry.geometryObjects
        body, other = objects[int(self.pairs.body[pair])], objects[int(self.pairs.other[pair])]
        return f"{body.name}/{other.name}"

    def compute(self, q: object) -> DistanceReport:
        """Distances of every monitored pair at configuration ``q`` (shape ``(n,)``)."""
        if self._state is None:
            self._state = TickState(self.robot)
        return self.measure(self._state.update(q))

    def measure(self, state: TickState) -> DistanceReport:
        """Distances at the configuration of ``state`` (a state of this engine's robot).
        A distance that is not finite is a NumericalError naming its pair; whatever ends a
        measurement early, the engine's cache is dropped (:meth:`forget`)."""
        if state.model is not self.robot.model:
            raise InputError("state belongs to another robot than this distance engine's")
        try:
            return self._measure(state)
        except BaseException:
            self.forget()
            raise

    def _checked(self, measured: np.ndarray, values: np.ndarray, q: np.ndarray) -> None:
        """NumericalError naming the first collision pair whose measured distance is not
        finite: a NaN would fall out of every comparison, and its rows with it."""
        if not kernels.bounded(values, math.inf):
            k = int(np.flatnonzero(~np.isfinite(values))[0])
            raise NumericalError(
                f"the distance of {self.pair_name(int(measured[k]))} is {values[k]} at "
                f"q = {np.round(q, 6).tolist()}"
            )

    def _measure(self, state: TickState) -> DistanceReport:
        poses = kernels.body_poses(state.poses, self._body_joint, self._body_local)  # world
        self.narrow.place(state.model, state.data, poses)
        placed = (poses[:, :3, :3], poses[:, :3, 3])
        delta = self.coherence.moved(*placed)
        if self.coherent:  # candidates that cannot be within the band of their nearest out
            due = self.coherence.due(delta, self.detection_distance, self._has_pairs)
            measured = self.records.skip(self._candidate_list, *placed, self.seam_band)
        else:
            due, measured = np.flatnonzero(self._has_pairs), self._candidate_list
        if due.size:  # the broad phase's bounds for them, in one call
            measured = self.lookout.look(due, *placed, measured)
            delta[due] = 0.0  # just looked at
        values = self.narrow.measure(measured)
        self._checked(measured, values, state.q)
        self.records.record(measured, values, *placed)
        summary = kernels.summary(
            measured,
            values,
            self.pairs.group,
            self.coherence.lower,  # the bound of a pair not measured
            delta,
            self._has_pairs,
            self.pairs.reach,
            self.detection_distance,
            self.seam_band,
        )
        group, d_min, distance, exact, contacts, contact_distance, contact_group, rank = summary
        if due.size:  # near (with candidates) or far, recorded so
            looked = (due, measured, values, group, d_min, *placed)
            self._candidate_list = self.lookout.settle(*looked)
        p_body, p_other, normal = self.narrow.witnesses(contacts)
        return DistanceReport(
            names=self.pairs.names,
            distance=distance,
            exact=exact,
            contact_pair=contacts,
            contact_group=contact_group,
            contact_rank=rank,
            contact_distance=contact_distance,
            contact_point_body=p_body,
            contact_point_other=p_other,
            contact_normal=normal,
            rows=self._rows(state, contacts, p_body, p_other, normal),
        )

    def _rows(
        self,
        state: TickState,
        contacts: np.ndarray,
        p_body: np.ndarray,
        p_other: np.ndarray,
        normal: np.ndarray,
    ) -> np.ndarray:
        """dd/dq (k, n) of the contact collision pairs."""
        body, other = self._pair_joints  # per collision pair: the body's, the other side's
        return contact_rows(state, body, other, contacts, p_body, p_other, normal)
