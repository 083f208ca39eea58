"""The checks of a run after every tick (:func:`judge`): joint limits and clearance at the
new configuration (the real geometry), the tool's error against its path, the solver's
status, the static loads (each joint's gravity torque against its effort limit, the moment
on the mount's anchor against what it bears: :mod:`dampath.loads`); what failed, if
anything, as a :class:`Verdict`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dampath.loads import Loads
from dampath.qp import ROW_TOLERANCE
from dampath.robots.robot import Robot
from dampath.scenario import Scenario
from dampath.simulate import Run

#: A joint counts as past its limit beyond this (rad or m): the solvers' own precision, or
#: one tick of a backend's row tolerance (``qp.ROW_TOLERANCE``) when that is larger.
LIMIT_TOLERANCE = 1e-9
#: A tick counts as nearer than d_s by more than this (m): the dampers hold d_s to the
#: solvers' precision, so a tick below it by more is a margin lost, not rounding.
SAFETY_TOLERANCE = 1e-6
#: A joint counts as inside the tick's margin from its limits (``joint_limits.margin_rad``
#: and ``margin_m``) by more than this (rad or m): the limit rows hold it to this.
MARGIN_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Verdict:
    """What went wrong in a run, if anything: each list holds (tick, time s, what). The
    loads' peaks over the run: ``torque_share`` by joint, the largest |tau_j| / its limit,
    ``anchor_moment`` (N m) the largest |M| about the anchor (0 without one). The ticks
    nearer than the run's d_s (``below_safety``, by more than ``SAFETY_TOLERANCE``) and
    those with a joint inside the tick's margin from its limits but not past them
    (``inside_margin``, by more than ``MARGIN_TOLERANCE``) are reported, not failures: a
    plan requires none, a run may recover into its margin."""

    tracking: list[tuple[int, float, str]]
    limits: list[tuple[int, float, str]]
    collisions: list[tuple[int, float, str]]
    unsolved: list[tuple[int, float, str]]
    loads: list[tuple[int, float, str]] = field(default_factory=list)
    below_safety: list[tuple[int, float, str]] = field(default_factory=list)
    inside_margin: list[tuple[int, float, str]] = field(default_factory=list)
    torque_share: dict[str, float] = field(default_factory=dict)
    anchor_moment: float = 0.0

    @property
    def ok(self) -> bool:
        failed = self.tracking or self.limits or self.collisions or self.unsolved
        return not (failed or self.loads)

    @property
    def clean(self) -> bool:
        """Ok, with no tick under d_s and none inside the joints' margin: what a plan
        requires of every run."""
        return self.ok and not (self.below_safety or self.inside_margin)

    def first_problem(self) -> str:
        """One line naming the first failure, for the command line."""
        for kind, items in (
            ("collision", self.collisions),
            ("joint-limit violation", self.limits),
            ("unsolved tick", self.unsolved),
            ("tracking error", self.tracking),
            ("load over its limit", self.loads),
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
    kept = scenario.ik_config.joint_limits
    kept_margin = robot.by_kind(kept.margin_rad, kept.margin_m) - MARGIN_TOLERANCE
    inner_lo, inner_hi = robot.limits.lower + kept_margin, robot.limits.upper - kept_margin
    tracking, limits, collisions, unsolved, below, inside = [], [], [], [], [], []
    floor = scenario.ik_config.distances.safety_distance - SAFETY_TOLERANCE
    for k, t in enumerate(run.times):
        q = run.q[k + 1]
        outside = np.flatnonzero((q < lo) | (q > hi))
        if outside.size:
            names = ", ".join(robot.joint_names[j] for j in outside)
            limits.append((k, float(t), f"{names} past its limit"))
        elif (within := np.flatnonzero((q < inner_lo) | (q > inner_hi))).size:
            names = ", ".join(robot.joint_names[j] for j in within)
            inside.append((k, float(t), f"{names} inside the margin from its limit"))
        if run.clearance[k] < 0.0:
            collisions.append((k, float(t), f"penetration {-run.clearance[k]:.4f} m"))
        elif run.clearance[k] < floor:
            below.append((k, float(t), f"clearance {run.clearance[k]:.4f} m"))
        if run.position_error[k] > tol.position or run.orientation_error[k] > tol.orientation:
            what = f"{run.position_error[k]:.2e} m, {run.orientation_error[k]:.2e} rad"
            tracking.append((k, float(t), what))
        if run.status[k] != "solved":
            unsolved.append((k, float(t), run.status[k]))
    scene = scenario.scene
    loads = Loads(robot.placed(scene.base_pose), scene.payload)
    share, moment = loads.along(run.q[1:], scene.anchor)
    over = []
    for k in np.flatnonzero(share.max(axis=1) > 1.0):
        j = int(np.argmax(share[k]))
        what = f"{robot.joint_names[j]} at {share[k, j]:.2f} of its effort limit"
        over.append((int(k), float(run.times[k]), what))
    if scene.anchor_moment is not None:
        for k in np.flatnonzero(moment > scene.anchor_moment):
            what = f"anchor moment {moment[k]:.0f} N m, over {scene.anchor_moment:g}"
            over.append((int(k), float(run.times[k]), what))
    over.sort()
    peak = dict(zip(robot.joint_names, map(float, share.max(axis=0)), strict=True))
    anchor = float(moment.max()) if len(moment) else 0.0
    return Verdict(tracking, limits, collisions, unsolved, over, below, inside, peak, anchor)
