"""What a run follows: tool paths and joint paths, each a :class:`Reference`.

A :class:`ToolPath` is a list of tool waypoints in SE(3) (world) with times (s). Between two
waypoints the tool moves on a straight line and turns about a fixed axis
(``R_a exp(s log(R_a^T R_b))``), both with the quintic rest-to-rest profile
``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``: the tool starts and ends every segment at rest,
so the path starts and ends at rest and its velocity is continuous. A :class:`JointPath`
(a job's transfer) moves the joints along straight edges between configurations, each rest
to rest and time-optimal under velocity, acceleration and jerk limits (Ruckig).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from dampath.errors import ScenarioError
from dampath.objective import Posture
from dampath.robots.robot import Robot


def quintic(times: np.ndarray, t: float) -> tuple[int, float, float]:
    """At time ``t`` (s, clamped to ``times``), the segment ``k`` of ``times`` (increasing,
    s) it falls in, and the rest-to-rest profile s = 10 tau^3 - 15 tau^4 + 6 tau^5 of that
    segment and its rate ds/dt (1/s)."""
    t = min(max(t, float(times[0])), float(times[-1]))
    k = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
    span = times[k + 1] - times[k]
    tau = (t - times[k]) / span
    return k, tau**3 * (10 - 15 * tau + 6 * tau**2), 30 * tau**2 * (1 - tau) ** 2 / span


class ToolPath:
    """Waypoint poses (4x4, world) at ``times`` (s); see the module docstring."""

    def __init__(self, poses: list[np.ndarray], times: list[float]) -> None:
        self.poses = poses
        self.times = np.asarray(times, dtype=float)
        self.duration = float(self.times[-1])
        self._rotvec = [
            pin.log3(a[:3, :3].T @ b[:3, :3]) for a, b in zip(poses[:-1], poses[1:], strict=True)
        ]

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired tool pose (4x4) and twist ``[v; omega]`` (6,) at time ``t`` (s)."""
        k, s, ds = quintic(self.times, t)
        a, b, phi = self.poses[k], self.poses[k + 1], self._rotvec[k]
        pose = np.eye(4)
        pose[:3, :3] = a[:3, :3] @ pin.exp3(s * phi)
        pose[:3, 3] = a[:3, 3] + s * (b[:3, 3] - a[:3, 3])
        twist = np.concatenate([ds * (b[:3, 3] - a[:3, 3]), ds * (a[:3, :3] @ phi)])
        return pose, twist


class Reference(Protocol):
    """What a run follows: ``at(t)`` the tool's pose (4x4, world) and twist (6,) at t (s),
    over ``duration`` (s), from ``poses[0]`` to ``poses[-1]``: a :class:`ToolPath`, or a
    job's joint-space transfer."""

    poses: list[np.ndarray]
    duration: float

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class MotionLimits:
    """A transfer's limits, each (n,) per joint in its own unit (m for the platform, rad for
    the joints): ``velocity`` (/s), ``acceleration`` (/s^2) and ``jerk`` (/s^3), all > 0."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray


class Edge:
    """One straight edge a -> b (n,), rest to rest, time-optimal under ``limits`` (Ruckig,
    the `plan` extra); with a tick ``dt`` (s), stretched to the next whole number of ticks
    (at least one).

    The edge's parameter s in [0, 1] follows a 1-dof jerk-limited profile whose limits are
    the tightest of the joints' scaled by their share of the edge, v_s = min_j v_j / |b_j -
    a_j| (and a_s, j_s alike): each joint's q_j(t) = a_j + s(t) (b_j - a_j) keeps its own
    limits, and the configuration never leaves the segment the planner checked."""

    def __init__(
        self, a: np.ndarray, b: np.ndarray, limits: MotionLimits, dt: float | None = None
    ) -> None:
        self.a, self.step = a, b - a
        moved = np.abs(self.step) > 0.0
        self.trajectory = None
        self.duration = 0.0
        if moved.any():
            share = np.abs(self.step[moved])
            bound = [float(np.min(getattr(limits, k)[moved] / share)) for k in _KINDS]
            self.trajectory = _profile(bound, 0.0)
            self.duration = float(self.trajectory.duration)
        if dt is not None:
            ticks = max(1, math.ceil(self.duration / dt - 1e-9))
            if self.trajectory is not None:
                self.trajectory = _profile(bound, ticks * dt)
                self.duration = float(self.trajectory.duration)
            else:
                self.duration = ticks * dt

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q (n,) and dq/dt (n,) at ``t`` (s, clamped to the edge)."""
        if self.trajectory is None:
            return self.a.copy(), np.zeros_like(self.a)
        position, velocity, _ = self.trajectory.at_time(min(max(t, 0.0), self.duration))
        return self.a + position[0] * self.step, velocity[0] * self.step


_KINDS = ("velocity", "acceleration", "jerk")


def _profile(bound: list[float], duration: float):
    """Ruckig's rest-to-rest profile of s from 0 to 1 under ``bound`` (velocity,
    acceleration, jerk of s), at least ``duration`` (s) long."""
    try:
        from ruckig import InputParameter, Result, Ruckig, Trajectory
    except ImportError as exc:  # pragma: no cover - the extra is installed by make
        raise ScenarioError(
            f"a transfer's time law needs Ruckig: pip install 'dampath[plan]' ({exc})"
        ) from None
    motion = InputParameter(1)
    motion.current_position, motion.target_position = [0.0], [1.0]
    motion.max_velocity, motion.max_acceleration, motion.max_jerk = ([x] for x in bound)
    if duration > 0.0:
        motion.minimum_duration = duration
    trajectory = Trajectory(1)
    result = Ruckig(1).calculate(motion, trajectory)
    if result not in (Result.Working, Result.Finished):  # pragma: no cover - ruckig's
        raise ValueError(f"no time law for the edge ({result}) under {bound}")
    return trajectory


class JointPath:
    """A transfer's reference: the configurations ``vias`` (k, n), from the robot's own,
    each edge an :class:`Edge` (rest to rest, time-optimal under ``limits``, then rounded
    up to a whole number of ticks ``dt``, s, and at least one). ``at(t)`` gives the tool's
    pose (forward kinematics of ``robot``, placed in the world) and twist ``J(q_r)
    dq_r/dt`` at q_r(t), and sets ``posture.reference`` to q_r(t): the tick at t pulls the
    arm's self-motion towards the planned configuration."""

    def __init__(
        self,
        robot: Robot,
        vias: list[np.ndarray],
        limits: MotionLimits,
        posture: Posture,
        dt: float,
    ) -> None:
        self.robot, self.vias, self.posture = robot, np.array(vias), posture
        pairs = zip(self.vias[:-1], self.vias[1:], strict=True)
        self.edges = [Edge(a, b, limits, dt) for a, b in pairs]
        self.times = np.concatenate([[0.0], np.cumsum([e.duration for e in self.edges])])
        self.duration = float(self.times[-1])
        self.poses = [robot.fk(vias[0]), robot.fk(vias[-1])]

    def configuration(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q_r(t) (n,) and dq_r/dt (n,)."""
        t = min(max(t, 0.0), self.duration)
        k = min(int(np.searchsorted(self.times, t, side="right")) - 1, len(self.edges) - 1)
        return self.edges[k].at(t - self.times[k])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        q, dq = self.configuration(t)
        self.posture.reference = q
        return self.robot.fk(q), self.robot.jacobian(q) @ dq
