"""One tick's problem, shared by both solvers (SI units, x = qdot in rad/s and m/s):

    minimise   1/2 x^T M x + c^T x,      c = k_h grad H(q)
    subject to J x = b,                  b = xdot_d + K e   (6 rows: [linear; angular])
               G x <= h                  (joint limits, distance dampers, velocity limits)

``J`` is the tool Jacobian (world-aligned at the tool point), ``xdot_d`` the desired tool
twist and ``e = [p_d - p; log3(R_d R^T)]`` the pose error to the desired pose (m, rad), all
in the world frame. Without a target, ``b = xdot_d``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from dampath.config import IKConfig
from dampath.constraints import DistanceDampers, JointLimits, Rows, VelocityLimits
from dampath.distances import DistanceEngine, DistanceReport
from dampath.errors import ConfigError, InputError, as_vector
from dampath.objective import Objective, weight_matrix
from dampath.robots.robot import Robot
from dampath.scene import Scene


@dataclass(frozen=True)
class TickProblem:
    """The QP of one tick; see the module docstring. ``grad_H`` (n,) and ``H`` are kept
    for the working-set method's multipliers, ``distances`` for reporting."""

    M: np.ndarray
    c: np.ndarray
    J: np.ndarray
    b: np.ndarray
    rows: Rows
    H: float
    grad_H: np.ndarray
    k_h: float
    distances: DistanceReport | None


def pose_error(pose: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``[p_d - p; log3(R_d R^T)]`` (m, rad), world frame, from two 4x4 poses."""
    rotation = target[:3, :3] @ pose[:3, :3].T
    return np.concatenate([target[:3, 3] - pose[:3, 3], pin.log3(rotation)])


class PoseTask:
    """The tool task's rows ``J qdot = b``: ``J`` (6, n) the tool Jacobian, world-aligned at
    the tool point; ``b = xdot_d + gain * e`` (6,), ``e`` the pose error to the target
    (``b = xdot_d`` without one). ``gain`` in 1/s."""

    def __init__(self, robot: Robot, gain: float) -> None:
        self.robot = robot
        self.gain = gain

    def rows(self, xdot_d: np.ndarray, target: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """J and b from the robot's data (joint Jacobians computed at the current q)."""
        model, data, frame = self.robot.model, self.robot.data, self.robot.tool_frame_id
        jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        if target is None:
            return jac, xdot_d
        tool = model.frames[frame]
        pose = (data.oMi[tool.parentJoint] * tool.placement).homogeneous
        return jac, xdot_d + self.gain * pose_error(pose, target)


def check_target(target: object) -> np.ndarray:
    """A 4x4 rigid transform (finite, orthonormal rotation) or InputError."""
    try:
        pose = np.asarray(target, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"target must be a 4x4 pose, got {target!r}") from exc
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        raise InputError(f"target must be a finite 4x4 pose, got shape {pose.shape}")
    rotation = pose[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6) or np.linalg.det(rotation) < 0:
        raise InputError("target rotation must be orthonormal with determinant +1")
    return pose


def check_dt(dt: object) -> float:
    try:
        value = float(dt)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InputError(f"dt must be a number of seconds, got {dt!r}") from exc
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"dt must be a finite number of seconds > 0, got {dt!r}")
    return value


class TickBuilder:
    """Builds the :class:`TickProblem` of every tick for a robot in a scene.

    ``robot`` is given in its own base frame; with a scene it is placed at
    ``scene.base_pose`` and every pose and twist is in the scene's world frame.
    """

    def __init__(self, robot: Robot, scene: Scene | None, config: IKConfig) -> None:
        self.config = config
        self.robot = robot.placed(scene.base_pose) if scene is not None else robot
        n = self.robot.n
        self.M = weight_matrix(self.robot, config.weights)
        payload = scene.payload.placement()[:3, 3] if scene is not None else None
        self.objective = Objective(self.robot, config.objective, payload)
        self.task = PoseTask(self.robot, config.task.gain)
        self.limits = JointLimits(self.robot, config.joint_limits.gain)
        self.engine: DistanceEngine | None = None
        self.dampers: DistanceDampers | None = None
        pairs = monitored = 0
        if scene is not None:
            dist = config.distances
            self.engine = DistanceEngine(
                self.robot,
                scene,
                dist.detection_distance,
                dist.exact_within,
                seam_band=dist.seam_band,
            )
            pairs = len(self.engine.pairs.group)
            monitored = len(self.engine.names)
            pair_names = tuple(self.engine.pair_name(k) for k in range(pairs))
            self.dampers = DistanceDampers(
                pair_names, 2 * n + 1, n + 1, dist.safety_distance, dist.gain
            )
        self.velocity: VelocityLimits | None = None
        if config.joint_limits.velocity is not None:
            if len(config.joint_limits.velocity) != n:
                raise ConfigError(
                    f"field 'joint_limits.velocity' must hold {n} values, "
                    f"got {list(config.joint_limits.velocity)}"
                )
            self.velocity = VelocityLimits(
                self.robot,
                np.array(config.joint_limits.velocity),
                2 * n + pairs + 1,
                n + 1 + monitored,
            )
        self.names = dict(zip(self.limits.ids.tolist(), self.limits.names, strict=True))
        if self.dampers is not None:
            self.names |= {2 * n + 1 + k: name for k, name in enumerate(self.dampers.names)}
        if self.velocity is not None:
            self.names |= dict(zip(self.velocity.ids.tolist(), self.velocity.names, strict=True))

    def build(
        self, q: object, xdot_d: object, dt: object, target: object = None
    ) -> tuple[TickProblem, dict[str, float]]:
        """The problem at ``q`` for desired twist ``xdot_d`` (6,), period ``dt`` (s) and
        optional desired pose ``target`` (4x4); and the time (s) of each phase."""
        robot = self.robot
        q = robot.check_q(q)
        xdot_d = as_vector("xdot_d", xdot_d, 6)
        dt = check_dt(dt)
        target = None if target is None else check_target(target)
        start = time.perf_counter()
        model, data = robot.model, robot.data
        pin.computeJointJacobians(model, data, q)
        pin.computeJointKinematicHessians(model, data, q)
        value, grad = self.objective.evaluate_current()
        jac, b = self.task.rows(xdot_d, target)
        kinematics = time.perf_counter()
        report = self.engine.compute_current() if self.engine is not None else None
        distances = time.perf_counter()
        parts = [self.limits.rows(q, dt)]
        if report is not None and self.dampers is not None:
            parts.append(self.dampers.rows(report, dt))
        if self.velocity is not None:
            parts.append(self.velocity.rows())
        rows = Rows.stack(parts, robot.n)
        k_h = self.config.objective.k_h
        problem = TickProblem(self.M, k_h * grad, jac, b, rows, value, grad, k_h, report)
        done = time.perf_counter()
        timings = {
            "kinematics": kinematics - start,
            "distances": distances - kinematics,
            "assembly": done - distances,
        }
        return problem, timings
