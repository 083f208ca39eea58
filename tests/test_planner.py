"""The joint-space planner on its own: a free path through a gap, and what it says when
there is none."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dampath.errors import ScenarioError
from dampath.planner import Planner


def wall_clearance(gap: bool):
    """A 2-d point in [0, 1]^2 and a wall at x = 0.5 (width 0.1), open for y in (0.8, 1)
    when ``gap``: the clearance is the distance to the wall (independent of the planner)."""

    def clearance(q: np.ndarray) -> float:
        x, y = q
        dx = max(abs(x - 0.5) - 0.05, 0.0)
        if gap and y > 0.8:
            dy = y - 0.8
            return float(math.hypot(dx, dy)) if dx > 0 else float(dy)
        return float(dx)

    return clearance


def test_the_planner_finds_a_free_path_through_the_gap():
    clearance = wall_clearance(gap=True)
    planner = Planner(clearance, np.zeros(2), np.ones(2), 0.02, 0.01, step=0.01, extend=0.1)
    start, goal = np.array([0.1, 0.1]), np.array([0.9, 0.1])
    path = planner.plan(start, goal, seed=3)
    assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
    for a, b in zip(path[:-1], path[1:], strict=True):  # every edge, densely, stays clear
        for s in np.linspace(0.0, 1.0, 200):
            assert clearance(a + s * (b - a)) > 0.02
    assert max(q[1] for q in path) > 0.8  # it went through the gap
    again = planner.plan(start, goal, seed=3)
    assert all(np.array_equal(a, b) for a, b in zip(path, again, strict=True))


def test_the_planner_says_when_there_is_no_path_or_the_start_is_not_free():
    planner = Planner(
        wall_clearance(gap=False),
        np.zeros(2),
        np.ones(2),
        0.02,
        0.01,
        step=0.01,
        extend=0.1,
        iterations=300,
    )
    with pytest.raises(ScenarioError, match="no transfer found .* in 300 iterations"):
        planner.plan(np.array([0.1, 0.1]), np.array([0.9, 0.1]))
    with pytest.raises(ScenarioError, match=r"transfer start .* \(clearance 0.0000 m\)"):
        planner.plan(np.array([0.5, 0.1]), np.array([0.9, 0.1]))
