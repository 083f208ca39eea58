"""One tick's state: q, the Pinocchio data after the tick's one kinematics pass, and the
distance report. Every part of a tick (objectives, the task, limits) reads its inputs from
it, and nothing else.

A solver keeps one :class:`TickState` and calls :meth:`TickState.update` once per tick, as
Pink keeps one ``Configuration``, then gives it its engine's distance report; everything
read from the state between two updates belongs to the q of the last update.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from dampath import kernels
from dampath.errors import RobotModelError

if TYPE_CHECKING:
    from dampath.clearance import DistanceReport
    from dampath.robots.robot import Robot


class TickState:
    """Kinematics of ``robot`` at one configuration, and its distances to a scene.

    ``update(q)`` runs forward kinematics with the joint Jacobians
    (``pinocchio.computeJointJacobians``), and only there; the solver then gives the state
    its distance report (``distances``: its engine's ``measure(state)``, which reads the
    state and calls nothing of it). The tick needs no kinematic Hessian (the
    manipulability kernel takes dJ/dq from J: :mod:`dampath.objective`);
    :meth:`kinematic_hessian` computes Pinocchio's on demand. ``timings`` holds the
    seconds of the two phases, ``kinematics`` and ``distances`` (the solver's).
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.q = np.full(robot.n, np.nan)  # no pass yet
        self.distances: DistanceReport | None = None
        self.timings: dict[str, float] = {}
        self._frames: dict[str, tuple[int, int, np.ndarray]] = {}  # id, joint, placement
        # Views and proxies into the Pinocchio data: they follow every pass, and reading
        # them is several times cheaper than asking the bindings each time.
        # (6, n): every joint's axis [v_O; omega], world frame (a one-dof model's comes as
        # a (6,) vector from the binding: the reshape keeps it a view)
        self.J = self.data.J.reshape(6, robot.n)
        # the joints' world rotations and translations: numpy views into data.oMi, which
        # follow every pass (the binding hands out views of Eigen's memory; a test guards it)
        placements = [self.data.oMi[j] for j in range(self.model.njoints)]
        self._rotations = [p.rotation for p in placements]
        self._translations = [p.translation for p in placements]
        self.poses = np.tile(np.eye(4), (self.model.njoints, 1, 1))  # oMi as (njoints, 4, 4)
        # support[j, k]: dof k moves joint j (Pinocchio's supports, as a mask)
        self.support = np.zeros((self.model.njoints, robot.n))
        for j in range(1, self.model.njoints):
            for k in self.model.supports[j]:
                if k > 0:
                    self.support[j, self.model.joints[k].idx_v] = 1.0

    def update(self, q: object) -> TickState:
        """The tick's one kinematics pass at ``q`` (shape ``(n,)``, finite; rad and m), no
        distances yet. A pass that fails leaves the state at no configuration
        (:meth:`forget`), never half of one."""
        q = self.robot.check_q(q)
        start = time.perf_counter()
        self.distances = None
        try:
            pin.computeJointJacobians(self.model, self.data, q)
            self.q = q
            self.poses = kernels.homogeneous(self._rotations, self._translations)
        except BaseException:
            self.forget()
            raise
        self.timings = {"kinematics": time.perf_counter() - start, "distances": 0.0}
        return self

    def forget(self) -> None:
        """Leave the state at no configuration: q NaN, no distances (after a pass, or the
        distances of one, that failed)."""
        self.q, self.distances = np.full(self.robot.n, np.nan), None

    def _frame(self, frame: str) -> tuple[int, int, np.ndarray]:
        """A named frame's index, its joint and its placement there (4x4), or
        RobotModelError."""
        if frame not in self._frames:
            if not self.model.existFrame(frame):
                raise RobotModelError(f"frame {frame!r} is not a frame of {self.robot.name}")
            index = self.model.getFrameId(frame)
            placed = self.model.frames[index]
            self._frames[frame] = (index, placed.parentJoint, placed.placement.homogeneous)
        return self._frames[frame]

    def frame_id(self, frame: str) -> int:
        """Pinocchio's index of a named frame, or RobotModelError."""
        return self._frame(frame)[0]

    def frame_placement(self, frame: str) -> tuple[int, np.ndarray]:
        """The joint a named frame is on and its placement there (4x4, m)."""
        _, joint, placement = self._frame(frame)
        return joint, placement

    def frame_pose(self, frame: str) -> np.ndarray:
        """4x4 pose of ``frame`` in the world (m)."""
        _, joint, placement = self._frame(frame)
        return self.poses[joint] @ placement

    def frame_jacobian(self, frame: str) -> np.ndarray:
        """6 x n Jacobian of ``frame``, world-aligned at its origin, rows [linear; angular]
        (Pinocchio's ``LOCAL_WORLD_ALIGNED``): from the spatial Jacobian, ``v_p = v_O +
        omega x p`` at the frame's origin p."""
        _, joint, placement = self._frame(frame)
        origin = self.poses[joint] @ placement[:, 3]
        return kernels.frame_jacobian(self.J, self.support[joint], origin[:3])

    def joint_jacobian(self, joint: int) -> np.ndarray:
        """6 x n spatial (world-frame) Jacobian of joint ``joint``: ``[v_O; omega]``, v_O the
        velocity of the body point at the world origin."""
        return self.J * self.support[joint]

    def point_rows(
        self, joints: np.ndarray, points: np.ndarray, directions: np.ndarray
    ) -> np.ndarray:
        """``d^T J(p)`` (k, n) for points p (k, 3; m, world) fixed to the bodies of
        ``joints`` (k,), along directions d (k, 3): how fast each point moves along its
        direction per unit joint velocity.

        ``J(p) = J_v - [p]x J_w`` from the spatial Jacobian, so ``d^T J(p) = d^T J_v +
        (p x d)^T J_w``, masked to each joint's support. The one routine for the Jacobians of
        points on bodies: the distance rows and the payload potential use it.
        """
        return kernels.point_rows(
            self.J,
            self.support,
            np.asarray(joints, dtype=np.int64),  # the kernels take any strides
            np.asarray(points, dtype=float),
            np.asarray(directions, dtype=float),
        )

    def point_jacobians(self, joints: np.ndarray, points: np.ndarray) -> np.ndarray:
        """World Jacobians (k, 3, n) of points (k, 3) fixed to the bodies of ``joints`` (k,):
        :meth:`point_rows` along the three axes."""
        k = len(joints)
        axes = np.tile(np.eye(3), (k, 1))
        rows = self.point_rows(np.repeat(joints, 3), np.repeat(points, 3, axis=0), axes)
        return rows.reshape(k, 3, self.robot.n)

    def kinematic_hessian(self, joint: int) -> np.ndarray:
        """``dJ[:, i]/dq_k`` as an array (6, n, n) indexed ``[row, i, k]``, J the joint's
        spatial Jacobian, from Pinocchio (``computeJointKinematicHessians`` at this q).

        The binding returns Eigen's column-major tensor data labelled as a C-ordered array;
        reading the same buffer in Fortran order gives the tensor (a test guards this).
        """
        pin.computeJointKinematicHessians(self.model, self.data)  # on demand: not per tick
        raw = pin.getJointKinematicHessian(self.model, self.data, joint, pin.WORLD)
        return np.asarray(raw).ravel(order="C").reshape(raw.shape, order="F")
