"""The checks of a run after every tick (:func:`judge`): joint limits and clearance at the
new configuration (the real geometry), the tool's error against its path, the solver's
status; what failed, if anything, as a :class:`Verdict`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dampath.qp import ROW_TOLERANCE
from dampath.robots.robot import Robot
from dampath.scenario import Scenario
from dampath.simulate import Run

#: A joint counts as past its limit beyond this (rad or m): the solvers' own precision, or
#: one tick of a backend's row tolerance (``qp.ROW_TOLERANCE``) when that is larger.
LIMIT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Verdict:
    """What went wrong in a run, if anything: each list holds (tick, time s, what)."""

    tracking: list[tuple[int, float, str]]
    limits: list[tuple[int, float, str]]
    collisions: list[tuple[int, float, str]]
    unsolved: list[tuple[int, float, str]]

    @property
    def ok(self) -> bool:
        return not (self.tracking or self.limits or self.collisions or self.unsolved)

    def first_problem(self) -> str:
        """One line naming the first failure, for the command line."""
        for kind, items in (
            ("collision", self.collisions),
            ("joint-limit violation", self.limits),
            ("unsolved tick", self.unsolved),
            ("tracking error", self.tracking),
        ):
            if items:
                tick, t, what = items[0]
                return f"{kind} at tick {tick} (t = {t:.3f} s): {what} ({len(items)} ticks)"
        return "no problem"


def judge(run: Run, robot: Robot, scenario: Scenario) -> Verdict:
    """Check every tick: limits and clearance at the new configuration (real geometry),
    tool error against the path, the solver's status."""
    tol = scenario.config.tolerances
    margin = max(LIMIT_TOLERANCE, ROW_TOLERANCE.get(run.backend, 0.0) * scenario.dt)
    lo, hi = robot.limits.lower - margin, robot.limits.upper + margin
    tracking, limits, collisions, unsolved = [], [], [], []
    for k, t in enumerate(run.times):
        q = run.q[k + 1]
        outside = np.flatnonzero((q < lo) | (q > hi))
        if outside.size:
            names = ", ".join(robot.joint_names[j] for j in outside)
            limits.append((k, float(t), f"{names} past its limit"))
        if run.clearance[k] < 0.0:
            collisions.append((k, float(t), f"penetration {-run.clearance[k]:.4f} m"))
        if run.position_error[k] > tol.position or run.orientation_error[k] > tol.orientation:
            what = f"{run.position_error[k]:.2e} m, {run.orientation_error[k]:.2e} rad"
            tracking.append((k, float(t), what))
        if run.status[k] != "solved":
            unsolved.append((k, float(t), run.status[k]))
    return Verdict(tracking, limits, collisions, unsolved)
