"""Kinematic screening (dampath.screening): configurations on a pose from many seeds, each
checked by forward kinematics and by an exact engine's clearance."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import TAUGHT, exact_engine
from dampath.job import Job
from dampath.scene import pose_from_xyz_rpy
from dampath.screening import reach_pose


@pytest.fixture(scope="module")
def take():
    """install_dam.yaml's first pose: side_1 held lengthwise in the manway, tip 0.40 m in."""
    job = Job.from_yaml(TAUGHT / "install_dam.yaml")
    stage = job.config.stages[0]
    scene = job.scene(stage)
    first = stage.path[0]
    return job, scene, scene.frame(first.frame) @ pose_from_xyz_rpy(first.xyz, first.rpy)


@pytest.mark.slow  # 40 seeds converged by the tick: about 3 s
def test_seeds_converge_to_distinct_configurations_on_the_pose_ranked_by_clearance(take):
    job, scene, pose = take
    rng = np.random.default_rng(0)
    seeds = [job.robot.random_configuration(rng) for _ in range(40)]
    found = reach_pose(job.robot, scene, job.ik, pose, [job.config.start.seed, *seeds])
    assert len(found) >= 3
    exact = exact_engine(job.placed, scene)
    for k, reached in enumerate(found):
        error = job.placed.fk(reached.q)[:3, 3] - pose[:3, 3]
        turn = job.placed.fk(reached.q)[:3, :3].T @ pose[:3, :3]
        assert (
            np.linalg.norm(error) <= 1e-4 and np.arccos(min(1.0, (np.trace(turn) - 1) / 2)) < 1e-3
        )
        assert np.all(reached.q >= job.robot.limits.lower - 1e-9)
        assert np.all(reached.q <= job.robot.limits.upper + 1e-9)
        report = exact.compute(reached.q)
        assert reached.clearance == pytest.approx(float(report.distance.min()), abs=1e-6)
        assert reached.nearest == report.names[int(np.argmin(report.distance))]
        for other in found[:k]:
            assert np.abs(other.q - reached.q).max() >= 0.05
            assert other.clearance >= reached.clearance
    assert found[0].clearance >= 0.02  # one keeps the carry's d_s: the taught START's


def test_a_pose_out_of_reach_gives_no_configuration(take):
    job, scene, pose = take
    far = pose.copy()
    far[:3, 3] += [3.0, 0.0, 0.0]
    assert reach_pose(job.robot, scene, job.ik, far, [job.config.start.seed], steps=60) == []


def test_a_seed_held_off_its_pose_stops_when_it_no_longer_gains(take):
    """A seed held still 0.2 m off its pose (a stub solver: its tick moves nothing, as
    at a limit or a damper): converge stops after STALL steps, not its 400, and gives
    None, or the seed within an ``accept`` of 0.3 m; one gaining 0.001 mm a step (below
    the tolerance in STALL steps) stops too; the real tick still converges on a reachable
    pose (the taught START's)."""
    from types import SimpleNamespace

    from dampath.methods import METHODS
    from dampath.result import StepStatus
    from dampath.screening import STALL, converge

    class Held:
        def __init__(self, gain):
            self.steps, self.gain = 0, gain

        def fk(self, q):
            pose = np.eye(4)
            pose[0, 3] = 0.2 - self.gain * self.steps
            return pose

        def step(self, q, twist, dt, target):
            self.steps += 1
            return SimpleNamespace(status=StepStatus.SOLVED, qdot=np.zeros_like(q))

    q0 = np.zeros(8)
    for gain in (0.0, 1e-6):
        held = Held(gain)
        assert converge(held, np.eye(4), q0, 0.05, 400, 0.05, 0.2, (1e-4, 1e-3)) is None
        assert held.steps == STALL
    held = Held(0.0)
    got = converge(held, np.eye(4), q0, 0.05, 400, 0.05, 0.2, (1e-4, 1e-3), (0.3, 0.1))
    assert got is not None and np.array_equal(got, q0) and held.steps == STALL
    job, scene, pose = take
    free = METHODS["qp"](job.robot, scene.__class__(parts=(), base_pose=scene.base_pose), job.ik)
    q = converge(free, pose, np.array(job.config.start.seed), 0.05, 400, 0.05, 0.2, (1e-4, 1e-3))
    assert q is not None
    assert np.linalg.norm(job.placed.fk(q)[:3, 3] - pose[:3, 3]) <= 1e-4
