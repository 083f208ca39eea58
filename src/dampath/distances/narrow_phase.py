"""The narrow phase: coal's exact distances of chosen collision pairs, in one native call."""

from __future__ import annotations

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
    solids; the collision pairs of ``pairs`` are added to it in their order, so collision
    pair k of the table is coal's pair k. Pairs are switched on only when asked for.
    """

    def __init__(self, geometry: pin.GeometryModel, n_bodies: int, pairs: PairTable) -> None:
        for body, other in zip(pairs.body.tolist(), pairs.other.tolist(), strict=True):
            geometry.addCollisionPair(pin.CollisionPair(body, other))
        self.geometry = geometry
        self.n_bodies = n_bodies
        self.data = distance_data(geometry)
        # Proxies to coal's results, taken once: they follow every computeDistances, and
        # indexing a Python list is ~9x faster than indexing the bound std::vector.
        self._results = list(self.data.distanceResults)
        self.active = np.zeros(len(pairs.group), dtype=bool)
        for k in range(len(pairs.group)):
            self.data.deactivateCollisionPair(k)
        self._indices = np.zeros(0, dtype=np.int64)
        self._listed: list[int] = []

    def place(self, model: pin.Model, data: pin.Data) -> None:
        """Update the shapes' placements from the kinematics in ``data``."""
        pin.updateGeometryPlacements(model, data, self.geometry, self.data)

    def measure(self, wanted: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Distances (m) of the collision pairs ``wanted`` (mask (C,); None: the same pairs
        as the last call): their indices, in index order, and their signed distances."""
        if wanted is not None:
            for k in np.flatnonzero(wanted != self.active).tolist():  # only those that change
                if wanted[k]:
                    self.data.activateCollisionPair(k)
                else:
                    self.data.deactivateCollisionPair(k)
            self.active = wanted
            self._indices = np.flatnonzero(wanted)
            self._listed = self._indices.tolist()
        pin.computeDistances(self.geometry, self.data)
        results = self._results
        return self._indices, np.array([results[k].min_distance for k in self._listed])

    def witnesses(
        self, pairs: np.ndarray, distances: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Witness points on the first and the second side (k, 3) and unit normals (k, 3),
        from the first towards the second, of measured collision pairs ``pairs`` (k,) at
        ``distances`` (k,): coal's second point is the first plus distance times normal
        (penetrations included), so only the first and the normal are read."""
        results = self._results
        read = np.array(
            [v for k in pairs.tolist() for v in (results[k].getNearestPoint1(), results[k].normal)]
        ).reshape(-1, 2, 3)
        first, normal = read[:, 0], read[:, 1]
        return first, first + distances[:, None] * normal, normal
