"""The broad phase: cheap bounds that pick which collision pairs of a monitored pair are worth
measuring (its arrays; the arithmetic is in :class:`dampath.kernels.Lookout`, and
:func:`dampath.kernels.reference.look` in numpy)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from dampath.distances.pairs import PairTable
from dampath.distances.shapes import body_bounds
from dampath.scene import Solid


class BroadPhase:
    """Bounds of scene collision pairs from a core segment and a bounding sphere.

    For a body with core segment [a, b] and a solid with centre c and radius r_s, with
    d_seg the distance from c to the segment: every point of the pair is at least
    ``lower = d_seg - outer - r_s`` apart, and the pair is at most
    ``upper = max(d_seg - inner, 0)`` apart (c lies inside the solid, the inner ball around
    the segment inside the body; a body with no inner ball uses its far end instead).

    A monitored pair whose best lower bound is beyond detection + margin is far; otherwise
    its candidates are the collision pairs whose lower bound is within its best upper bound
    + band + margin (no other can be within band + margin of its nearest).
    """

    def __init__(
        self,
        bodies: list[pin.GeometryObject],
        solids: list[Solid],
        pairs: PairTable,
    ) -> None:
        count = int(np.sum(~pairs.is_self))  # scene pairs come first
        identity = pin.SE3.Identity()
        bounds = [body_bounds(o.geometry, identity) for o in bodies]
        self.ends = np.ascontiguousarray([b.ends for b in bounds], dtype=float)  # (B, 2, 3)
        self.body = pairs.body[:count].astype(np.int64)
        self.outer = np.array([b.outer for b in bounds])[self.body]
        self.inner = np.array([np.nan if b.inner is None else b.inner for b in bounds])[self.body]
        solid = pairs.other[:count] - len(bodies)
        self.centres = np.ascontiguousarray(
            np.array([s.centre for s in solids]).reshape(-1, 3)[solid]
        )
        self.radii = np.array([s.radius for s in solids])[solid]

    def arrays(self) -> tuple[np.ndarray, ...]:
        """Per scene collision pair: its body's core segment ``ends`` (per body, (B, 2, 3)),
        ``body``, ``outer`` and ``inner`` radii, the solid's ``centres`` (k, 3) and ``radii``:
        what :class:`dampath.kernels.Lookout` bounds the due pairs with."""
        return self.ends, self.body, self.outer, self.inner, self.centres, self.radii
