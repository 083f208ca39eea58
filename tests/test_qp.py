"""The per-tick QP: closed form without active constraints, KKT conditions, agreement of the
backends, limits and obstacles respected in closed loop, infeasible ticks and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import dampath
from conftest import CONFIGS, exact_engine, manway_scene
from dampath import Rows, StepStatus, VelocityIK
from dampath.config import IKConfig
from dampath.task import pose_error

BACKENDS = [s for s in ("daqp", "proxqp", "osqp", "quadprog") if s in qpsolvers.available_solvers]
#: KKT tolerance per backend: the active-set solvers are exact, the others iterative.
KKT_TOL = {"daqp": 1e-8, "quadprog": 1e-8, "proxqp": 1e-6, "osqp": 1e-5}


def config(**sections) -> IKConfig:
    return IKConfig.model_validate(sections)


def weighted_closed_form(J, M, b, grad, k_h):
    """qdot = J+ b - k_h (I - J+ J) M^-1 grad H, J+ = M^-1 J^T (J M^-1 J^T)^-1 (eq. 13)."""
    Minv = np.linalg.inv(M)
    pinv = Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)
    return pinv @ b - k_h * (np.eye(M.shape[0]) - pinv @ J) @ Minv @ grad


def test_unconstrained_step_is_the_weighted_closed_form(unbounded_kaerot):
    kaerot = unbounded_kaerot
    rng = np.random.default_rng(4)
    for _ in range(20):
        weights = tuple(rng.uniform(0.2, 5.0, kaerot.n))
        ik = VelocityIK(kaerot, None, config(weights={"per_joint": weights}))
        lo, hi = kaerot.limits.lower, kaerot.limits.upper
        q = rng.uniform(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo))
        xdot = rng.normal(scale=0.05, size=6)
        result = ik.step(q, xdot, 1e-3)
        assert result.status is StepStatus.SOLVED and result.active.size == 0
        k_h = ik.config.objective.k_h
        expected = weighted_closed_form(
            kaerot.jacobian_base(q), np.diag(weights), xdot, ik.gradient(q), k_h
        )
        assert np.allclose(result.qdot, expected, atol=1e-9, rtol=0)


def test_target_closes_the_loop_on_the_pose_error(kaerot):
    ik = VelocityIK(kaerot, None, config(objective={"k_h": 0.0}, task={"gain": 5.0}))
    q = kaerot.neutral()
    target = kaerot.fk_base(q + 0.01)
    result = ik.step(q, np.zeros(6), 1e-3, target=target)
    error = pose_error(kaerot.fk_base(q), target)
    assert np.allclose(result.problem.b, 5.0 * error)
    assert np.allclose(kaerot.jacobian_base(q) @ result.qdot, 5.0 * error, atol=1e-9)


def tick_with_active(robot: dampath.Robot, count: int, seed: int):
    """(q, xdot, dt) of a tick whose solution has ``count`` active joint-limit rows: the
    joints the free solution moves fastest are placed so close to the limit they move to
    that their rows cut it."""
    ik = VelocityIK(robot, None)
    rng = np.random.default_rng(seed)
    dt = 1e-3
    lo, hi = robot.limits.lower, robot.limits.upper
    for _ in range(100):
        q = rng.uniform(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo))
        xdot = rng.normal(scale=0.2, size=6)
        free = ik.step(q, xdot, dt).qdot
        for k in np.argsort(-np.abs(free))[:count]:
            gap = 0.3 * abs(free[k]) * dt / 0.5  # the row allows 30 % of the free speed
            q[k] = hi[k] - gap if free[k] > 0 else lo[k] + gap
        result = ik.step(q, xdot, dt)
        if result.status is StepStatus.SOLVED and result.active.size == count:
            return q, xdot, dt
    raise AssertionError(f"no tick with {count} active rows found")


@pytest.mark.parametrize("count", [0, 1, 2])
def test_backends_agree_and_satisfy_kkt(kaerot, count):
    q, xdot, dt = tick_with_active(kaerot, count, seed=count)
    results = {}
    for backend in BACKENDS:
        ik = VelocityIK(kaerot, None, config(solver={"name": backend}))
        result = ik.step(q, xdot, dt)
        assert_kkt(result, KKT_TOL[backend])
        results[backend] = result
    reference = results["daqp"]
    assert reference.active.size == count
    for backend, result in results.items():
        assert np.allclose(result.qdot, reference.qdot, atol=1e-5), backend
        assert np.array_equal(result.active, reference.active), backend
        assert np.allclose(result.multipliers, reference.multipliers, atol=1e-4), backend


def assert_kkt(result, tol):
    """Stationarity, primal and dual feasibility, complementarity of a solved tick."""
    p = result.problem
    x, z, y = result.qdot, result.duals, result.task_duals
    G, h = p.rows.G, p.rows.h
    scale = 1.0 + np.abs(p.c).max() + np.abs(p.b).max()
    assert np.abs(p.M @ x + p.c + p.J.T @ y + G.T @ z).max() <= tol * scale
    assert np.abs(p.J @ x - p.b).max() <= tol * scale
    assert np.all(G @ x - h <= tol * scale)
    assert np.all(z >= -tol * scale)
    assert np.abs(z * (G @ x - h)).max() <= tol * scale


def test_multipliers_relate_to_the_paper_mu(kaerot):
    """z_W = k_h mu_14 - S (J_ew M^-1 J_ew^T)^-1 [b; h_W] for the active rows W."""
    q, xdot, dt = tick_with_active(kaerot, 2, seed=2)
    ik = VelocityIK(kaerot, None)
    result = ik.step(q, xdot, dt)
    p = result.problem
    rows = [p.rows.index(name) for name in result.active_names]
    J_ew = np.vstack([p.J, p.rows.G[rows]])
    Minv = np.linalg.inv(p.M)
    inverse = np.linalg.inv(J_ew @ Minv @ J_ew.T)
    mu_14 = -(inverse @ J_ew @ Minv @ p.grad_H)[6:]
    drive = (inverse @ np.concatenate([p.b, p.rows.h[rows]]))[6:]
    assert np.allclose(result.multipliers, p.k_h * mu_14 - drive, atol=1e-8)


def test_joint_pushed_against_its_limit_stops_there(kaerot):
    """The cheap platform takes a twist along its axis until its upper limit stops it."""
    ik = VelocityIK(kaerot, None, config(weights={"prismatic": 0.01}, objective={"k_h": 0.0}))
    q = kaerot.neutral()
    q[0] = 0.3
    dt, lo, hi = 2e-3, kaerot.limits.lower, kaerot.limits.upper
    twist = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])  # 0.3 m/s along base z, the platform axis
    for _ in range(1000):
        q = q + dt * ik.step(q, twist, dt).qdot
        assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)  # solver precision
    assert q[0] == pytest.approx(hi[0], abs=1e-6)


def test_link_driven_towards_an_obstacle_stops_at_safety_distance(tmp_path, kaerot):
    """The platform pushes the arm into the manway: the first link to meet a wall stops at
    d_s.

    Checked after every tick with the exact distances. While a link slides along a face the
    linear prediction misses a second-order term (dt |qdot|)^2 kappa; 1e-6 m bounds it."""
    scene = manway_scene(tmp_path, offset=0.3)
    cfg = config(weights={"prismatic": 0.01}, objective={"k_h": 0.0})
    ik = VelocityIK(kaerot, scene, cfg)
    truth = exact_engine(ik.robot, scene)
    safety = cfg.distances.safety_distance
    q, dt = scene.home(8), 2e-3
    inward = scene.base_pose[:3, 2]
    twist = np.concatenate([0.3 * inward, np.zeros(3)])
    for _ in range(600):
        q = q + dt * ik.step(q, twist, dt).qdot
        report = truth.compute(q)
        assert report.distance.min() >= safety - 1e-6
    name, distance = report.minimum()
    assert distance == pytest.approx(safety, abs=1e-3), name


def test_infeasible_tick_relaxes_the_task_safely(kaerot):
    """Every joint at a limit and a twist that needs them all outwards: relaxed, safe."""
    ik = VelocityIK(kaerot, None, config(objective={"k_h": 0.0}))
    lo, hi = kaerot.limits.lower, kaerot.limits.upper
    q = np.where(np.arange(8) % 2 == 0, hi, lo)
    outwards = np.where(np.arange(8) % 2 == 0, 1.0, -1.0) * 0.1
    twist = kaerot.jacobian_base(q) @ outwards
    result = ik.step(q, twist, 1e-3)
    assert result.status is StepStatus.TASK_RELAXED
    assert np.all(np.isfinite(result.qdot)) and result.task_residual > 1e-3
    next_q = q + 1e-3 * result.qdot
    assert np.all(next_q >= lo - 1e-12) and np.all(next_q <= hi + 1e-12)


def test_contradictory_rows_stop_the_robot(kaerot):
    from dataclasses import replace

    ik = VelocityIK(kaerot, None)
    problem = ik.build(kaerot.neutral(), np.zeros(6), 1e-3)
    G = np.zeros((2, 8))
    G[0, 3], G[1, 3] = 1.0, -1.0  # qdot_3 <= -1 and qdot_3 >= 1
    rows = Rows(
        np.array([1, 2]),
        ("a", "b"),
        G,
        np.array([-1.0, -1.0]),
        np.zeros(2),
        np.zeros(2),
        ("x", "x"),
    )
    solved = ik.solve(replace(problem, rows=rows))
    assert solved.status is StepStatus.INFEASIBLE and np.array_equal(solved.qdot, np.zeros(8))
    assert solved.active.size == 0 and np.all(np.isfinite(solved.duals))


def test_config_file_and_errors(tmp_path, kaerot):
    assert IKConfig.from_yaml(CONFIGS / "ik.yaml") == IKConfig()
    bad = tmp_path / "ik.yaml"
    bad.write_text("solver:\n  name: cvxopt\n")
    with pytest.raises(dampath.ConfigError, match="backend 'cvxopt' is not installed"):
        VelocityIK(kaerot, None, IKConfig.from_yaml(bad))
    bad.write_text("distances:\n  gain: 1.5\n")
    with pytest.raises(dampath.ConfigError, match=r"field 'distances.gain'.*\(got 1.5\)"):
        IKConfig.from_yaml(bad)


def test_backends_agree_on_a_tick_with_an_active_distance(tmp_path, kaerot):
    """link1 close to the manway's outer face; dt chosen so that its damper cuts the free
    solution's approach speed to 30 %: a solved tick with one distance row active (link1's
    or that of the link the arm then moves instead)."""
    sections = {
        "weights": {"prismatic": 0.01},
        "objective": {"k_h": 0.0},
        "distances": {"detection_distance": 0.15},
    }
    scene = manway_scene(tmp_path, offset=0.65)
    ik = VelocityIK(kaerot, scene, config(**sections))
    q = scene.home(8)
    q[0] = 0.45  # link1 about 0.12 m from the manway's outer face
    report = ik.engine.compute(q)
    k = report.names.index("link1/manway")
    gap = report.distance[k] - ik.config.distances.safety_distance
    assert 0.05 < gap < 0.13
    rng = np.random.default_rng(0)
    for _ in range(50):
        twist = np.concatenate([0.3 * scene.base_pose[:3, 2], np.zeros(3)])
        twist += rng.normal(scale=0.05, size=6)
        free = ik.step(q, twist, 1e-6)
        rows = free.problem.rows
        row = rows.index("link1/manway")
        speed = rows.G[row] @ free.qdot  # approach speed of link1 to the face, m/s
        if speed <= 0:
            continue
        dt = 0.5 * gap / (0.3 * speed)
        reference = ik.step(q, twist, dt)
        names = reference.active_names
        distance_row = len(names) == 1 and not names[0].endswith(("/min", "/max"))
        if reference.status is StepStatus.SOLVED and distance_row:
            break
    else:
        raise AssertionError("no solved tick with one distance damper active")
    for backend in BACKENDS:
        solver = VelocityIK(kaerot, scene, config(**sections, solver={"name": backend}))
        result = solver.step(q, twist, dt)
        assert result.status is StepStatus.SOLVED, backend
        assert_kkt(result, KKT_TOL[backend])
        assert np.array_equal(result.active, reference.active), backend
        assert np.allclose(result.qdot, reference.qdot, atol=1e-5), backend


def test_velocity_limits_bound_every_joint(kaerot):
    limit = (0.05,) * 8
    ik = VelocityIK(kaerot, None, config(joint_limits={"velocity": limit}))
    q = kaerot.neutral()
    result = ik.step(q, np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]), 1e-3)
    assert result.status is StepStatus.TASK_RELAXED  # 0.3 m/s needs faster joints
    assert np.all(np.abs(result.qdot) <= 0.05 + 1e-9)
    assert np.any(np.isclose(np.abs(result.qdot), 0.05))
    assert result.active.size and all(name.endswith(("/-v", "/+v")) for name in result.active_names)
    with pytest.raises(dampath.ConfigError, match="joint_limits.velocity' must hold 8 values"):
        VelocityIK(kaerot, None, config(joint_limits={"velocity": (1.0,)}))
