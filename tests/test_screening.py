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
