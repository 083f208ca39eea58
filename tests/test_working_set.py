"""The paper's working-set method: ticks whose answer is known by hand, agreement with the QP
on random KAEROT ticks and along trajectories, the loop guards and the second-order check."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers
from hypothesis import given, settings
from hypothesis import strategies as st

import dampath
from dampath import Rows, StepStatus, TickProblem, VelocityIK, WorkingSetIK
from dampath.compare import compare_tick, random_ticks
from dampath.config import IKConfig
from dampath.working_set import (
    Basic,
    reduced_hessian_min_eigenvalue,
    solve_equality,
    solve_tick,
)


def small_problem(c, b, rows) -> TickProblem:
    """n = 3 joints, one task row sum(qdot) = b (redundancy 2), M = I, k_h = 1.

    ``rows``: (id, gradient, h, family) of the inequality rows g^T qdot <= h."""
    ids, G, h, family = (np.array(v) for v in zip(*rows, strict=True)) if rows else ([],) * 4
    k = len(ids)
    table = Rows(
        np.asarray(ids, dtype=int),
        tuple(f"r{i}" for i in ids),
        np.asarray(G, dtype=float).reshape(-1, 3),
        np.asarray(h, dtype=float),
        np.zeros(k),
        np.zeros(k),
        tuple(f"f{f}" for f in family),
    )
    c = np.asarray(c, dtype=float)
    J = np.ones((1, 3))
    return TickProblem(np.zeros(3), np.eye(3), c, J, np.array([b], dtype=float), table, 0.0, c, 1.0)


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


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_random_kaerot_ticks_agree_whenever_the_qp_is_feasible(scene, kaerot):
    qp, ws = VelocityIK(kaerot, scene), WorkingSetIK(kaerot, scene)
    counts = {0: 0, 1: 0, 2: 0}
    for q, xdot, dt in random_ticks(qp, 100, seed=5):
        tick = compare_tick(qp, ws, q, xdot, dt)
        if not tick.feasible:
            continue
        assert tick.ws.status is StepStatus.SOLVED
        assert tick.same_set, (tick.qp.active_names, tick.ws.active_names)
        scale = max(1.0, np.abs(tick.qp.qdot).max())
        assert tick.velocity_difference <= 1e-8 * scale
        assert tick.multiplier_difference <= 1e-6 * scale**2
        counts[tick.qp.active.size] += 1
    assert counts[0] > 2 and counts[1] > 8 and counts[2] > 8, counts  # velocity rows bind often


def test_mu_relates_to_the_paper_formula(scene, kaerot):
    ws = WorkingSetIK(kaerot, scene)
    checked = 0
    for q, xdot, dt in random_ticks(VelocityIK(kaerot, scene), 200, seed=6):
        if checked == 10:
            break
        ws.reset()
        result = ws.step(q, xdot, dt)
        if result.status is not StepStatus.SOLVED or result.working_set.size == 0:
            continue
        p = result.problem
        rows = [p.rows.index(name) for name in result.active_names]
        J_ew = np.vstack([p.J, p.rows.G[rows]])
        Minv = np.linalg.inv(p.M)
        drive = np.linalg.solve(J_ew @ Minv @ J_ew.T, np.concatenate([p.b, p.rows.h[rows]]))
        expected = p.k_h * result.mu_14 - drive[6:]
        assert np.allclose(result.multipliers, expected, rtol=1e-6, atol=1e-6)
        checked += 1
    assert checked == 10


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
    target = kaerot.fk_base(q)
    for _ in range(1500):
        q = q + 0.01 * qp.step(q, np.zeros(6), 0.01, target=target).qdot
    assert ws.second_order(q) > 0.0
    with pytest.raises(dampath.InputError, match="are not rows"):
        ws.second_order(q, [999])


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 3))
def test_solve_equality_is_the_weighted_projection_of_eqs_12_to_14(seed, working):
    """qdot = J_ew+ rhs - (I - J_ew+ J_ew) M^-1 c with J_ew+ from (13), and nu from (14)
    with the drive of rhs, for random M, task and working rows (n = 7, m = 3)."""
    rng = np.random.default_rng(seed)
    n, m = 7, 3
    M = np.diag(rng.uniform(0.2, 5.0, n))
    J, b, c = rng.normal(size=(m, n)), rng.normal(size=m), rng.normal(size=n)
    G, h = rng.normal(size=(4, n)), rng.normal(size=4)
    rows = Rows(np.arange(1, 5), tuple("abcd"), G, h, np.zeros(4), np.zeros(4), tuple("abcd"))
    problem = TickProblem(np.zeros(n), M, c, J, b, rows, 0.0, c / 2.0, 2.0)
    chosen = np.arange(working)
    solution = solve_equality(problem, chosen)
    J_ew = np.vstack([J, G[chosen]])
    rhs = np.concatenate([b, h[chosen]])
    Minv = np.linalg.inv(M)
    pinv = Minv @ J_ew.T @ np.linalg.inv(J_ew @ Minv @ J_ew.T)
    expected = pinv @ rhs - (np.eye(n) - pinv @ J_ew) @ Minv @ c
    scale = 1.0 + np.abs(expected).max()
    assert np.allclose(solution.qdot, expected, atol=1e-9 * scale)
    nu = -np.linalg.solve(J_ew @ Minv @ J_ew.T, J_ew @ Minv @ c + rhs)
    assert np.allclose(solution.mu, nu[m:], atol=1e-8 * (1.0 + np.abs(nu).max()))
    mu_14 = -np.linalg.solve(J_ew @ Minv @ J_ew.T, J_ew @ Minv @ (c / 2.0))[m:]
    assert np.allclose(solution.mu_14, mu_14, atol=1e-8 * (1.0 + np.abs(mu_14).max(initial=0.0)))
    assert np.allclose(
        M @ solution.qdot + c + J_ew.T @ np.concatenate([solution.y, solution.mu]),
        0,
        atol=1e-8 * scale,
    )
