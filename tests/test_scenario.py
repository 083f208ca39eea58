"""The nozzle-dam scenario: the tool path, START, the simulation with both methods, the result
files and the one-line errors of the command line."""

from __future__ import annotations

import csv
import json
import math
import shutil

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, scenario_copy
from dampath.cli import main
from dampath.path import ToolPath
from dampath.scenario import Scenario, make_solver
from dampath.start import optimal_start


def test_tool_path_passes_the_waypoints_at_rest_and_its_twist_is_the_derivative():
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    path = scenario.path
    for pose, t in zip(path.poses, path.times, strict=True):
        at, twist = path.at(float(t))
        assert np.allclose(at, pose, atol=1e-12) and np.allclose(twist, 0.0, atol=1e-12)
    h = 1e-6
    for t in np.linspace(0.05, path.duration - 0.05, 23):
        (a, _), (b, _) = path.at(t - h), path.at(t + h)
        _, twist = path.at(t)
        v = (b[:3, 3] - a[:3, 3]) / (2 * h)
        w = (b[:3, :3] - a[:3, :3]) / (2 * h) @ path.at(t)[0][:3, :3].T
        assert np.allclose(twist[:3], v, atol=1e-6)
        assert np.allclose(twist[3:], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-6)


def test_the_numbers_of_the_setting_hold():
    """docs/scenario.md, The setting: at the first waypoint the segment lies 0.4375 m inside
    the manway's 0.40 m bore, its tip 37.5 mm beyond the bore's end; seated, the tool point
    is 0.30 m off the nozzle's axis, 0.08 m in front of its mouth."""
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    scene, payload = scenario.scene, scenario.scene.payload
    manway = scene.frame("manway")
    first = scenario.path.poses[0]
    corners = payload.solid(first @ payload.placement).vertices
    depth = (corners - manway[:3, 3]) @ manway[:3, 2]
    length = scene.builder.manway.length
    assert depth.max() == pytest.approx(0.4375, abs=1e-6) and length == 0.40
    assert depth.max() - length == pytest.approx(0.0375, abs=1e-6)
    nozzle = scene.frame("nozzle")
    tool = nozzle[:3, :3].T @ (scenario.path.poses[-1][:3, 3] - nozzle[:3, 3])
    assert math.hypot(tool[0], tool[1]) == pytest.approx(0.30, abs=0.005)
    assert tool[2] == pytest.approx(-0.08, abs=1e-6)


def test_straight_segment_between_two_poses():
    a, b = np.eye(4), np.eye(4)
    b[:3, 3] = [1.0, 0.0, 0.0]
    path = ToolPath([a, b], [0.0, 2.0])
    pose, twist = path.at(1.0)
    assert pose[0, 3] == pytest.approx(0.5) and twist[0] == pytest.approx(30 / 16 / 2)


@pytest.fixture(scope="module")
def start_report():
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    qp, ws = make_solver(scenario, "qp", None), make_solver(scenario, "working-set", None)
    return scenario, qp, optimal_start(scenario, qp, ws)


