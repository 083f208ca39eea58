"""START (section 3.3): the optimal start theta(0), W(0) at a scenario's first waypoint, and
the optimality conditions (7), (8) and (10) read off there."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dampath import kernels
from dampath.config import IKConfig
from dampath.errors import ScenarioError
from dampath.qp import VelocityIK
from dampath.scenario import Scenario
from dampath.working_set import WorkingSetIK, solve_equality


@dataclass(frozen=True)
class StartReport:
    """START: theta(0), W(0) and the optimality conditions there.

    First order (7)-(8): ``position_error`` (m) and ``orientation_error`` (rad) of f = x,
    ``boundary_residual`` max |R_i| over W (r_w = 0), ``projected_gradient`` |Z_w grad H|,
    ``multipliers`` mu_14 of W (>= 0; empty when [J; G_W] is rank deficient, ``regular``
    False). Second order (10): ``second_order`` the smallest eigenvalue of the reduced
    Hessian. ``clearance`` the smallest distance (m).
    """

    q: np.ndarray
    working_set: tuple[int, ...]
    working_names: tuple[str, ...]
    position_error: float
    orientation_error: float
    boundary_residual: float
    projected_gradient: float
    multipliers: tuple[float, ...]
    regular: bool
    second_order: float
    clearance: float
    settled: bool
    ticks: int

    def conditions_hold(self, tolerance: float = 1e-4) -> bool:
        """(7), (8) and (10) at ``tolerance`` (m, rad, and grad H units)."""
        first = max(self.position_error, self.orientation_error, self.boundary_residual)
        return bool(
            self.regular
            and first < tolerance
            and self.projected_gradient < tolerance
            and all(m >= -tolerance for m in self.multipliers)
            and self.second_order > 0.0
        )


def optimal_start(scenario: Scenario, qp: VelocityIK, ws: WorkingSetIK) -> StartReport:
    """START: minimise H on the self-motion at the first waypoint, inside the limits and
    away from obstacles (the QP's own flow with zero twist, a raised k_h and the pose held
    by the task's feedback), then read off W(0) and the conditions (7), (8), (10)."""
    start = scenario.config.start
    target = scenario.path.poses[0]
    flow = VelocityIK(scenario.robot, scenario.scene, _flow_config(scenario.ik_config, start.k_h))
    q = qp.robot.check_q(start.seed)
    ticks = int(round(start.settle_time / start.dt))
    settled, used = False, ticks
    for tick in range(ticks):
        result = flow.step(q, np.zeros(6), start.dt, target=target)
        q = q + start.dt * result.qdot
        if np.abs(result.qdot).max() < start.tolerance:
            settled, used = True, tick + 1
            break
    error = kernels.pose_error(qp.fk(q), target)
    position, orientation = np.linalg.norm(error[:3]), np.linalg.norm(error[3:])
    if qp.task.beyond(position, orientation):
        raise ScenarioError(
            f"start pose not reached from start.seed: error {position:.4f} m, "
            f"{orientation:.4f} rad after START's {used} steps"
        )
    problem = qp.build(q, np.zeros(6), scenario.dt, target)
    solved = qp.solve(problem)
    index = {int(i): k for k, i in enumerate(problem.rows.ids)}
    rows = np.array([index[int(i)] for i in solved.active], dtype=int)
    J_ew = np.vstack([problem.J, problem.rows.G[rows]])
    _, singular, vt = np.linalg.svd(J_ew)
    null = vt[int(np.sum(singular > 1e-10)) :]
    equality = solve_equality(problem, rows)
    return StartReport(
        q=q,
        working_set=tuple(int(i) for i in solved.active),
        working_names=solved.active_names,
        position_error=float(np.linalg.norm(error[:3])),
        orientation_error=float(np.linalg.norm(error[3:])),
        boundary_residual=float(np.max(np.abs(problem.rows.value[rows]), initial=0.0)),
        projected_gradient=float(np.linalg.norm(null @ problem.grad_H)),
        multipliers=() if equality is None else tuple(equality.mu_14.tolist()),
        regular=equality is not None,
        second_order=ws.second_order(q, solved.active),
        clearance=float(problem.distances.distance.min()) if problem.distances else math.inf,
        settled=settled,
        ticks=used,
    )


def check_start(start: StartReport, scenario: Scenario) -> None:
    """The start must be reachable and free of collision, else one clear error."""
    tolerances = scenario.config.tolerances
    if start.clearance < 0.0:
        raise ScenarioError(
            f"start pose in collision: clearance {start.clearance:.4f} m after START"
        )
    if (
        start.position_error > tolerances.position
        or start.orientation_error > tolerances.orientation
    ):
        raise ScenarioError(
            f"start pose not reached from start.seed: error {start.position_error:.4f} m, "
            f"{start.orientation_error:.4f} rad"
        )


def _flow_config(config: IKConfig, k_h: float) -> IKConfig:
    """START's flow: the run's settings with ``k_h``, and a target as far as the seed's
    tool pose may be from the start pose (the flow pulls the tool there)."""
    objective = config.objective.model_copy(update={"k_h": k_h})
    task = config.task.model_copy(
        update={"max_position_error": 10.0, "max_orientation_error": math.pi}
    )
    return config.model_copy(update={"objective": objective, "task": task})
