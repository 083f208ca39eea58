"""Distances between the robot and the scene: monitored pairs, the broad and narrow phases,
and the rows dd/dq, composed by :class:`DistanceEngine`."""

from dampath.clearance import DistanceReport
from dampath.distances.engine import DistanceEngine
from dampath.distances.shapes import convex_shape, payload_clearance

__all__ = [
    "DistanceEngine",
    "DistanceReport",
    "convex_shape",
    "payload_clearance",
]
