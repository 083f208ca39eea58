"""Static loads (dampath.loads): RNEA's gravity torques against the derivative of the
potential energy by finite differences, the anchor moment against a sum over the bodies,
a plate's centre of mass against a Monte Carlo mean, and the check in every run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
import yaml

import dampath
from conftest import CONFIGS
from dampath.checks import judge
from dampath.job import Job, run_job
from dampath.loads import GRAVITY, Loads
from dampath.report import summarize_job
from dampath.robots import KaerotOptions
from dampath.scene import PayloadConfig, polygon_area_centroid


@pytest.fixture(scope="module")
def held():
    """The KAEROT in the Westinghouse preset holding the 26 kg centre segment."""
    scene = dampath.load_scene(CONFIGS / "plants" / "westinghouse_51.yaml")
    payload = dampath.config.load(PayloadConfig, CONFIGS / "dam_centre_b.yaml").to_payload()
    robot = dampath.kaerot().placed(scene.base_pose)
    return robot, payload, scene


def potential(robot, payload, q: np.ndarray) -> float:
    """V(q) = -sum m_i g . c_i (J): the links' centres from Pinocchio's placements and
    their inertias, the payload's from the tool's pose, summed by hand."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    energy = 0.0
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        energy -= inertia.mass * GRAVITY @ data.oMi[j].act(inertia.lever)
    tool = data.oMf[robot.tool_frame_id].homogeneous @ payload.placement
    centre = tool[:3, :3] @ payload.centre_of_mass() + tool[:3, 3]
    return energy - payload.mass * GRAVITY @ centre


def test_gravity_torques_are_the_potentials_gradient(held):
    """tau = dV/dq at rest, by central differences (1e-6), at random configurations; and
    the anchor moment is the sum of each body's (c_i - a) x m_i g."""
    robot, payload, scene = held
    loads = Loads(robot, payload)
    assert loads.mass == pytest.approx(63.0 + payload.mass)
    rng, h = np.random.default_rng(3), 1e-6
    for _ in range(5):
        q = robot.random_configuration(rng)
        gradient = [
            (potential(robot, payload, q + h * e) - potential(robot, payload, q - h * e)) / (2 * h)
            for e in np.eye(robot.n)
        ]
        assert np.allclose(loads.torques(q), gradient, atol=1e-4)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        moment = np.zeros(3)
        for j in range(1, robot.model.njoints):
            inertia = robot.model.inertias[j]
            centre = data.oMi[j].act(inertia.lever)
            moment += np.cross(centre - scene.anchor, inertia.mass * GRAVITY)
        tool = data.oMf[robot.tool_frame_id].homogeneous @ payload.placement
        centre = tool[:3, :3] @ payload.centre_of_mass() + tool[:3, 3]
        moment += np.cross(centre - scene.anchor, payload.mass * GRAVITY)
        assert np.allclose(loads.anchor_moment(q, scene.anchor), moment, atol=1e-6)


def test_a_plates_centre_of_mass_is_its_outlines_centroid(held):
    """Against the mean of uniform points inside the side segment's D (Monte Carlo)."""
    outline = np.array(yaml.safe_load((CONFIGS / "dam_side.yaml").read_text())["outline"])
    area, centroid = polygon_area_centroid(outline)
    rng = np.random.default_rng(0)
    points = rng.uniform(outline.min(axis=0), outline.max(axis=0), (200_000, 2))
    edges = np.roll(outline, -1, axis=0) - outline
    rel = points[:, None, :] - outline[None]
    cross = edges[None, :, 0] * rel[:, :, 1] - edges[None, :, 1] * rel[:, :, 0]
    inside = np.all(cross >= 0, axis=1) | np.all(cross <= 0, axis=1)
    box = np.prod(outline.max(axis=0) - outline.min(axis=0))
    assert area == pytest.approx(box * inside.mean(), rel=0.01)
    assert np.allclose(centroid, points[inside].mean(axis=0), atol=2e-3)
    assert centroid[0] == pytest.approx(0.0, abs=1e-9)  # the D is symmetric


@pytest.mark.slow  # a short job at 200 Hz: about 5 s
def test_every_run_checks_its_loads_and_names_the_joint_over_its_limit(tmp_path):
    """The shipped KAEROT holds side_1 within its effort limits and the anchor within its
    moment; the same run judged for a robot whose joint 2 holds only 50 N m fails, naming
    joint 2, and for an anchor that bears 100 N m, naming the moment."""
    from test_job import short_job

    job = Job.from_yaml(short_job(tmp_path, 2.0))
    start, stages = run_job(job, ["qp"])
    stage = stages[0]
    (run,), (verdict,) = stage.runs, stage.verdicts
    assert verdict.ok and not verdict.loads
    assert 0.0 < max(verdict.torque_share.values()) < 1.0
    assert 0.0 < verdict.anchor_moment < stage.scenario.scene.anchor_moment
    summary = summarize_job(job, start, stages)  # the job's worst: over its stages
    peaks = [s.verdicts[0] for s in stages]
    assert summary["loads_over_limits"] == 0
    assert summary["max_anchor_moment_N_m"] == max(v.anchor_moment for v in peaks)
    assert summary["max_torque_share"]["platform"] == max(v.torque_share["platform"] for v in peaks)
    efforts = (150.0, 50.0, 550.0, 280.0, 210.0, 130.0, 80.0)
    weak = dampath.kaerot(KaerotOptions(joint_effort=efforts))
    failed = judge(run, weak, stage.scenario)
    assert not failed.ok and "joint2 at" in failed.first_problem()
    assert "load over its limit" in failed.first_problem()
    scene = dataclasses.replace(stage.scenario.scene, anchor_moment=100.0)
    failed = judge(run, job.robot, dataclasses.replace(stage.scenario, scene=scene))
    assert not failed.ok and "anchor moment" in failed.first_problem()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["robot"]["mount"].pop("anchor"), r"anchor_moment needs mount.anchor"),
        (lambda d: d["robot"]["mount"].update(anchor_moment=0.0), r"anchor_moment"),
        (lambda d: d["robot"]["mount"].update(anchor=[0.0, 0.0]), r"anchor"),
    ],
)
def test_a_bad_anchor_is_one_line_naming_the_field(tmp_path, edit, message):
    """A moment with no point to take it about, a moment of 0 N m, an anchor of two
    coordinates: each refused when the scene is read, one line naming the field."""
    data = yaml.safe_load((CONFIGS / "plants" / "westinghouse_51.yaml").read_text())
    edit(data)
    path = tmp_path / "plant.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(dampath.ConfigError, match=message) as error:
        dampath.load_scene(path)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("mass", [0.0, -1.0, 2000.0])
def test_a_payload_mass_outside_its_bounds_is_refused(mass):
    data = yaml.safe_load((CONFIGS / "dam_centre_b.yaml").read_text()) | {"mass": mass}
    with pytest.raises(dampath.ConfigError, match="mass"):
        dampath.config.validate(PayloadConfig, data, "dam_centre_b.yaml")