def test_optimal_start_satisfies_first_and_second_order_conditions(start_report):
    scenario, qp, start = start_report
    assert start.settled and start.conditions_hold()
    assert start.position_error < 1e-6 and start.orientation_error < 1e-6
    assert start.projected_gradient < 1e-5 and start.second_order > 0.0
    assert all(m > 0 for m in start.multipliers) and start.working_set
    assert start.clearance > 0.0
    # the seed itself was not optimal: START moved it and lowered H
    seed = np.array(scenario.config.start.seed)
    assert qp.objective(start.q) < qp.objective(seed)


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):  # about 30 s: only the tests marked slow use it
    """The shipped scenario, both methods, at 1 kHz, once for the tests below."""
    out = tmp_path_factory.mktemp("results")
    config = str(CONFIGS / "nozzle_dam.yaml")
    code = main(["simulate", config, "--method", "both", "--out", str(out), "--quiet"])
    return code, out, json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_default_scenario_follows_the_path_safely_with_both_methods(full_run):
    code, _, summary = full_run
    assert code == 0 and summary["ok"]
    assert summary["collisions"] == 0 and summary["joint_limit_violations"] == 0
    assert summary["max_position_error_m"] < 1e-3  # the brief's bound
    assert summary["max_orientation_error_rad"] < math.radians(0.1)
    assert summary["max_position_error_m"] < 0.25e-3  # tightened: 0.137 mm seen
    assert summary["max_orientation_error_rad"] < math.radians(0.03)  # 0.015 deg seen
    assert summary["min_clearance_m"] >= 0.02 - 1e-6  # d_s
    for method in ("qp", "working-set"):
        sets = summary["methods"][method]["working_set_transitions_by_name"]
        names = {name for s in sets for name in s}
        assert {"joint4/max", "carriage/tube_sheet"} <= names, names  # a joint, an obstacle
    agreement = summary["agreement"]
    assert agreement["fraction_same_sets"] == 1.0
    assert agreement["compared_ticks"] == agreement["ticks"] == summary["ticks"]
    assert agreement["max_velocity_difference"] < 1e-8 and agreement["max_divergence"] < 1e-8


@pytest.mark.slow
def test_result_files_hold_what_the_summary_says(full_run):
    _, out, summary = full_run
    with open(out / "trajectory.csv") as handle:
        rows = list(csv.DictReader(handle))
    for method in ("qp", "working-set"):
        mine = [r for r in rows if r["method"] == method]
        assert len(mine) == summary["ticks"]
        clearance = min(float(r["min_clearance_m"]) for r in mine)
        assert clearance == summary["methods"][method]["min_clearance_m"]
        error = max(float(r["position_error_m"]) for r in mine)
        assert error == summary["methods"][method]["max_position_error_m"]
        sets = []
        for r in mine:
            ids = [int(i) for i in r["active_ids"].split()]
            if not sets or sets[-1] != ids:
                sets.append(ids)
        assert sets == summary["methods"][method]["working_set_transitions"]
    arrays = np.load(out / "trajectory.npz")
    assert arrays["qp_q"].shape == (summary["ticks"] + 1, 8)
    assert float(arrays["qp_clearance"].min()) == summary["methods"]["qp"]["min_clearance_m"]
    assert np.allclose(arrays["qp_q"][0], summary["start"]["q"])
    for name in ("joints.png", "working_set.png", "clearance.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_short_scenario_runs_with_each_method(tmp_path):
    """The same path at 50 Hz (400 ticks): coarse tracking, but safe."""
    config = scenario_copy(tmp_path, rate_hz=50)
    for method in ("qp", "working-set"):
        out = tmp_path / method
        main(["simulate", config, "--method", method, "--out", str(out), "--quiet"])
        summary = json.loads((out / "summary.json").read_text())
        assert summary["ticks"] == 400
        assert summary["collisions"] == 0 and summary["joint_limit_violations"] == 0


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"rate_hz": -5}, r"field 'rate_hz': Input should be greater than or equal to 1"),
        ({"rat_hz": 5}, r"unknown field 'rat_hz'"),
        (
            {"path": [{"time": 0.0, "xyz": [0.5, 0.0, -0.5]}, {"time": 1.0, "xyz": [3.0, 0, -1]}]},
            r"path\[1\] at \[ 3\. 0\. -1\.\] m \(world\) leaves the workspace",
        ),
        (
            {"path": [{"time": 0.0, "xyz": [0.5, 0.0, -0.5]}, {"time": 0.0, "xyz": [0.5, 0, -1]}]},
            r"path\[1\].time 0.0 s must be later than path\[0\].time 0.0 s",
        ),
    ],
)
def test_bad_scenarios_give_one_line_and_no_files(tmp_path, capsys, changes, message):
    config = scenario_copy(tmp_path, **changes)
    out = tmp_path / "out"
    code, stdout, err = run_cli(capsys, "simulate", config, "--out", str(out), "--quiet")
    assert code == 2 and err.count("\n") == 1, err
    assert __import__("re").search(message, err), err
    assert not out.exists()


