"""The weight matrix M and the secondary objective H of eq. (17), as objective objects.

An :class:`Objective` gives H (its own unit) and grad H (n,) from a tick's state; the tick
minimises the sum of its objectives. The built-ins are the two terms of eq. (17):

    H(q) = w_m / sqrt(det(J J^T + eps I)) + c * sum_j 1 / |P_j(q) - P_d(q)|^2

:class:`InverseManipulability` (``J`` the 6 x n spatial Jacobian of the tool's joint:
det(J J^T) does not depend on the point or the frame the Jacobian is expressed at, which
change J by a unimodular matrix; ``eps = EPSILON`` keeps H and its gradient finite at a
singularity) and :class:`PayloadPotential` (``P_j`` chosen points of the arm, ``P_d`` the
centre of the carried payload, m). Their gradients are exact:

    dH_m/dq_k = -H_m * sum_{r,i} (A^-1 J)[r, i] * dJ[r, i]/dq_k,   A = J J^T + eps I,
    d(c / |r|^2)/dq = -2 c / |r|^4 * r^T (J_Pj - J_Pd),            r = P_j - P_d,

with ``dJ_i/dq_k = S_k x S_i`` (the motion cross product of the joints' spatial axes, k an
ancestor of i: what Pinocchio's kinematic Hessians hold, computed in the kernel from J) and
J_P the 3 x n point Jacobians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from dampath import kernels
from dampath.config import ObjectiveConfig, WeightConfig
from dampath.errors import (
    ConfigError,
    InputError,
    NumericalError,
    RobotModelError,
    as_array,
    is_real,
    short,
)
from dampath.robots.robot import Robot
from dampath.scene import Payload
from dampath.state import TickState

#: H uses det(J J^T + EPSILON I): finite, with a finite exact gradient, at a singularity,
#: and the same as det(J J^T) to 1e-6 relative wherever J's singular values exceed 1.
EPSILON = 1e-6


@runtime_checkable
class Objective(Protocol):
    """A term of the secondary objective: ``evaluate(state) -> (H, grad H)``, grad H of
    shape (n,) per unit of q (rad, m), to be minimised."""

    def evaluate(self, state: TickState) -> tuple[float, np.ndarray]: ...


def weight_matrix(robot: Robot, config: WeightConfig) -> np.ndarray:
    """Diagonal M (n x n): s^2/rad^2 on revolute joints, s^2/m^2 on prismatic ones."""
    if config.per_joint is not None:
        if len(config.per_joint) != robot.n:
            raise ConfigError(
                f"field 'weights.per_joint' must hold {robot.n} values, "
                f"got {list(config.per_joint)}"
            )
        return np.diag(np.array(config.per_joint, dtype=float))
    return np.diag(robot.by_kind(config.revolute, config.prismatic))


class InverseManipulability:
    """``weight / sqrt(det(J J^T + EPSILON I))``, J the spatial Jacobian of the tool's joint
    (dimensionless weight)."""

    def __init__(self, robot: Robot, weight: float = 1.0) -> None:
        self.joint = robot.model.frames[robot.tool_frame_id].parentJoint
        self.weight = weight

    def evaluate(self, state: TickState) -> tuple[float, np.ndarray]:
        mask = state.support[self.joint]
        return kernels.manipulability(state.J, mask, self.weight, EPSILON)


class PayloadPotential:
    """``weight * sum_j 1 / |P_j - P_d|^2`` (weight c in m^2): ``points`` (frame, xyz in that
    frame, m) of the arm and ``payload_point`` (3,), the payload's centre in the tool frame."""

    def __init__(
        self,
        robot: Robot,
        points: Sequence[tuple[str, tuple[float, float, float]]],
        payload_point: np.ndarray,
        weight: float,
    ) -> None:
        model = robot.model
        tool = model.frames[robot.tool_frame_id]
        joints, local = [], []
        for frame, xyz in points:
            if not model.existFrame(frame):
                raise RobotModelError(
                    f"objective.potential_points: no frame {frame!r} in the robot"
                )
            placed = model.frames[model.getFrameId(frame)]
            joints.append(placed.parentJoint)
            local.append(placed.placement.act(np.array(xyz, dtype=float)))
        count = len(joints)
        payload = tool.placement.act(np.asarray(payload_point, dtype=float))
        # the arm's points, then the payload's centre once per arm point (k = 2 * count)
        self.joints = np.array(joints + [tool.parentJoint] * count, dtype=np.int64)
        self.local = np.hstack([np.array(local + [payload] * count), np.ones((2 * count, 1))])
        self.count = count
        self.weight = weight

    def evaluate(self, state: TickState) -> tuple[float, np.ndarray]:
        return kernels.potential(
            state.poses, self.joints, self.local, state.J, state.support, self.count, self.weight
        )


