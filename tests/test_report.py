"""The report of a run: the post-tick checks find each kind of failure at its tick, the
transitions, and the files say what the run holds."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from conftest import CONFIGS
from dampath.checks import judge
from dampath.report import summarize, transitions, write
from dampath.scenario import Scenario
from dampath.simulate import Run
from dampath.start import StartReport


@pytest.fixture(scope="module")
def scenario():
    return Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")


def make_run(robot, **changes) -> Run:
    """Three clean ticks of a run, with ``changes``."""
    q = np.tile(robot.neutral(), (4, 1))
    fields = dict(
        method="qp",
        times=np.array([0.001, 0.002, 0.003]),
        q=q,
        qdot=np.zeros((3, robot.n)),
        position_error=np.zeros(3),
        orientation_error=np.zeros(3),
        clearance=np.full(3, 0.05),
        clearance_by_part={"bowl": np.full(3, 0.05), "robot": np.full(3, 0.3)},
        active=[(), (8,), (8,)],
        active_names=[(), ("joint4/max",), ("joint4/max",)],
        multipliers=[(), (0.5,), (0.25,)],
        status=["solved"] * 3,
        tick_time=np.full(3, 1e-4),
    )
    return Run(**{**fields, **changes})


def start_report(robot) -> StartReport:
    return StartReport(
        robot.neutral(),
        (8,),
        ("joint4/max",),
        0.0,
        0.0,
        0.0,
        0.0,
        (0.5,),
        True,
        0.1,
        0.05,
        True,
        10,
    )


def test_a_clean_run_passes(scenario):
    verdict = judge(make_run(scenario.robot), scenario.robot, scenario)
    assert verdict.ok and verdict.first_problem() == "no problem"


def test_each_failure_is_found_at_its_tick(scenario):
    robot = scenario.robot
    q = np.tile(robot.neutral(), (4, 1))
    q[2, 0] = robot.limits.upper[0] + 1e-6  # after tick 1: the platform past its limit
    run = make_run(
        robot,
        q=q,
        clearance=np.array([0.05, 0.05, -0.001]),
        position_error=np.array([0.0, 2e-3, 0.0]),
        status=["solved", "solved", "task relaxed"],
    )
    verdict = judge(run, robot, scenario)
    assert [t for t, _, _ in verdict.limits] == [1] and "platform" in verdict.limits[0][2]
    assert [t for t, _, _ in verdict.collisions] == [2]
    assert [t for t, _, _ in verdict.tracking] == [1]
    assert [t for t, _, _ in verdict.unsolved] == [2]
    assert verdict.first_problem().startswith("collision at tick 2")


def test_transitions_keep_each_new_set_once():
    assert transitions([(), (8,), (8,), (8, 14), (8,), ()]) == [[], [8], [8, 14], [8], []]


def test_files_hold_what_the_summary_says(tmp_path, scenario):
    robot = scenario.robot
    runs = [make_run(robot), make_run(robot, method="working-set")]
    verdicts = [judge(run, robot, scenario) for run in runs]
    summary = summarize(runs, verdicts, start_report(robot), scenario)
    write(tmp_path, runs, summary, robot)
    loaded = json.loads((tmp_path / "summary.json").read_text())
    assert loaded == json.loads(json.dumps(summary))
    assert loaded["ok"] and loaded["methods"]["qp"]["working_set_transitions"] == [[], [8]]
    assert loaded["methods"]["qp"]["working_set_transitions_by_name"] == [[], ["joint4/max"]]
    assert loaded["start"]["working_set_names"] == ["joint4/max"]
    with open(tmp_path / "trajectory.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 6 and rows[1]["active_names"] == "joint4/max"
    assert rows[2]["multipliers"] == "0.25"
    arrays = np.load(tmp_path / "trajectory.npz")
    assert arrays["working_set_q"].shape == (4, robot.n)
    assert np.array_equal(arrays["qp_clearance_bowl"], np.full(3, 0.05))


def test_the_limit_check_follows_the_backend(scenario):
    """One tick of a backend's row tolerance: osqp may end 1e-8 rad past a limit at 1 kHz,
    daqp may not."""
    robot = scenario.robot
    q = np.tile(robot.neutral(), (4, 1))
    q[2, 1] = robot.limits.upper[1] + 5e-9
    assert judge(make_run(robot, q=q, backend="osqp"), robot, scenario).ok
    assert not judge(make_run(robot, q=q, backend="daqp"), robot, scenario).ok


def test_a_tick_inside_the_joints_margin_is_counted_not_failed(scenario):
    """With a margin of 2 deg and 5 mm in the IK file: joint 1 1 deg from its limit after
    tick 0 and the platform 6 mm from its own after tick 2 are inside and outside it: one
    tick counted, none failed; without the margin none is counted."""
    import dataclasses

    robot = scenario.robot
    limits = scenario.ik_config.joint_limits.model_copy(
        update={"margin_rad": math.radians(2.0), "margin_m": 0.005}
    )
    ik = scenario.ik_config.model_copy(update={"joint_limits": limits})
    kept = dataclasses.replace(scenario, ik_config=ik)
    q = np.tile(robot.neutral(), (4, 1))
    q[1, 1] = robot.limits.upper[1] - math.radians(1.0)
    q[3, 0] = robot.limits.lower[0] + 0.006
    verdict = judge(make_run(robot, q=q), robot, kept)
    assert verdict.ok and [t for t, _, _ in verdict.inside_margin] == [0]
    assert "joint1 inside the margin" in verdict.inside_margin[0][2]
    assert not judge(make_run(robot, q=q), robot, scenario).inside_margin
