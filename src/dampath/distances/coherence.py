"""Temporal coherence: how far a body has moved since a pair was last looked at.

The bound (``docs/scene.md``, "Temporal coherence"). A body b at pose (R, t) that was at
(R', t') when a pair was last looked at has moved each of its points x (in its own frame,
|x| <= rho_b) by

    |(R x + t) - (R' x + t')| <= |t - t'| + |R - R'|_2 rho_b,  |R - R'|_2 = |R - R'|_F / sqrt 2

(the difference of two rotations has singular values 2 sin(theta / 2) twice and 0). That
is the displacement between the two poses themselves, whatever the path between them; no
velocity bound is needed. Every point of b moves by at most delta_b, so its distance to a
fixed solid changes by at most delta_b, and the distance between two bodies by at most
delta_a + delta_b.

So a monitored pair that was farther than d at the last look is farther than ``d - delta``
now: it needs looking at again only when that could be within the detection distance. A
pair that is near keeps a *candidate set*, the collision pairs within ``margin`` of its
nearest at the last look; while delta <= margin / 2, no other collision pair of the
monitored pair can come within the seam band of its nearest (a pair outside the set was
more than ``margin`` farther, and the gap closes by at most 2 delta).
"""

from __future__ import annotations

import numpy as np

from dampath import kernels


class Coherence:
    """What the last look at each of P monitored pairs proved.

    ``body`` and ``other`` (P,) the geometry indices of a pair's robot bodies (``other`` -1
    for a scene pair) and ``extent`` (B,) each body's rho (m). A pair has one *side* per
    robot body; per side, the body's pose at the pair's last look (NaN: never looked). Per
    pair: ``lower`` a lower bound of its distance then (m), ``near`` whether it is tracked
    every tick through its candidate set.
    """

    def __init__(
        self, body: np.ndarray, other: np.ndarray, extent: np.ndarray, margin: float
    ) -> None:
        count = body.size
        two = np.flatnonzero(other >= 0)  # pairs of two robot bodies: a second side
        self.side_body = np.concatenate([body, other[two]]).astype(np.int64)
        self.side_group = np.concatenate([np.arange(count), two]).astype(np.int64)
        self.side_extent = extent[self.side_body]
        # the sides of pair g: g itself, and second[g] (-1: none)
        self.second = np.full(count, -1, dtype=np.int64)
        self.second[two] = count + np.arange(two.size)
        self.rotation = np.full((self.side_body.size, 3, 3), np.nan)
        self.translation = np.full((self.side_body.size, 3), np.nan)
        self.margin = margin
        self.lower = np.full(count, -np.inf)
        self.near = np.zeros(count, dtype=bool)

    def moved(self, rotations: np.ndarray, translations: np.ndarray) -> np.ndarray:
        """delta (P,): how far each pair's bodies have moved since its last look (m), from
        the bodies' poses now, (B, 3, 3) and (B, 3); NaN for a pair never looked at."""
        return kernels.displacement(
            rotations,
            translations,
            self.side_body,
            self.side_group,
            self.rotation,
            self.translation,
            self.side_extent,
            self.lower.size,
        )

    def due(self, delta: np.ndarray, detection: float, has_pairs: np.ndarray) -> np.ndarray:
        """Pairs to look at again (mask, among ``has_pairs``): never looked at, near ones that
        moved by more than half the margin, far ones that could now be within the detection
        distance."""
        return kernels.due(delta, self.near, self.lower, has_pairs, self.margin, detection)

    def looked(
        self,
        pairs: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray,
        lower: np.ndarray,
        near: np.ndarray | bool,
    ) -> None:
        """Record a look at ``pairs`` (indices), the bodies at the given poses."""
        if isinstance(near, bool):
            near = (np.ones if near else np.zeros)(pairs.size, dtype=bool)
        kernels.looked(
            pairs,
            np.asarray(lower, dtype=float),
            near,
            self.second,
            self.side_body,
            rotations,
            translations,
            self.rotation,
            self.translation,
            self.lower,
            self.near,
        )
