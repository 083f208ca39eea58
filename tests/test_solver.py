"""The interface both methods share: build a tick's problem once, solve it, step = both;
input checks before anything is computed; the phases' timings."""

from __future__ import annotations

import numpy as np
import pytest

import dampath
from dampath import VelocityIK, WorkingSetIK


@pytest.mark.parametrize("method", [VelocityIK, WorkingSetIK])
def test_build_then_solve_is_step(scene, kaerot, method):
    ik = method(kaerot, scene)
    q, xdot, dt = scene.home(8), np.array([0.0, 0.0, -0.05, 0.0, 0.0, 0.0]), 1e-3
    target = ik.fk(q)
    problem = ik.build(q, xdot, dt, target)
    assert np.array_equal(problem.q, q)
    assert set(problem.timings) == {"kinematics", "distances", "objective", "assembly"}
    assert np.allclose(problem.c, ik.config.objective.k_h * problem.grad_H)
    assert pytest.approx(ik.objective(q)) == problem.H and np.allclose(
        problem.grad_H, ik.gradient(q)
    )
    assert len(set(problem.rows.names)) == len(problem.rows) == len(set(problem.rows.ids.tolist()))
    result = ik.solve(problem)
    assert {"solve", "total"} <= set(result.timings)
    assert result.timings["total"] == pytest.approx(
        sum(v for k, v in result.timings.items() if k != "total")
    )
    if isinstance(ik, WorkingSetIK):
        ik.reset()
    again = ik.step(q, xdot, dt, target)
    assert np.allclose(again.qdot, result.qdot, atol=1e-12)
    assert again.active.tolist() == result.active.tolist()
    assert again.active_names == result.active_names


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((np.full(8, np.nan), np.zeros(6), 1e-3), "q must be finite"),
        ((np.zeros(7), np.zeros(6), 1e-3), r"q must have shape \(8,\)"),
        ((None, np.zeros(5), 1e-3), r"xdot_d must have shape \(6,\)"),
        ((None, np.array([0, 0, np.inf, 0, 0, 0]), 1e-3), "xdot_d must be finite"),
        ((None, np.zeros(6), 0.0), "dt must be a finite number of seconds > 0, got 0.0"),
        ((None, np.zeros(6), -1e-3), "dt must be a finite number of seconds > 0"),
        ((None, np.zeros(6), float("nan")), "dt must be a finite number of seconds > 0"),
        ((None, np.zeros(6), "fast"), "dt must be a real number of seconds"),
    ],
)
@pytest.mark.parametrize("method", [VelocityIK, WorkingSetIK])
def test_bad_input_raises_input_error(kaerot, method, args, message):
    ik = method(kaerot, None)
    q, xdot, dt = args
    with pytest.raises(dampath.InputError, match=message):
        ik.step(kaerot.neutral() if q is None else q, xdot, dt)


def test_solvers_share_one_base_and_name_their_method(kaerot):
    for cls, name in ((VelocityIK, "qp"), (WorkingSetIK, "working-set")):
        ik = cls(kaerot)
        assert isinstance(ik, dampath.IKSolver) and ik.method == name
        assert ik.distances(kaerot.neutral()) is None  # no scene


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("method", ["qp", "working-set"])
def test_after_reset_a_solver_answers_as_a_new_one_bit_for_bit(method):
    """What a solver did before (other configurations: GJK's guesses, the coherence bounds,
    DAQP's warm start, W) does not change its ticks once it is reset: the ground of the
    service's identical runs."""
    from conftest import CONFIGS
    from dampath.scenario import Scenario, make_solver

    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    fresh, used = make_solver(scenario, method), make_solver(scenario, method)
    q0 = np.array(scenario.config.start.seed)
    rng = np.random.default_rng(1)
    lower, upper = scenario.robot.limits.lower, scenario.robot.limits.upper
    for _ in range(50):
        used.step(np.clip(q0 + rng.normal(0.0, 0.05, 8), lower, upper), np.zeros(6), 1e-3)
    used.reset()
    qa, qb = q0.copy(), q0.copy()
    for k in range(300):
        xdot_d, target = scenario.reference(k * scenario.dt)
        a, b = (
            fresh.step(qa, xdot_d, scenario.dt, target),
            used.step(qb, xdot_d, scenario.dt, target),
        )
        assert np.array_equal(a.qdot, b.qdot) and a.active_names == b.active_names, k
        qa, qb = qa + scenario.dt * a.qdot, qb + scenario.dt * b.qdot


@pytest.mark.parametrize("method", [VelocityIK, WorkingSetIK])
def test_a_ticks_records_are_slotted(kaerot, method):
    """The records a tick builds (rows, problem, distances, result) hold their fields and
    nothing else: a misspelt attribute is an error, not a silent new field."""
    result = method(kaerot).step(kaerot.neutral(), np.zeros(6), 1e-3)
    for record in (result, result.problem, result.problem.rows):
        assert not hasattr(record, "__dict__")
        with pytest.raises(AttributeError):
            record.qdto = 0.0  # noqa: B018 -- the misspelling is the point
