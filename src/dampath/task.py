"""The end-effector task: equality rows ``J qdot = b`` of the tool frame.

``J`` (6, n) is the tool Jacobian, world-aligned at the tool point, rows [linear; angular];
``b = xdot_d + K e`` with ``xdot_d`` the desired tool twist ``[v (m/s); omega (rad/s)]`` and
``e = [p_d - p; log3(R_d R^T)]`` (m, rad) the pose error to the desired pose, both in the
world frame; without a target, ``b = xdot_d``.
"""

from __future__ import annotations

import numpy as np

from dampath import kernels
from dampath.errors import InputError
from dampath.robots.robot import Robot
from dampath.state import TickState


def pose_error(pose: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``[p_d - p; log3(R_d R^T)]`` (m, rad), world frame, from two 4x4 poses (log3 as
    Pinocchio's, in the kernels)."""
    return kernels.pose_error(pose, target)


#: The bounds a target pose is held to: translation (m), and R R^T = I entry by entry.
REACH, ORTHONORMAL = 1000.0, 1e-6
POSE_FAULTS = {
    1: "target must be a finite 4x4 pose",
    2: f"target must be a rigid transform within {REACH:g} m, last row [0 0 0 1]",
    3: "target rotation must be orthonormal with determinant +1",
}


def check_target(target: object) -> np.ndarray:
    """A 4x4 rigid transform (finite, within ``REACH`` of the origin, last row [0 0 0 1],
    rotation orthonormal to ``ORTHONORMAL`` with determinant +1) or InputError."""
    try:
        pose = np.asarray(target, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"target must be a 4x4 pose, got {target!r}") from exc
    if pose.shape != (4, 4):
        raise InputError(f"target must be a finite 4x4 pose, got shape {pose.shape}")
    fault = kernels.pose_fault(pose, REACH, ORTHONORMAL)
    if fault:
        raise InputError(POSE_FAULTS[fault])
    return pose


class PoseTask:
    """The tool task of ``robot`` with feedback ``gain`` K (1/s) on the pose error."""

    def __init__(self, robot: Robot, gain: float) -> None:
        self.frame = robot.tool_frame
        self.gain = gain

    def rows(
        self, state: TickState, xdot_d: np.ndarray, target: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """J (6, n) and b (6,) at the state's q, in one kernel call
        (:func:`dampath.kernels.pose_task`)."""
        joint, placement = state.frame_placement(self.frame)
        return kernels.pose_task(
            state.poses, joint, placement, state.J, state.support, xdot_d, self.gain, target
        )
