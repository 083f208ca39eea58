"""The narrow phase: coal's exact distances of chosen collision pairs, in one native call.

Two implementations with one interface: :class:`CoalNarrowPhase` reaches coal from C++
(``dampath.distances._coal``, built where the coal wheel's headers are found: setup.py)
and reads the witnesses there; :class:`NarrowPhase` goes through Pinocchio's
``computeDistances`` and reads coal's results through the bindings. Both make the same
calls of coal on the same shapes (one ``ComputeDistance`` and one request per pair, GJK to
``GJK_TOLERANCE`` from coal's fixed guess); :func:`narrow_phase` takes the first one
available. ``DAMPATH_NARROW=pinocchio`` forces the second.
"""

from __future__ import annotations

import os
import warnings

import coal
import numpy as np
import pinocchio as pin

from dampath.distances.pairs import PairTable

GJK_TOLERANCE = 1e-9  # m; coal's default is 1e-6


def distance_data(geometry: pin.GeometryModel) -> pin.GeometryData:
    """Pinocchio's data for ``geometry``, its distance requests set as the narrow phase's:
    GJK to ``GJK_TOLERANCE``, from coal's fixed initial guess."""
    data = pin.GeometryData(geometry)
    for request in data.distanceRequests:
        request.gjk_tolerance = GJK_TOLERANCE
        # Pinocchio starts GJK from the pair's last answer; from coal's fixed guess instead,
        # a distance depends on the placements alone, never on the calls before it (no cost
        # measured: docs/scene.md)
        request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            request.enable_cached_gjk_guess = False
    return data


