"""What a run follows: tool paths and joint paths, each a :class:`Reference`.

A :class:`ToolPath` is a list of tool waypoints in SE(3) (world) with times (s). Between two
waypoints the tool moves on a straight line and turns about a fixed axis
(``R_a exp(s log(R_a^T R_b))``), both with the quintic rest-to-rest profile
``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``: the tool starts and ends every segment at rest,
so the path starts and ends at rest and its velocity is continuous. A :class:`JointPath`
(a job's transfer) moves the joints along configurations with the same profile.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
import pinocchio as pin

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


class JointPath:
    """A transfer's reference: the configurations ``vias`` (k, n), from the robot's own,
    each edge with the quintic rest-to-rest profile of ``ToolPath``, at most ``speed`` on
    the joint that moves most, at least 1 s long, a whole number of ticks ``dt`` (s).
    ``at(t)`` gives the tool's pose (forward kinematics of ``robot``, placed in the world)
    and twist ``J(q_r) dq_r/dt`` at q_r(t), and sets ``posture.reference`` to q_r(t): the
    tick at t pulls the arm's self-motion towards the planned configuration."""

    def __init__(
        self, robot: Robot, vias: list[np.ndarray], speed: float, posture: Posture, dt: float
    ) -> None:
        self.robot, self.vias, self.posture = robot, np.array(vias), posture
        spans = [
            max(1.0, float(np.abs(b - a).max()) / speed)
            for a, b in zip(vias[:-1], vias[1:], strict=True)
        ]
        spans = [dt * math.ceil(span / dt - 1e-9) for span in spans]
        self.times = np.concatenate([[0.0], np.cumsum(spans)])
        self.duration = float(self.times[-1])
        self.poses = [robot.fk(vias[0]), robot.fk(vias[-1])]

    def configuration(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q_r(t) (n,) and dq_r/dt (n,)."""
        k, s, ds = quintic(self.times, t)
        step = self.vias[k + 1] - self.vias[k]
        return self.vias[k] + s * step, ds * step

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        q, dq = self.configuration(t)
        self.posture.reference = q
        return self.robot.fk(q), self.robot.jacobian(q) @ dq
