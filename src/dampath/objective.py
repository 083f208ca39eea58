"""The weight matrix M and the secondary objective H of eq. (17), with its analytic gradient.

    H(q) = w_m / sqrt(det(J J^T + eps I)) + c * sum_j 1 / |P_j(q) - P_d(q)|^2

``J`` is the 6 x n spatial (world) Jacobian of the tool's joint: det(J J^T) does not depend on
the point or the frame the Jacobian is expressed at (they change J by a unimodular matrix),
so this is the manipulability of the tool Jacobian; ``eps = EPSILON`` keeps H and its
gradient finite at a singularity. ``P_j`` are chosen points of the arm,
``P_d`` the centre of the carried payload (m). The gradient (shape ``(n,)``) is exact:

    dH_m/dq_k = -H_m * sum_{r,i} (A^-1 J)[r, i] * dJ[r, i]/dq_k,   A = J J^T + eps I,
    d(c / |r|^2)/dq = -2 c / |r|^4 * r^T (J_Pj - J_Pd),            r = P_j - P_d,

with dJ/dq from Pinocchio's kinematic Hessians and J_P the 3 x n point Jacobians.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from dampath.config import ObjectiveConfig, WeightConfig
from dampath.errors import ConfigError, RobotModelError
from dampath.robots.robot import Robot

#: H uses det(J J^T + EPSILON I): finite, with a finite exact gradient, at a singularity,
#: and the same as det(J J^T) to 1e-6 relative wherever J's singular values exceed 1.
EPSILON = 1e-6


def weight_matrix(robot: Robot, config: WeightConfig) -> np.ndarray:
    """Diagonal M (n x n): s^2/rad^2 on revolute joints, s^2/m^2 on prismatic ones."""
    if config.per_joint is not None:
        if len(config.per_joint) != robot.n:
            raise ConfigError(
                f"field 'weights.per_joint' must hold {robot.n} values, "
                f"got {list(config.per_joint)}"
            )
        return np.diag(np.array(config.per_joint, dtype=float))
    return np.diag(np.where(robot.is_prismatic, config.prismatic, config.revolute))


def kinematic_hessian(model: pin.Model, data: pin.Data, joint: int) -> np.ndarray:
    """``dJ[:, i]/dq_k`` as an array ``(6, n, n)`` indexed ``[row, i, k]``, J the joint's
    spatial Jacobian. Needs ``computeJointKinematicHessians`` at q.

    The binding returns Eigen's column-major tensor data labelled as a C-ordered array;
    reading the same buffer in Fortran order gives the tensor (a test guards this).
    """
    raw = pin.getJointKinematicHessian(model, data, joint, pin.WORLD)
    return np.asarray(raw).ravel(order="C").reshape(raw.shape, order="F")


class Objective:
    """H and grad H for a robot, with the payload centre ``payload_point`` (m) in the tool
    frame (``None``: no payload, no potential)."""

    def __init__(
        self, robot: Robot, config: ObjectiveConfig, payload_point: np.ndarray | None
    ) -> None:
        self.robot = robot
        self.config = config
        self.tool_joint = robot.model.frames[robot.tool_frame_id].parentJoint
        tool_placement = robot.model.frames[robot.tool_frame_id].placement
        self.points: list[tuple[int, np.ndarray]] = []
        if payload_point is not None and config.potential_weight > 0.0:
            self.payload = tool_placement.act(np.asarray(payload_point, dtype=float))
            self.points = [self._frame_point(p.frame, p.xyz) for p in config.potential_points]

    def _frame_point(self, frame: str, xyz: tuple[float, float, float]) -> tuple[int, np.ndarray]:
        """(joint, point in the joint frame) of a point given in a named frame."""
        model = self.robot.model
        if not model.existFrame(frame):
            raise RobotModelError(f"objective.potential_points: no frame {frame!r} in the robot")
        placed = model.frames[model.getFrameId(frame)]
        return placed.parentJoint, placed.placement.act(np.array(xyz, dtype=float))

    def evaluate(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """H(q) and grad H(q) (shape ``(n,)``), computing the kinematics at ``q``."""
        q = self.robot.check_q(q)
        model, data = self.robot.model, self.robot.data
        pin.computeJointJacobians(model, data, q)
        pin.computeJointKinematicHessians(model, data, q)
        return self.evaluate_current()

    def evaluate_current(self) -> tuple[float, np.ndarray]:
        """H and grad H from the robot's data, where joint Jacobians and kinematic
        Hessians have been computed at the current q."""
        value, grad = self._manipulability()
        if self.points:
            potential, potential_grad = self._potential()
            value, grad = value + potential, grad + potential_grad
        return value, grad

    def _manipulability(self) -> tuple[float, np.ndarray]:
        weight = self.config.manipulability_weight
        if weight == 0.0:
            return 0.0, np.zeros(self.robot.n)
        model, data = self.robot.model, self.robot.data
        jac = pin.getJointJacobian(model, data, self.tool_joint, pin.WORLD)
        gram = jac @ jac.T + EPSILON * np.eye(6)
        value = weight / np.sqrt(float(np.linalg.det(gram)))
        weighted = np.linalg.solve(gram, jac)  # A^-1 J, (6, n)
        hessian = kinematic_hessian(model, data, self.tool_joint)
        return value, -value * np.einsum("ri,rik->k", weighted, hessian)

    def _potential(self) -> tuple[float, np.ndarray]:
        robot, c = self.robot, self.config.potential_weight
        tool = robot.data.oMi[self.tool_joint]
        payload = tool.act(self.payload)
        payload_jac = robot.point_jacobian(self.tool_joint, payload)
        value, grad = 0.0, np.zeros(robot.n)
        for joint, local in self.points:
            point = robot.data.oMi[joint].act(local)
            r = point - payload
            r2 = float(r @ r)
            value += c / r2
            grad += -2.0 * c / r2**2 * (r @ (robot.point_jacobian(joint, point) - payload_jac))
        return value, grad
