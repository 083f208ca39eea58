"""Objectives: the two terms of eq. (17) against independent computations and finite
differences, the weight matrix, and an objective written here passed to both methods."""

from __future__ import annotations

import numpy as np
import pytest

import dampath
from dampath import TickState, VelocityIK, WorkingSetIK
from dampath.config import IKConfig, WeightConfig
from dampath.errors import RobotModelError
from dampath.objective import (
    EPSILON,
    InverseManipulability,
    PayloadPotential,
    total,
    weight_matrix,
)


class Posture:
    """A user's objective: ``weight / 2 * |q - q0|^2`` (rad^2 and m^2 mixed)."""

    def __init__(self, q0: np.ndarray, weight: float) -> None:
        self.q0, self.weight = q0, weight

    def evaluate(self, state: TickState) -> tuple[float, np.ndarray]:
        error = state.q - self.q0
        return 0.5 * self.weight * float(error @ error), self.weight * error


def test_gradient_matches_finite_differences(scene, kaerot):
    ik = VelocityIK(kaerot, scene)
    assert len(ik.objectives) == 2  # both terms of eq. (17): the scene has a payload
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = kaerot.random_configuration(rng)
        h = 1e-6
        fd = np.array(
            [(ik.objective(q + h * e) - ik.objective(q - h * e)) / (2 * h) for e in np.eye(8)]
        )
        grad = ik.gradient(q)
        assert np.allclose(grad, fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(grad).max()))


def test_inverse_manipulability_is_the_tool_jacobian_determinant(kaerot, rng):
    term = InverseManipulability(kaerot, weight=2.0)
    state = TickState(kaerot)
    for _ in range(10):
        q = kaerot.random_configuration(rng)
        value, _ = term.evaluate(state.update(q))
        # the tool Jacobian moved from the tool point p to the world origin: v_O = v_p + p x w
        J, p = kaerot.jacobian_base(q), kaerot.fk_base(q)[:3, 3]
        shift = np.eye(6)
        shift[:3, 3:] = [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]
        spatial = shift @ J
        expected = 2.0 / np.sqrt(np.linalg.det(spatial @ spatial.T + EPSILON * np.eye(6)))
        assert value == pytest.approx(expected, rel=1e-9)
        # and without EPSILON, det(J J^T) does not depend on the reference point
        assert np.linalg.det(spatial @ spatial.T) == pytest.approx(np.linalg.det(J @ J.T), rel=1e-9)


def test_payload_potential_is_the_sum_over_the_points(scene, kaerot, rng):
    robot = kaerot.placed(scene.base_pose)
    points = [("link3", (0.0, 0.0, 0.0)), ("link5", (0.1, 0.0, 0.05))]
    centre = scene.payload.placement[:3, 3]
    term = PayloadPotential(robot, points, centre, weight=1e-4)
    state = TickState(robot)
    for _ in range(10):
        q = robot.random_configuration(rng)
        value, _ = term.evaluate(state.update(q))
        payload = (robot.fk(q) @ np.append(centre, 1.0))[:3]
        expected = sum(
            1e-4 / np.sum(((robot.frame_pose(q, f) @ np.append(xyz, 1.0))[:3] - payload) ** 2)
            for f, xyz in points
        )
        assert value == pytest.approx(expected, rel=1e-12)
    with pytest.raises(RobotModelError, match="no frame 'elbow'"):
        PayloadPotential(robot, [("elbow", (0.0, 0.0, 0.0))], centre, 1e-4)


def test_objective_is_finite_at_a_singular_configuration(kaerot):
    """Arm stretched straight (joints 2..7 at zero where allowed): J loses rank."""
    ik = VelocityIK(kaerot, None)
    q = np.clip(np.zeros(8), kaerot.limits.lower, kaerot.limits.upper)
    value, grad = ik.objective(q), ik.gradient(q)
    assert np.isfinite(value) and np.all(np.isfinite(grad))
    assert np.all(np.isfinite(ik.step(q, np.zeros(6), 1e-3).qdot))


