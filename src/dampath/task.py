"""The end-effector task: equality rows ``J qdot = b`` of the tool frame.

``J`` (6, n) is the tool Jacobian, world-aligned at the tool point, rows [linear; angular];
``b = xdot_d + K e`` with ``xdot_d`` the desired tool twist ``[v (m/s); omega (rad/s)]`` and
``e = [p_d - p; log3(R_d R^T)]`` (m, rad) the pose error to the desired pose, both in the
world frame; without a target, ``b = xdot_d``.
"""

from __future__ import annotations

import math

import numpy as np

from dampath import kernels
from dampath.errors import InputError, as_pose
from dampath.robots.robot import Robot
from dampath.state import TickState


def pose_error(pose: object, target: object) -> np.ndarray:
    """``[p_d - p; log3(R_d R^T)]`` (m, rad), world frame, from two 4x4 rigid transforms
    (:func:`dampath.errors.as_pose`, else InputError; log3 as Pinocchio's, in the
    kernels)."""
    return kernels.pose_error(as_pose("pose", pose), as_pose("target", target))


def check_target(target: object) -> np.ndarray:
    """A 4x4 rigid transform in the world frame (:func:`dampath.errors.as_pose`) or
    InputError."""
    return as_pose("target", target)


class PoseTask:
    """The tool task of ``robot`` with feedback ``gain`` K (1/s) on the pose error; a
    target farther than ``max_position`` (m) or ``max_orientation`` (rad) from the tool is
    refused (InputError): it is in another frame, or a jump."""

    def __init__(
        self,
        robot: Robot,
        gain: float,
        max_position: float = math.inf,
        max_orientation: float = math.inf,
    ) -> None:
        self.frame = robot.tool_frame
        self.gain = gain
        self.max_position, self.max_orientation = max_position, max_orientation

    def beyond(self, position: float, orientation: float) -> bool:
        """Whether a pose error of norms ``position`` (m) and ``orientation`` (rad) is
        farther than the task takes a target."""
        return position > self.max_position or orientation > self.max_orientation

    def rows(
        self, state: TickState, xdot_d: np.ndarray, target: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """J (6, n) and b (6,) at the state's q, in one kernel call
        (:func:`dampath.kernels.pose_task`)."""
        joint, placement = state.frame_placement(self.frame)
        jac, b, position, orientation = kernels.pose_task(
            state.poses, joint, placement, state.J, state.support, xdot_d, self.gain, target
        )
        if self.beyond(position, orientation):
            raise InputError(
                f"target is {position:.3g} m and {orientation:.3g} rad from the tool at q, "
                f"beyond task.max_position_error {self.max_position:g} m or "
                f"max_orientation_error {self.max_orientation:g} rad: targets are in the "
                "world frame (ik.fk(q)), not the robot's base frame (robot.fk_base(q))"
            )
        return jac, b