class NarrowPhase:
    """Coal, through Pinocchio, over a geometry model of bodies and solids.

    ``geometry`` holds the robot's bodies first (``n_bodies`` of them), then the scene's
    solids, and the collision pairs of ``pairs`` in their order (:func:`narrow_phase`), so
    collision pair k of the table is coal's pair k. Pairs are switched on only when asked
    for.
    """

    def __init__(self, geometry: pin.GeometryModel, n_bodies: int, pairs: PairTable) -> None:
        self.geometry = geometry
        self.n_bodies = n_bodies
        self.data = distance_data(geometry)
        # Proxies to coal's results, taken once: they follow every computeDistances, and
        # indexing a Python list is ~9x faster than indexing the bound std::vector.
        self._results = list(self.data.distanceResults)
        self.active = np.zeros(len(pairs.group), dtype=bool)  # the pairs switched on
        self.measured = np.zeros(0, dtype=np.int64)  # the pairs of the last measure
        for k in range(len(pairs.group)):
            self.data.deactivateCollisionPair(k)

    def place(self, model: pin.Model, data: pin.Data, poses: np.ndarray) -> None:
        """Update the shapes' placements from the kinematics in ``data`` (``poses``, the
        bodies' world poses (B, 4, 4), are the same placements; unused here)."""
        pin.updateGeometryPlacements(model, data, self.geometry, self.data)

    def measure(self, pairs: np.ndarray) -> np.ndarray:
        """Signed distances (m) of the collision pairs ``pairs`` (indices, increasing)."""
        wanted = np.zeros(self.active.size, dtype=bool)
        wanted[pairs] = True
        for k in np.flatnonzero(wanted != self.active).tolist():  # only those that change
            if wanted[k]:
                self.data.activateCollisionPair(k)
            else:
                self.data.deactivateCollisionPair(k)
        self.active, self.measured = wanted, pairs
        pin.computeDistances(self.geometry, self.data)
        results = self._results
        return np.array([results[k].min_distance for k in pairs.tolist()], dtype=float)

    def witnesses(self, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Witness points on the first and the second side (k, 3) and unit normals (k, 3),
        from the first towards the second, of measured collision pairs ``pairs`` (k,): coal's
        second point is the first plus distance times normal (penetrations included), so
        only the first, the normal and the distance are read."""
        results = self._results
        read = np.array(
            [v for k in pairs.tolist() for v in (results[k].getNearestPoint1(), results[k].normal)]
        ).reshape(-1, 2, 3)
        first, normal = read[:, 0], read[:, 1]
        distances = np.array([results[k].min_distance for k in pairs.tolist()], dtype=float)
        return first, first + distances[:, None] * normal, normal


class CoalNarrowPhase:
    """coal from C++ over the shapes of ``geometry`` (the robot's ``n_bodies`` bodies first,
    then the scene's solids, which stand at the identity) and the collision pairs of
    ``pairs``, with :class:`NarrowPhase`'s interface; the bodies' world poses come with
    :meth:`place`."""

    def __init__(self, geometry: pin.GeometryModel, n_bodies: int, pairs: PairTable) -> None:
        from dampath.distances import _coal

        self.geometry, self.n_bodies = geometry, n_bodies
        self.core = _coal.Pairs()
        for k in range(geometry.ngeoms):
            _add_shape(self.core, geometry.geometryObjects[k].geometry)
        for body, other in zip(pairs.body.tolist(), pairs.other.tolist(), strict=True):
            self.core.pair(body, other, GJK_TOLERANCE)
        self.measured = np.zeros(0, dtype=np.int64)  # the pairs of the last measure
        self._poses = np.tile(np.eye(4), (n_bodies, 1, 1))

    def place(self, model: pin.Model, data: pin.Data, poses: np.ndarray) -> None:
        """The bodies' world poses ``poses`` (B, 4, 4) for the next measure."""
        self._poses = np.ascontiguousarray(poses, dtype=float)

    def measure(self, pairs: np.ndarray) -> np.ndarray:
        """As :meth:`NarrowPhase.measure`."""
        self.measured = pairs
        return self.core.measure(self._poses, pairs)

    def witnesses(self, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`NarrowPhase.witnesses`."""
        return self.core.witnesses(pairs)


def _add_shape(core: object, shape: coal.CollisionGeometry) -> None:
    """Add to ``core`` the C++ twin of a coal shape, or NotImplementedError."""
    if isinstance(shape, coal.Sphere):
        core.sphere(shape.radius)
    elif isinstance(shape, coal.Capsule):
        core.capsule(shape.radius, 2.0 * shape.halfLength)
    elif isinstance(shape, coal.Cylinder):
        core.cylinder(shape.radius, 2.0 * shape.halfLength)
    elif isinstance(shape, coal.Box):
        core.box(*(2.0 * np.asarray(shape.halfSide, dtype=float)).tolist())
    elif type(shape) is coal.Convex:
        points = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
        triangles = [shape.polygons(i) for i in range(shape.num_polygons)]
        faces = np.array([[t[0], t[1], t[2]] for t in triangles], dtype=np.int64).reshape(-1, 3)
        core.convex(np.ascontiguousarray(points), faces)
    else:
        raise NotImplementedError(f"no C++ twin for coal.{type(shape).__name__}")


def cpp_available() -> bool:
    """Whether the C++ narrow phase is built, against the coal in use."""
    try:
        from dampath.distances import _coal
    except ImportError:
        return False
    return coal.__version__ == _coal.BUILT_WITH


def cpp_chosen() -> bool:
    """Whether engines take the C++ narrow phase: available, and not refused by
    ``DAMPATH_NARROW=pinocchio``."""
    return os.environ.get("DAMPATH_NARROW") != "pinocchio" and cpp_available()


def narrow_phase(
    geometry: pin.GeometryModel, n_bodies: int, pairs: PairTable
) -> NarrowPhase | CoalNarrowPhase:
    """The C++ narrow phase when it is available and holds every shape of ``geometry``;
    else Pinocchio's. The collision pairs of ``pairs`` are added to ``geometry`` first, in
    their order (the model then holds what either one measures)."""
    for body, other in zip(pairs.body.tolist(), pairs.other.tolist(), strict=True):
        geometry.addCollisionPair(pin.CollisionPair(body, other))
    if cpp_chosen():
        try:
            return CoalNarrowPhase(geometry, n_bodies, pairs)
        except NotImplementedError:  # a shape with no C++ twin
            pass
    return NarrowPhase(geometry, n_bodies, pairs)
