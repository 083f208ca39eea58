"""The rows' ticks: dampath's solvers, Pink as its users run it (one ``Configuration``
kept, ``update(q)`` each tick; with or without its collision barrier), and the native
floor: the native calls a tick cannot avoid."""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from dampath import kernels
from dampath.bench.states import State, Tick
from dampath.distances.narrow_phase import CoalNarrowPhase, distance_data
from dampath.qp import SOLVER_SETTINGS, VelocityIK, daqp_arrays, tick_qp
from dampath.result import StepResult
from dampath.solver import IKSolver


class NativeFloor:
    """The native calls of a QP tick, on copies of its data, with the pairs its engine
    measured and the problem it solved (both taken outside the timed span): the joint
    Jacobians, coal on those pairs as the engine reaches it (from
    C++, or through Pinocchio's placements and ``computeDistances``), and DAQP."""

    def __init__(self, qp: VelocityIK) -> None:
        self.model = qp.robot.model
        self.data = self.model.createData()
        self.engine = qp.engine
        self.core = self.gdata = None
        if isinstance(getattr(qp.engine, "narrow", None), CoalNarrowPhase):
            self.core = CoalNarrowPhase(qp.engine.geometry, qp.engine.n_bodies, qp.engine.pairs)
        elif qp.engine is not None:
            self.gdata = distance_data(qp.engine.geometry)
            self.active = np.ones(len(qp.engine.geometry.collisionPairs), dtype=bool)

    def seconds(self, state: State, measured: np.ndarray, result: StepResult) -> float:
        """Time of the native calls of the tick ``result`` solved at ``state``, coal on the
        collision pairs ``measured`` (indices)."""
        engine, poses = self.engine, None
        if self.gdata is not None:
            wanted = np.zeros(self.active.size, dtype=bool)
            wanted[measured] = True
            for k in np.flatnonzero(wanted != self.active).tolist():
                switch = (
                    self.gdata.activateCollisionPair
                    if wanted[k]
                    else self.gdata.deactivateCollisionPair
                )
                switch(k)
            self.active = wanted.copy()
        if self.core is not None:
            pin.forwardKinematics(self.model, self.data, state[0])
            joints = np.array([m.homogeneous for m in self.data.oMi])
            poses = np.ascontiguousarray(joints[engine._body_joint] @ engine._body_local)
        arrays = daqp_arrays(tick_qp(result.problem))
        start = time.perf_counter()
        pin.computeJointJacobians(self.model, self.data, state[0])
        if self.core is not None:
            self.core.core.measure(poses, measured)
        elif self.gdata is not None:
            pin.updateGeometryPlacements(self.model, self.data, engine.geometry, self.gdata)
            pin.computeDistances(engine.geometry, self.gdata)
        kernels.daqp_solve(*arrays, SOLVER_SETTINGS["daqp"]["primal_tol"])  # as the tick
        return time.perf_counter() - start


def pink_tick(qp: VelocityIK, dt: float, barrier: bool) -> Tick | None:
    """Pink's ``solve_ik`` for the same robot (frame task, posture task, configuration
    limits, daqp), with its self-collision barrier over the same geometry model and pairs
    when ``barrier``; None when pin-pink is not installed."""
    try:
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.tasks import FrameTask, PostureTask
    except ImportError:
        return None
    robot = qp.robot
    task = FrameTask(robot.tool_frame, position_cost=1.0, orientation_cost=1.0, gain=1.0)
    posture = PostureTask(cost=1e-3)
    posture.set_target(robot.neutral())
    limits = [pink.limits.ConfigurationLimit(robot.model)]
    barriers, collision = [], {}
    if barrier and qp.engine is not None:
        geometry = qp.engine.geometry.copy()
        collision = {"collision_model": geometry, "collision_data": pin.GeometryData(geometry)}
        safety = qp.config.distances.safety_distance
        barriers = [SelfCollisionBarrier(n_collision_pairs=10, d_min=safety)]
    configuration = pink.Configuration(
        robot.model, robot.model.createData(), robot.neutral(), **collision
    )

    def tick(state: State) -> object:
        configuration.update(state[0])
        task.set_target(pin.SE3(state[2][:3, :3], state[2][:3, 3]))
        return pink.solve_ik(
            configuration, [task, posture], dt, solver="daqp", limits=limits, barriers=barriers
        )

    return tick


def dampath_tick(solver: IKSolver, dt: float) -> Tick:
    return lambda state: solver.step(state[0], state[1], dt, target=state[2])
