"""Joint-space transfers above the tick, planned by OMPL (the `plan` extra): RRT-Connect
(Kuffner and LaValle, 2000) in the box of the joint limits, then OMPL's path simplifier
(vertex reduction and shortcuts; not its B-spline smoothing, whose many short edges would
each be a rest-to-rest move of the time law, ``path.JointPath``).

dampath gives OMPL only what it cannot know: the validity of a configuration and the
resolution of an edge's checks. A configuration is free when ``clearance(q)`` (m: the
smallest distance of the robot and what it holds to the scene and to itself) exceeds the
plan's floor; an edge is free when every configuration on it, at Euclidean steps of at most
``step`` (rad or m, so at most ``step`` per joint), is (OMPL's discrete motion validator).
The floor is ``margin``, or less where the start or the goal is nearer an obstacle (a robot
held at d_s by a damper), but never below ``least``. The path is a list of configurations
(n,), from ``start`` to ``goal``, every edge free.

Seeded: OMPL's generator of seeds is reset to the plan's seed before each plan, so the
same inputs give the same path (OMPL's seeds are process-wide: plans in one process take
turns, behind a lock). The search ends after ``checks`` configurations checked, a count, not a
time, so that a loaded machine finds the same path; ``seconds`` is only a guard.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from dampath.errors import ScenarioError

#: clearance(q) -> the smallest distance (m) at configuration q.
Clearance = Callable[[np.ndarray], float]

#: OMPL's generator of seeds is process-wide: one plan at a time, each from its own seed.
_ONE_AT_A_TIME = threading.Lock()


def _ompl():
    """OMPL's base, geometric and util modules, or a one-line error naming the extra."""
    try:
        from ompl import base, geometric, util
    except ImportError as exc:  # pragma: no cover - the extra is installed by make
        raise ScenarioError(
            "joint-space transfers need OMPL's Python bindings: pip install 'dampath[plan]'"
            f" ({exc})"
        ) from None
    if util.getLogLevel().value < util.LOG_WARN.value:  # its progress notes: not for users
        util.setLogLevel(util.LOG_WARN)
    return base, geometric, util


class Planner:
    """Transfers in the box ``lower``..``upper`` (n,) of joint values (a caller keeps a
    margin from the hard limits by giving a smaller box; it is widened to hold the start
    and the goal), through OMPL."""

    def __init__(
        self,
        clearance: Clearance,
        lower: np.ndarray,
        upper: np.ndarray,
        margin: float,
        least: float,
        *,
        step: float = 0.01,
        checks: int = 500_000,
        seconds: float = 600.0,
    ) -> None:
        self.clearance = clearance
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.margin, self.least, self.floor = margin, least, margin
        self.step, self.checks, self.seconds = step, checks, seconds
        self.checked = 0  # configurations checked by the last plan

    def free(self, q: np.ndarray) -> bool:
        self.checked += 1
        return self.clearance(q) > self.floor

    def edge_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Every configuration from ``a`` (excluded) to ``b``, at steps of at most ``step``
        per joint (the check OMPL's validator makes, for a path given to it)."""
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
        self.checked = 0
        if self.edge_free(start, goal):
            return [start, goal]
        with _ONE_AT_A_TIME:
            return [start, *self._search(start, goal, seed)[1:-1], goal]

    def _search(self, start: np.ndarray, goal: np.ndarray, seed: int) -> list[np.ndarray]:
        base, geometric, util = _ompl()
        n = start.size
        level = util.getLogLevel()
        util.setLogLevel(util.LOG_NONE)  # reseeding is reported as an error; it is meant
        util.RNG.setSeed(seed + 1)  # OMPL ignores a seed of 0
        util.setLogLevel(level)
        space = base.RealVectorStateSpace(n)
        bounds = base.RealVectorBounds(n)
        lower = np.minimum(self.lower, np.minimum(start, goal))  # the ends inside the box
        upper = np.maximum(self.upper, np.maximum(start, goal))
        for j in range(n):
            bounds.setLow(j, float(lower[j]))
            bounds.setHigh(j, float(upper[j]))
        space.setBounds(bounds)
        setup = geometric.SimpleSetup(space)
        setup.setStateValidityChecker(lambda s: self.free(np.array([s[j] for j in range(n)])))
        info = setup.getSpaceInformation()
        info.setStateValidityCheckingResolution(self.step / space.getMaximumExtent())
        ends = []
        for q in (start, goal):
            state = info.allocState()
            for j in range(n):
                state[j] = float(q[j])
            ends.append(state)
        setup.setStartAndGoalStates(*ends)
        setup.setPlanner(geometric.RRTConnect(info))
        began = time.monotonic()
        stop = base.PlannerTerminationCondition(
            lambda: self.checked >= self.checks or time.monotonic() - began > self.seconds
        )
        solved = setup.solve(stop)
        if not setup.haveExactSolutionPath():
            raise ScenarioError(
                f"no transfer found from {np.round(start, 3).tolist()} to "
                f"{np.round(goal, 3).tolist()} in {self.checked} configurations checked "
                f"({solved}, {time.monotonic() - began:.1f} s)"
            )
        simplifier = setup.getPathSimplifier()
        path = setup.getSolutionPath()
        for _ in range(5):  # until a round shortens nothing
            changed = simplifier.reduceVertices(path)
            changed |= simplifier.partialShortcutPath(path)
            changed |= simplifier.collapseCloseVertices(path)
            if not changed:
                break
        simplifier.reduceVertices(path)
        return [
            np.array([path.getState(k)[j] for j in range(n)]) for k in range(path.getStateCount())
        ]
