"""A joint-space path planner above the tick: RRT-connect (Kuffner and LaValle, 2000) with
random shortcuts, for the moves the tick cannot find alone (an arm that must change its
posture branch between two tasks, say).

A configuration is free when ``clearance(q)`` (m: the smallest distance of the robot and
what it holds to the scene and to itself) exceeds the plan's floor; an edge is free when
every configuration on it, at steps of at most ``step`` (rad or m, per joint), is. The
floor is ``margin``, or less where the start or the goal is nearer an obstacle (a robot
held at d_s by a damper), but never below ``least``. The path is a
list of configurations (n,), from ``start`` to ``goal``, every edge free. Seeded: the same
inputs give the same path.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dampath.errors import ScenarioError

#: clearance(q) -> the smallest distance (m) at configuration q.
Clearance = Callable[[np.ndarray], float]


class _Tree:
    """Configurations and, for each, the index of its parent (-1 for the root)."""

    def __init__(self, root: np.ndarray) -> None:
        self.nodes, self.parents = [root], [-1]

    def nearest(self, q: np.ndarray) -> int:
        return int(np.argmin(np.linalg.norm(np.array(self.nodes) - q, axis=1)))

    def branch(self, k: int) -> list[np.ndarray]:
        """The path from the root to node ``k``."""
        out = []
        while k >= 0:
            out.append(self.nodes[k])
            k = self.parents[k]
        return out[::-1]


class Planner:
    """RRT-connect in the box ``lower``..``upper`` (n,) of joint values; ``extend`` (rad or
    m) the longest edge a tree grows by at once."""

    def __init__(
        self,
        clearance: Clearance,
        lower: np.ndarray,
        upper: np.ndarray,
        margin: float,
        least: float,
        *,
        step: float = 0.03,
        extend: float = 0.3,
        iterations: int = 100_000,
        shortcuts: int = 300,
    ) -> None:
        self.clearance, self.lower, self.upper = clearance, lower, upper
        self.margin, self.least, self.floor = margin, least, margin
        self.step, self.extend, self.iterations, self.shortcuts = (
            step,
            extend,
            iterations,
            shortcuts,
        )

    def free(self, q: np.ndarray) -> bool:
        return self.clearance(q) > self.floor

    def edge_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Every configuration from ``a`` (excluded) to ``b``, at steps of at most ``step``."""
        count = max(1, int(np.ceil(np.abs(b - a).max() / self.step)))
        return all(self.free(a + (b - a) * s) for s in np.linspace(0.0, 1.0, count + 1)[1:])

    def plan(self, start: np.ndarray, goal: np.ndarray, seed: int = 0) -> list[np.ndarray]:
        """A free path from ``start`` to ``goal``, or ScenarioError when none is found."""
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        ends = {"start": self.clearance(start), "goal": self.clearance(goal)}
        for name, q in (("start", start), ("goal", goal)):
            if ends[name] < self.least:
                raise ScenarioError(
                    f"transfer {name} {np.round(q, 4).tolist()} is within {self.least} m of "
                    f"an obstacle (clearance {ends[name]:.4f} m)"
                )
        self.floor = min(self.margin, *ends.values()) - 1e-9
        rng = np.random.default_rng(seed)
        path = [start, goal] if self.edge_free(start, goal) else self._connect(start, goal, rng)
        return self._shortcut(path, rng)

    def _grow(self, tree: _Tree, q: np.ndarray) -> np.ndarray | None:
        """Grow ``tree`` from its nearest node towards ``q`` by at most ``extend``."""
        k = tree.nearest(q)
        near = tree.nodes[k]
        gap = np.linalg.norm(q - near)
        new = q if gap <= self.extend else near + (q - near) * self.extend / gap
        if not self.edge_free(near, new):
            return None
        tree.nodes.append(new)
        tree.parents.append(k)
        return new

    def _connect(
        self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator
    ) -> list[np.ndarray]:
        grow, other = _Tree(start), _Tree(goal)
        for _ in range(self.iterations):
            new = self._grow(grow, rng.uniform(self.lower, self.upper))
            while new is not None:  # the other tree reaches for the new node
                reached = self._grow(other, new)
                if reached is None:
                    break
                if np.array_equal(reached, new):
                    a, b = grow.branch(len(grow.nodes) - 1), other.branch(len(other.nodes) - 1)
                    path = a + b[::-1][1:]
                    return path if path[0] is start else path[::-1]
            grow, other = other, grow
        raise ScenarioError(
            f"no transfer found from {np.round(start, 3).tolist()} to "
            f"{np.round(goal, 3).tolist()} in {self.iterations} iterations"
        )

    def _shortcut(self, path: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
        """Join random pairs of the path's configurations where the straight edge is free."""
        for _ in range(self.shortcuts):
            if len(path) < 3:
                break
            i, j = sorted(rng.choice(len(path), 2, replace=False))
            if j - i > 1 and self.edge_free(path[i], path[j]):
                path = path[: i + 1] + path[j:]
        return path
