"""The joint-space planner on its own: a free path through a gap, and what it says when
there is none."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import TAUGHT, exact_engine
from dampath.errors import ScenarioError
from dampath.job import Job
from dampath.methods import METHODS
from dampath.planner import Planner
from fcl_reference import least_along


def wall_clearance(gap: bool):
    """A 2-d point in [0, 1]^2 and a wall at x = 0.5 (width 0.1), open for y in (0.8, 1)
    when ``gap``: the clearance is the distance to the wall (independent of the planner)."""

    def clearance(q: np.ndarray) -> float:
        x, y = q
        dx = max(abs(x - 0.5) - 0.05, 0.0)
        if gap and y > 0.8:
            dy = y - 0.8
            return float(math.hypot(dx, dy)) if dx > 0 else float(dy)
        return float(dx)

    return clearance


def test_the_planner_finds_a_free_path_through_the_gap():
    clearance = wall_clearance(gap=True)
    planner = Planner(clearance, np.zeros(2), np.ones(2), 0.02, 0.01, step=0.01)
    start, goal = np.array([0.1, 0.1]), np.array([0.9, 0.1])
    path = planner.plan(start, goal, seed=3)
    assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
    for a, b in zip(path[:-1], path[1:], strict=True):  # every edge, densely, stays clear
        for s in np.linspace(0.0, 1.0, 200):
            assert clearance(a + s * (b - a)) > 0.02
    assert max(q[1] for q in path) > 0.8  # it went through the gap
    again = planner.plan(start, goal, seed=3)
    assert all(np.array_equal(a, b) for a, b in zip(path, again, strict=True))


def test_the_planner_says_when_there_is_no_path_or_the_start_is_not_free():
    planner = Planner(
        wall_clearance(gap=False),
        np.zeros(2),
        np.ones(2),
        0.02,
        0.01,
        step=0.01,
        checks=3000,
    )
    with pytest.raises(ScenarioError, match="no transfer found .* in 30.. configurations checked"):
        planner.plan(np.array([0.1, 0.1]), np.array([0.9, 0.1]))
    with pytest.raises(ScenarioError, match=r"transfer start .* \(clearance 0.0000 m\)"):
        planner.plan(np.array([0.5, 0.1]), np.array([0.9, 0.1]))


#: install_dam.yaml's side_1 return, from side_1's pre-seat configuration (empty, side_1
#: seated) to the configuration that takes side_2: the straight line is 0.18 m deep in the
#: plant (docs/plants.md, "Transfers").
PRE_SEAT = [0.0, -0.863, 0.385, 1.327, 0.824, -1.186, -2.808, 2.561]
TAKE_SIDE_2 = [0.005224, 0.479396, 1.570959, -1.139186, -1.570795, -1.508228, -1.705674, 3.141592]


@pytest.mark.slow  # OMPL in the plant twice, then the checks along every edge: about 40 s
def test_an_ompl_transfer_keeps_d_s_along_every_edge_by_python_fcl():
    """OMPL's side_1 return, checked every 10 mrad (per joint) along every edge by an exact
    engine (every pair measured, no coherence), and every fourth of those by python-fcl's
    distances (the second engine): no overlap, never nearer than d_s (0.02 m), the
    planner's own checks being 1 cm apart with 1 cm to spare; the same seed, the same
    path."""
    job = Job.from_yaml(TAUGHT / "install_dam.yaml")
    stage = next(s for s in job.config.stages if s.name == "side_1 return")
    scene = job.scene(stage)
    probe = METHODS["qp"](job.robot, scene, job.ik)

    def planner() -> Planner:
        return Planner(
            lambda q: float(probe.distances(q).distance.min()),
            job.robot.limits.lower,
            job.robot.limits.upper,
            0.03,
            0.02,
        )

    start, goal = np.array(PRE_SEAT), np.array(TAKE_SIDE_2)
    path = planner().plan(start, goal, seed=5)
    assert len(path) >= 3 and np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
    assert least_along(exact_engine(job.placed, scene), path) > 0.02
    again = planner().plan(start, goal, seed=5)
    assert all(np.array_equal(x, y) for x, y in zip(path, again, strict=True))


def test_a_transfer_s_probe_answers_free_as_an_exact_engine_does():
    """The probe's detection distance is what the transfer keeps + 10 mm (0.04 m here,
    the IK file's 0.10 otherwise); along a random walk of configurations (the probe kept,
    as OMPL's checks run it), whether each is clear by a floor below that (the planner's:
    what it keeps, or less where an end of the transfer is nearer) is what an exact
    engine says, and no distance is reported farther than it is."""
    from dampath.job import PROBE_REACH, _probing

    job = Job.from_yaml(TAUGHT / "install_dam.yaml")
    stage = next(s for s in job.config.stages if s.transfer is not None)
    scene = job.scene(stage)
    keep = job.ik.distances.safety_distance + job.config.transfer.margin
    ik = _probing(job.ik, keep)
    assert ik.distances.detection_distance == pytest.approx(keep + PROBE_REACH)
    assert _probing(job.ik, 1.0) is job.ik  # never farther than the IK file's
    probe = METHODS["qp"](job.robot, scene, ik)
    exact = exact_engine(job.placed, scene)
    rng = np.random.default_rng(3)
    lower, upper = job.robot.limits.lower, job.robot.limits.upper
    q = job.plant.home(job.robot.n)
    floors = (0.02, 0.0236 - 1e-9, 0.03, keep + PROBE_REACH - 1e-4)  # link3/link5: 23.6 mm
    answers = {floor: [] for floor in floors}
    for _ in range(300):
        q = np.clip(q + rng.normal(0.0, 0.05, q.shape), lower, upper)
        true = float(exact.compute(q).distance.min())
        got = float(probe.distances(q).distance.min())
        assert got <= true + 1e-9  # never farther than it is
        for floor in floors:
            assert (got > floor) == (true > floor), (floor, got, true)
            answers[floor].append(true > floor)
    assert 0 < sum(answers[0.02]) < 300  # both answers seen