def test_start_pose_in_collision_is_one_line(tmp_path, capsys):
    """The first waypoint puts the dam segment into the divider plate."""
    data = yaml.safe_load((CONFIGS / "nozzle_dam.yaml").read_text())
    path = data["path"]
    path[0] = {"time": 0.0, "frame": "world", "xyz": [0.04, -0.4, -0.6], "rpy": [0.0, 0.0, 1.5708]}
    config = scenario_copy(tmp_path, path=path)
    code, _, err = run_cli(capsys, "simulate", config, "--out", str(tmp_path / "out"), "--quiet")
    assert code == 2 and err.count("\n") == 1
    assert "path[0]" in err and "in collision with the divider_plate" in err, err
    assert not (tmp_path / "out").exists()


def test_unreachable_start_pose_is_one_line(tmp_path, capsys):
    """A free start pose that START cannot reach from the seed (the seed points the arm the
    other way round)."""
    data = yaml.safe_load((CONFIGS / "nozzle_dam.yaml").read_text())
    data["start"]["seed"] = [0.5, 2.3, -2.7, 1.9, 1.5, -3.0, -3.0, 3.0]
    data["start"]["settle_time"] = 1.0
    config = scenario_copy(tmp_path, start=data["start"])
    code, _, err = run_cli(capsys, "simulate", config, "--out", str(tmp_path / "out"), "--quiet")
    assert code == 2 and err.count("\n") == 1 and "start pose" in err, err
    assert not (tmp_path / "out").exists()


def test_scenario_is_exported():
    assert Scenario is Scenario


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_path_not_followed_exits_one_and_says_where(tmp_path, capsys):
    """Tolerances no controller meets: the run completes, says which tick failed, exits 1."""
    config = scenario_copy(tmp_path, rate_hz=50, tolerances={"position": 1e-9, "orientation": 1e-9})
    out = tmp_path / "out"
    code, stdout, _ = run_cli(capsys, "simulate", config, "--out", str(out), "--quiet")
    assert code == 1
    assert "dampath: task not followed: qp: tracking error at tick" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] is False and summary["methods"]["qp"]["first_problem"].startswith(
        "tracking error"
    )


def test_a_urdf_robot_scenario_runs(tmp_path):
    """The scenario file names its robot: the Panda of example-robot-data at the table of
    the boxes builder, its hand moved 10 cm along the table, at 100 Hz."""
    from conftest import panda_urdf

    urdf, packages = panda_urdf()
    for name in ("table_shelf.yaml", "ik.yaml"):
        shutil.copy(CONFIGS / name, tmp_path / name)
    scenario = {
        "robot": {
            "urdf": urdf,
            "tool_frame": "panda_hand_tcp",
            "package_dirs": [packages],
            "locked_joints": ["panda_finger_joint1", "panda_finger_joint2"],
        },
        "scene": "table_shelf.yaml",
        "ik": "ik.yaml",
        "rate_hz": 100,
        "start": {"seed": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]},
        "path": [
            {
                "time": 0.0,
                "frame": "world",
                "xyz": [0.307, 0.0, 0.487],
                "rpy": [3.14159265, 0.0, 0.0],
            },
            {
                "time": 1.0,
                "frame": "world",
                "xyz": [0.407, 0.0, 0.487],
                "rpy": [3.14159265, 0.0, 0.0],
            },
        ],
    }
    path = tmp_path / "panda.yaml"
    path.write_text(yaml.safe_dump(scenario))
    loaded = Scenario.from_yaml(path)
    assert loaded.robot.name == "panda" and loaded.robot.n == 7
    out = tmp_path / "out"
    assert (
        main(
            [
                "simulate",
                str(path),
                "--method",
                "both",
                "--out",
                str(out),
                "--quiet",
                "--no-figures",
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] and summary["collisions"] == 0 and summary["ticks"] == 100
    assert summary["agreement"]["fraction_same_sets"] == 1.0
    assert not (out / "joints.png").exists()  # --no-figures
