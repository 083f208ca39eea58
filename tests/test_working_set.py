"""The paper's working-set method: ticks whose answer is known by hand, agreement with the QP
on random KAEROT ticks and along trajectories, the loop guards and the second-order check."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import dampath
from dampath.compare import compare_tick, compare_trajectory, random_ticks
from dampath.config import IKConfig
from dampath.constraints import Rows
from dampath.problem import TickProblem
from dampath.qp import VelocityIK
from dampath.result import StepStatus
from dampath.working_set import Basic, WorkingSetIK, reduced_hessian_min_eigenvalue, solve_tick


def small_problem(c, b, rows) -> TickProblem:
    """n = 3 joints, one task row sum(qdot) = b (redundancy 2), M = I, k_h = 1.

    ``rows``: (id, gradient, h, family) of the inequality rows g^T qdot <= h."""
    ids, G, h, family = (np.array(v) for v in zip(*rows, strict=True)) if rows else ([],) * 4
    table = Rows(
        np.asarray(ids, dtype=int),
        tuple(f"r{i}" for i in ids),
        np.asarray(G, dtype=float).reshape(-1, 3),
        np.asarray(h, dtype=float),
        np.asarray(family, dtype=int),
    )
    c = np.asarray(c, dtype=float)
    J = np.ones((1, 3))
    return TickProblem(np.eye(3), c, J, np.array([b], dtype=float), table, 0.0, c, 1.0, None)


def qp_answer(problem: TickProblem) -> np.ndarray:
    """The same tick by qpsolvers directly: an independent check of the hand answer."""
    rows = problem.rows
    return qpsolvers.solve_qp(
        problem.M, problem.c, rows.G, rows.h, problem.J, problem.b, solver="quadprog"
    )


X0_MAX = (2, [1.0, 0.0, 0.0], 0.0, 1)  # joint 0 at its upper limit: qdot_0 <= 0
X1_MAX = (4, [0.0, 1.0, 0.0], 0.0, 2)


def test_joint_at_limit_pushed_outwards_stays_with_keeping_multiplier():
    problem = small_problem([-1.0, 0.0, 0.0], 0.0, [X0_MAX])  # grad H drives qdot_0 > 0
    for previous in (frozenset({2}), frozenset()):
        result = solve_tick(problem, previous, 1e-9)
        assert result.status is StepStatus.SOLVED
        assert result.working_set.tolist() == [2]
        assert result.multipliers == pytest.approx([1.0])  # mu >= 0 keeps (eq. 8)
        assert np.allclose(result.qdot, 0.0) and np.allclose(result.qdot, qp_answer(problem))


def test_joint_at_limit_pulled_inwards_is_released():
    problem = small_problem([1.0, 0.0, 0.0], 0.0, [X0_MAX])  # grad H drives qdot_0 < 0
    result = solve_tick(problem, frozenset({2}), 1e-9)
    assert result.status is StepStatus.SOLVED and result.working_set.size == 0
    assert result.iterations == 2  # W = {2}: mu = -1 < 0, released; then W = {} accepted
    assert np.allclose(result.qdot, [-2 / 3, 1 / 3, 1 / 3])
    assert np.allclose(result.qdot, qp_answer(problem))


def test_two_constraints_at_once_with_redundancy_two():
    problem = small_problem([-1.0, -1.0, 0.0], 0.0, [X0_MAX, X1_MAX])
    result = solve_tick(problem, frozenset(), 1e-9)
    assert result.status is StepStatus.SOLVED
    assert result.working_set.tolist() == [2, 4]
    assert np.allclose(result.multipliers, [1.0, 1.0]) and np.allclose(result.qdot, 0.0)
    assert np.allclose(result.qdot, qp_answer(problem))


def test_third_predicted_violation_with_full_set_is_exchanged():
    """W = {A, B} full; C (same family as B, tighter) is predicted violated: C replaces B."""
    a = (2, [1.0, 0.0, 0.0], 0.0, 1)
    b = (4, [0.0, 1.0, 0.0], 0.3, 2)
    c = (17, [0.0, 1.0, 0.0], 0.1, 2)
    problem = small_problem([-1.0, -1.0, 0.0], 1.0, [a, b, c])
    result = solve_tick(problem, frozenset({2, 4}), 1e-9)
    assert result.status is StepStatus.SOLVED
    assert result.working_set.tolist() == [2, 17]
    assert np.allclose(result.qdot, [0.0, 0.1, 0.9])
    assert np.allclose(result.multipliers, [1.9, 1.8])  # by hand from stationarity
    assert np.allclose(result.qdot, qp_answer(problem))


def test_zero_multiplier_rules():
    problem = small_problem([0.0, 0.0, 0.0], 0.0, [X0_MAX])
    result = solve_tick(problem, frozenset({2}), 1e-9)  # mu = 0 and 2 was in W(k-1)
    assert result.status is StepStatus.SOLVED and result.multipliers == pytest.approx([0.0])
    assert result.carried == frozenset()  # (ii B): it leaves W for the next tick
    basic = Basic(problem, frozenset(), 1e-9, 50)
    assert basic.carried([0], np.array([0.0])) == frozenset({2})  # (ii A): a new one stays


def test_infeasible_tick_stops_with_a_clear_status():
    rows = [X0_MAX, X1_MAX, (6, [0.0, 0.0, 1.0], 0.0, 3)]  # all three <= 0, but sum = 1
    result = solve_tick(small_problem([0.0, 0.0, 0.0], 1.0, rows), frozenset(), 1e-9, 50)
    assert result.status in (StepStatus.CYCLED, StepStatus.ITERATION_LIMIT)
    assert np.array_equal(result.qdot, np.zeros(3)) and result.iterations <= 50


def test_random_kaerot_ticks_agree_whenever_the_qp_is_feasible(scene, kaerot):
    qp, ws = VelocityIK(kaerot, scene), WorkingSetIK(kaerot, scene)
    counts = {0: 0, 1: 0, 2: 0}
    for q, xdot, dt in random_ticks(qp, 100, seed=5):
        tick = compare_tick(qp, ws, q, xdot, dt)
        if not tick.feasible:
            continue
        assert tick.ws_status is StepStatus.SOLVED
        assert tick.same_set, (tick.qp_active, tick.working_set)
        scale = max(1.0, np.abs(tick.qp_qdot).max())
        assert tick.velocity_difference <= 1e-8 * scale
        assert tick.multiplier_difference <= 1e-6 * max(1.0, np.abs(tick.qp_qdot).max() ** 2)
        counts[tick.qp_active.size] += 1
    assert counts[0] > 15 and counts[1] > 8 and counts[2] > 2, counts


def test_mu_relates_to_the_paper_formula(scene, kaerot):
    ws = WorkingSetIK(kaerot, scene)
    checked = 0
    for q, xdot, dt in random_ticks(VelocityIK(kaerot, scene), 200, seed=6):
        if checked == 10:
            break
        result = ws.step(q, xdot, dt, working_set=())
        if result.status is not StepStatus.SOLVED or result.working_set.size == 0:
            continue
        p = result.problem
        rows = np.searchsorted(p.rows.ids, result.working_set)
        J_ew = np.vstack([p.J, p.rows.G[rows]])
        Minv = np.linalg.inv(p.M)
        drive = np.linalg.solve(J_ew @ Minv @ J_ew.T, np.concatenate([p.b, p.rows.h[rows]]))
        expected = p.k_h * result.mu_14 - drive[6:]
        assert np.allclose(result.multipliers, expected, rtol=1e-6, atol=1e-6)
        checked += 1
    assert checked == 10


def test_trajectories_agree_when_a_limit_enters_and_leaves(kaerot):
    """The platform runs into its upper limit and back out: id 16 enters, then leaves."""
    cfg = IKConfig.model_validate({"weights": {"prismatic": 0.01}, "objective": {"k_h": 0.0}})
    qp, ws = VelocityIK(kaerot, None, cfg), WorkingSetIK(kaerot, None, cfg)
    q0 = kaerot.neutral()
    q0[0] = 0.46

    def reference(t):
        return np.array([0.0, 0.0, 0.3 if t < 0.4 else -0.3, 0.0, 0.0, 0.0]), None

    for driver in ("qp", "working-set"):
        result = compare_trajectory(qp, ws, q0, reference, 2e-3, 400, driver=driver)
        assert result.fraction_same_sets == 1.0
        assert result.max_velocity_difference < 1e-8
        assert result.max_divergence < 1e-8
        assert (16,) in result.qp_sets and result.qp_sets[0] == () and result.qp_sets[-1] == ()


def test_second_order_condition_at_a_minimum_and_a_saddle():
    def constraint(q):
        return np.array([[0.0, 0.0, 1.0]])  # z = const

    def bowl(q):  # H = x^2 + y^2 + z^2: a strict minimum on the plane
        return 2 * q

    def saddle(q):  # H = x^2 - y^2
        return np.array([2 * q[0], -2 * q[1], 0.0])

    assert reduced_hessian_min_eigenvalue(np.zeros(3), bowl, constraint) == pytest.approx(2.0)
    assert reduced_hessian_min_eigenvalue(np.zeros(3), saddle, constraint) == pytest.approx(-2.0)


def test_second_order_at_an_optimised_kaerot_pose(kaerot):
    """Gradient flow on the self-motion manifold settles at a local minimum of H: the
    reduced Hessian is positive there."""
    cfg = IKConfig.model_validate({"objective": {"potential_weight": 0.0}, "task": {"gain": 20.0}})
    qp, ws = VelocityIK(kaerot, None, cfg), WorkingSetIK(kaerot, None, cfg)
    q = kaerot.neutral()
    target = kaerot.fk(q)
    for _ in range(1500):
        q = q + 0.01 * qp.step(q, np.zeros(6), 0.01, target=target).qdot
    assert ws.second_order(q) > 0.0
    with pytest.raises(dampath.InputError, match="are not rows"):
        ws.second_order(q, [999])