class Posture:
    """H = w / 2 |q - q_r|^2, grad H = w (q - q_r): a pull towards the configuration
    ``reference`` q_r (n,; m and rad), which its owner moves (a job's transfer, every
    tick); ``weight`` w > 0 (units of H per rad^2 or m^2)."""

    def __init__(self, weight: float, reference: np.ndarray) -> None:
        if not (math.isfinite(weight) and weight > 0.0):
            raise InputError(f"Posture weight must be a finite number > 0, got {weight!r}")
        self.weight = weight
        self.reference = np.array(reference, dtype=float)

    def evaluate(self, state: TickState) -> tuple[float, np.ndarray]:
        gap = state.q - self.reference
        return 0.5 * self.weight * float(gap @ gap), self.weight * gap


class Checked:
    """A user's ``objective`` whose answers are checked at every call: H a number and grad
    H an array of shape (n,), else InputError naming it; H not finite is a NumericalError
    (a non-finite gradient is refused with the tick's rows: :meth:`IKSolver.build`). The
    built-ins are not wrapped."""

    def __init__(self, objective: Objective, n: int) -> None:
        self.objective, self.n = objective, n

    def evaluate(self, state: TickState) -> tuple[float, np.ndarray]:
        answer = self.objective.evaluate(state)
        what = type(self.objective).__name__
        if not (isinstance(answer, tuple) and len(answer) == 2):
            raise InputError(f"{what}.evaluate must give (H, grad H), got {short(answer)}")
        value, grad = answer
        if not is_real(value):
            raise InputError(f"{what}.evaluate must give a real number H, got {short(value)}")
        grad = as_array(f"{what}.evaluate's gradient", grad, (self.n,))  # any layout: copied
        if not math.isfinite(value):
            raise NumericalError(f"{what}.evaluate gave H = {value}")
        return float(value), grad


def paper_objectives(
    robot: Robot, config: ObjectiveConfig, payload: Payload | None
) -> list[Objective]:
    """The terms of eq. (17) that ``config`` asks for; the potential needs a payload."""
    terms: list[Objective] = []
    if config.manipulability_weight > 0.0:
        terms.append(InverseManipulability(robot, config.manipulability_weight))
    if payload is not None and config.potential_weight > 0.0 and config.potential_points:
        points = [(p.frame, p.xyz) for p in config.potential_points]
        centre = payload.placement[:3, 3]
        terms.append(PayloadPotential(robot, points, centre, config.potential_weight))
    return terms


def total(objectives: Sequence[Objective], state: TickState) -> tuple[float, np.ndarray]:
    """H and grad H (n,) of the sum of ``objectives`` at ``state``."""
    if not objectives:
        return 0.0, np.zeros(state.robot.n)
    value, grad = objectives[0].evaluate(state)
    value, grad = float(value), np.array(grad, dtype=float)  # a copy: the sum's own
    for objective in objectives[1:]:
        h, g = objective.evaluate(state)
        value, grad = value + h, grad + g
    return value, grad
