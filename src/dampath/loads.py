"""Static loads of a robot holding what it holds: each joint's gravity torque, and the moment
of the whole weight about the mount's anchor (docs/robot.md, "Loads").

The robot at rest at q: tau(q) = RNEA(q, 0, 0) (Pinocchio's generalized gravity), the
torques (N m; N for a prismatic joint) its drives must hold against gravity ``gravity``
(m/s^2, world), the payload's mass appended to the tool's joint at its centre of mass.
About the anchor a (m, world), the weight of everything below it makes the moment
M = (c(q) - a) x (m g) (N m), c the centre of mass of the robot and its load, m their
mass (Pinocchio's).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from dampath.robots.robot import Robot
from dampath.scene import Payload

#: Standard gravity (m/s^2), downwards: the world's z is up.
GRAVITY = np.array([0.0, 0.0, -9.80665])


class Loads:
    """The loads of ``robot`` (placed in the world) holding ``payload`` (or nothing)."""

    def __init__(
        self, robot: Robot, payload: Payload | None, gravity: np.ndarray = GRAVITY
    ) -> None:
        self.model = robot.model.copy()
        self.model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        if payload is not None and payload.mass > 0.0:
            tool = self.model.frames[robot.tool_frame_id]
            grip = tool.placement * pin.SE3(payload.placement)
            inertia = pin.Inertia(payload.mass, payload.centre_of_mass(), np.zeros((3, 3)))
            self.model.appendBodyToJoint(tool.parentJoint, inertia, grip)
        self.data = self.model.createData()
        self.gravity = np.asarray(gravity, dtype=float)
        self.mass = float(pin.computeTotalMass(self.model))
        limits = np.asarray(robot.model.effortLimit, dtype=float)
        self.limits = np.where(np.isfinite(limits) & (limits > 0.0), limits, np.inf)  # 0: none

    def torques(self, q: np.ndarray) -> np.ndarray:
        """tau (n,) at rest at ``q``: N m for a revolute joint, N for a prismatic one."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, float)).copy()

    def anchor_moment(self, q: np.ndarray, anchor: np.ndarray) -> np.ndarray:
        """M (3,) (N m, world) of the whole weight about ``anchor`` (m, world) at ``q``."""
        centre = pin.centerOfMass(self.model, self.data, np.asarray(q, dtype=float))
        return np.cross(centre - np.asarray(anchor, dtype=float), self.mass * self.gravity)

    def along(self, q: np.ndarray, anchor: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Over a run's configurations ``q`` (T, n): |tau| / its limit (T, n) and |M| (T,)
        (N m; zeros without an anchor)."""
        share = np.array([np.abs(self.torques(x)) / self.limits for x in q])
        if anchor is None:
            return share, np.zeros(len(q))
        moment = np.array([np.linalg.norm(self.anchor_moment(x, anchor)) for x in q])
        return share, moment
