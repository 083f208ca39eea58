"""What the distance engine reports at one configuration: :class:`DistanceReport`, a plain
record of arrays that the tick's state, problem and results hold (below the engine)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(slots=True)  # not frozen: a frozen one costs ~1 us more per tick to build
class DistanceReport:
    """Distances of every monitored pair at one configuration (world frame, m).

    Per monitored pair (P,): ``distance``, exact where ``exact`` (the pair was measured at
    this call: always when it could be within the detection distance), else a guaranteed
    lower bound (for a pair out of reach everywhere in the limits, the bound of its reach).

    Per *contact*, a collision pair closer than the detection distance and within the seam
    band of its monitored pair's minimum (k,): ``contact_pair`` its index, ``contact_group``
    its monitored pair, ``contact_rank`` 1 for the pair's nearest solid, 2 for the next...,
    ``contact_distance``, the witness points ``contact_point_body`` and
    ``contact_point_other`` (k, 3), the unit ``contact_normal`` (k, 3) from the body towards
    the other side, and ``rows`` (k, n) its dd/dq.
    """

    names: tuple[str, ...]
    distance: np.ndarray
    exact: np.ndarray
    contact_pair: np.ndarray
    contact_group: np.ndarray
    contact_rank: np.ndarray
    contact_distance: np.ndarray
    contact_point_body: np.ndarray
    contact_point_other: np.ndarray
    contact_normal: np.ndarray
    rows: np.ndarray

    def minimum(self) -> tuple[str, float]:
        """The closest pair's name and its distance (m)."""
        k = int(np.argmin(self.distance))
        return self.names[k], float(self.distance[k])

    def per_part(self, parts: list[str]) -> dict[str, tuple[str, float]]:
        """For each scene part, and ``"robot"`` for payload-to-link pairs, the closest
        monitored pair and its distance (m)."""
        known = set(parts)
        best: dict[str, tuple[str, float]] = {}
        for name, distance in zip(self.names, self.distance.tolist(), strict=True):
            other = name.split("/", 1)[1]
            key = other if other in known else "robot"
            if key not in best or distance < best[key][1]:
                best[key] = (name, distance)
        return best