def test_weight_matrix(kaerot):
    M = weight_matrix(kaerot, WeightConfig(revolute=2.0, prismatic=0.5))
    assert np.array_equal(np.diag(M), [0.5] + [2.0] * 7)  # the platform is q[0]
    assert np.array_equal(weight_matrix(kaerot, WeightConfig(per_joint=(1,) * 8)), np.eye(8))
    with pytest.raises(dampath.ConfigError, match="weights.per_joint' must hold 8 values"):
        VelocityIK(kaerot, None, IKConfig.model_validate({"weights": {"per_joint": [1.0, 2.0]}}))


def test_a_user_objective_enters_both_methods(unbounded_kaerot, rng):
    kaerot = unbounded_kaerot
    config = IKConfig.model_validate({"objective": {"manipulability_weight": 0.0}})
    q0 = kaerot.neutral()
    posture = Posture(q0, 3.0)
    qp = VelocityIK(kaerot, None, config, objectives=[posture])
    ws = WorkingSetIK(kaerot, None, config, objectives=[posture])
    for _ in range(10):
        lo, hi = kaerot.limits.lower, kaerot.limits.upper
        q = rng.uniform(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo))
        xdot = rng.normal(scale=0.05, size=6)
        problem = qp.build(q, xdot, 1e-3)
        assert np.allclose(problem.grad_H, 3.0 * (q - q0))
        a, b = qp.solve(problem), ws.solve(problem)
        J, k_h = kaerot.jacobian_base(q), qp.config.objective.k_h
        pinv = J.T @ np.linalg.inv(J @ J.T)  # M = I
        expected = pinv @ xdot - k_h * (np.eye(8) - pinv @ J) @ (3.0 * (q - q0))
        assert np.allclose(a.qdot, expected, atol=1e-9) and np.allclose(b.qdot, expected, atol=1e-9)
    value, grad = total([posture, posture], TickState(kaerot).update(q0 + 0.1))
    assert value == pytest.approx(2 * 0.5 * 3.0 * 8 * 0.01) and np.allclose(grad, 0.6)
    with pytest.raises(dampath.InputError, match=r"objectives\[0\]"):
        VelocityIK(kaerot, objectives=[object()])


def test_a_non_finite_objective_is_refused(kaerot):
    class Broken:
        def evaluate(self, state):
            return 0.0, np.full(state.robot.n, np.nan)

    ik = VelocityIK(kaerot, objectives=[Broken()])
    with pytest.raises(dampath.NumericalError, match="non-finite gradient"):
        ik.step(kaerot.neutral(), np.zeros(6), 1e-3)

    class NoValue:
        def evaluate(self, state):
            return np.inf, np.zeros(state.robot.n)

    with pytest.raises(dampath.NumericalError, match="NoValue.evaluate gave H = inf"):
        VelocityIK(kaerot, objectives=[NoValue()]).step(kaerot.neutral(), np.zeros(6), 1e-3)


@pytest.mark.parametrize(
    ("gradient", "message"),
    [
        (lambda n: np.zeros(1), r"Misshapen.evaluate's gradient must have shape \(8,\), got"),
        (lambda n: np.zeros((n, 1)), r"must have shape \(8,\), got shape \(8, 1\)"),
        (lambda n: "no", "gradient must hold real numbers, got strings"),
        (lambda n: np.zeros(n, dtype=complex), "gradient must hold real numbers, got complex"),
        (lambda n: [0.0] * (n - 1) + [True], "gradient must hold real numbers only"),
    ],
)
def test_a_misshapen_user_gradient_is_refused_not_broadcast(kaerot, gradient, message):
    class Misshapen:
        def evaluate(self, state):
            return 0.0, gradient(state.robot.n)

    ik = VelocityIK(kaerot, objectives=[Misshapen()])
    with pytest.raises(dampath.InputError, match=message):
        ik.step(kaerot.neutral(), np.zeros(6), 1e-3)
