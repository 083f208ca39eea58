"""The whole nozzle-dam job (the taught tests/data/taught/install_dam.yaml and
remove_dam.yaml): stages with their own payload, seated segments and safety distance,
planned transfers, the per-segment summary; the posture term and the joint-space
reference on their own (the planner: tests/test_planner.py)."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, TAUGHT
from dampath.cli import main
from dampath.errors import ConfigError, InputError, ScenarioError
from dampath.job import Job, JobConfig, JointPath, run_job
from dampath.objective import Posture
from dampath.path import MotionLimits, ToolPath
from dampath.report import summarize_job
from dampath.results import result_folder
from dampath.robots import load_robot
from dampath.scene import pose_from_xyz_rpy

#: The tests run the jobs at 200 Hz (the files' 1 kHz is the demo's): 5x fewer ticks.
RATE = 200.0


def load_at(name: str, rate: float = RATE) -> Job:
    path = TAUGHT / name
    config = JobConfig.model_validate(yaml.safe_load(path.read_text()))
    return Job(config.model_copy(update={"rate_hz": rate}), path)


@pytest.fixture(scope="module", params=["install_dam.yaml", "remove_dam.yaml"])
def job_run(request):
    job = load_at(request.param)
    start, stages = run_job(job, ["qp", "working-set"])
    return job, start, stages, summarize_job(job, start, stages)


@pytest.mark.slow  # the whole install and removal, both methods: minutes
def test_the_whole_job_runs_with_both_methods_without_collision_or_limit(job_run):
    """Every stage, both methods: no collision (scene, mount, seated segments, self), no
    joint past its limit, every tick solved, the tool within 1 mm and 0.1 deg."""
    job, _, stages, summary = job_run
    assert summary["ok"], summary
    for stage in stages:
        for run in stage.runs:
            assert run.clearance.min() >= 0.0
            assert run.position_error.max() <= 1e-3
            assert run.orientation_error.max() <= math.radians(0.1)
            assert set(run.status) == {"solved"}
            inside = (run.q >= job.robot.limits.lower - 1e-9) & (
                run.q <= job.robot.limits.upper + 1e-9
            )
            assert inside.all(), stage.config.name
    assert {r.method for s in stages for r in s.runs} == {"qp", "working-set"}


@pytest.mark.slow  # the whole install and removal, both methods: minutes
def test_the_methods_agree_on_the_active_set_as_in_the_demo(job_run):
    """The QP's active set equals the working set on every compared tick, as in make demo,
    and the two integrations stay together."""
    _, _, stages, summary = job_run
    assert summary["fraction_same_sets"] == 1.0
    assert summary["max_velocity_difference"] < 1e-9
    for stage in stages:
        agreement = next(r.agreement for r in stage.runs if r.method == "qp")
        assert agreement.compared == len(agreement.same_set) > 0


@pytest.mark.slow  # the whole install and removal, both methods: minutes
def test_payload_and_seated_segments_change_stage_by_stage(job_run):
    """The payload is what the stage holds; the seated segments are parts of the scene, none
    with riders: every robot body is checked against each (a clearance), the gripper's box
    too. A segment just let go of (the release's first tick) or about to be taken (the
    take's last) is the grip pad less the gripper's tip off the box: 20 - 15 = 5 mm (within
    the tracking's 1 mm)."""
    job, _, stages, _ = job_run
    gripped = []
    for stage in stages:
        scene, config = stage.scenario.scene, stage.config
        held = None if scene.payload is None else scene.payload.name
        assert held == (None if config.holds is None else job.payloads[config.holds].name)
        seated = {p.name: p for p in scene.parts if p.name.startswith("seated_")}
        assert set(seated) == {f"seated_{n}" for n in config.seated}
        for name, part in seated.items():
            assert part.riders == frozenset()
            for run in stage.runs:
                assert run.clearance_by_part[name].min() >= 0.0
        for ending, tick in (("release and withdraw", 0), ("approach and take", -1)):
            if config.name.endswith(ending):
                gripped.append(config.segment)
                for run in stage.runs:
                    at_grip = run.clearance_by_part[f"seated_{config.segment}"][tick]
                    assert at_grip == pytest.approx(0.005, abs=1e-3), (config.name, at_grip)
    assert sorted(gripped) == sorted(job.config.segments)


@pytest.mark.slow  # the whole install and removal, both methods: minutes
def test_the_summary_gives_each_segment_and_the_whole(job_run):
    job, _, stages, summary = job_run
    names = list(job.config.segments)
    assert set(summary["segments"]) == set(names)
    for name, figures in summary["segments"].items():
        rows = [r for r in summary["stages"] if r["segment"] == name]
        qp_ticks = sum(r["methods"]["qp"]["ticks"] for r in rows)
        assert figures["methods"]["qp"]["ticks"] == qp_ticks
        worst = max(r["methods"]["qp"]["max_position_error_m"] for r in rows)
        assert figures["methods"]["qp"]["max_position_error_m"] == worst
    total = sum(len(r.times) for s in stages for r in s.runs if r.method == "qp")
    assert summary["methods"]["qp"]["ticks"] == total
    assert summary["duration_s"] == pytest.approx(total / RATE)


def test_install_order_and_seats_as_documented():
    """Install: the two sides, then the centre; every segment is taken at the manway, held
    through its carry and insertion and seated from its release on; the seated dam's
    segments lie in the nozzle, 2 mm over the seat's face."""
    job = load_at("install_dam.yaml")
    stages = job.config.stages
    order = list(dict.fromkeys(s.segment for s in stages))
    assert order == ["side_1", "side_2", "centre"]
    for stage in stages:
        seated = set(order[: order.index(stage.segment)])
        if stage.holds is None:
            seated.add(stage.segment)
        assert set(stage.seated) == seated, stage.name
        assert (stage.transfer is not None) == stage.name.endswith("return")
    nozzle = job.plant.frame("nozzle")
    seat = job.plant.builder.nozzle.ring.depth
    for name, segment in job.config.segments.items():
        pose = job.plant.frame(segment.frame) @ pose_from_xyz_rpy(segment.xyz, segment.rpy)
        corners = job.payloads[name].solid(pose).vertices
        depth = (corners - nozzle[:3, 3]) @ nozzle[:3, 2]
        assert depth.max() == pytest.approx(seat - 0.002, abs=1e-6), name


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_stage_that_does_not_start_where_the_tool_is_is_refused():
    job = load_at("install_dam.yaml")
    stages = list(job.config.stages)
    first = stages[1].path[0]
    moved = first.model_copy(update={"xyz": (first.xyz[0] + 0.005, *first.xyz[1:])})
    stages[1] = stages[1].model_copy(update={"path": (moved, *stages[1].path[1:])})
    config = job.config.model_copy(update={"stages": tuple(stages[:2])})
    with pytest.raises(ScenarioError, match=r"stages\[1\] \(side_1 insert\) starts 5.0 mm"):
        run_job(Job(config, job.source), ["qp"])


@pytest.mark.parametrize(
    "change, message",
    [
        ({"holds": "nothing"}, "unknown segment 'nothing'"),
        ({"transfer": [0.0] * 8}, "give a path or a transfer, not both"),
        ({"touches": "side_2"}, "touches"),  # gone: the gripper is checked on every part
        ({"seated": ["side_1"]}, "'side_1' is held and seated"),
        (
            {"path": [{"time": 0.0, "xyz": [0, 0, 0]}, {"time": 0.0, "xyz": [0, 0, 0]}]},
            r"path\[1\].time 0.0 s must be later than path\[0\].time 0.0 s",
        ),
    ],
)
def test_a_bad_stage_is_one_config_error(tmp_path, change, message):
    data = yaml.safe_load((TAUGHT / "install_dam.yaml").read_text())
    data["stages"][0].update(change)
    path = tmp_path / "job.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message):
        Job.from_yaml(path)


def test_the_command_line_refuses_a_bad_job_in_one_line(tmp_path, capsys):
    path = tmp_path / "job.yaml"
    path.write_text("robot: kaerot\nscene: none.yaml\nik: ik.yaml\n")
    assert main(["job", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("dampath: error:") and "\n" not in err and "start" in err


# --- the posture term and the joint-space reference on their own -------------


def test_posture_gradient_is_the_finite_difference_of_its_value():
    class State:
        def __init__(self, q):
            self.q = q

    rng = np.random.default_rng(0)
    posture = Posture(7.0, rng.normal(size=8))
    q = rng.normal(size=8)
    value, grad = posture.evaluate(State(q))
    h = 1e-6
    for i in range(8):
        e = np.zeros(8)
        e[i] = h
        fd = (posture.evaluate(State(q + e))[0] - posture.evaluate(State(q - e))[0]) / (2 * h)
        assert fd == pytest.approx(grad[i], abs=1e-6)
    assert value == pytest.approx(3.5 * np.sum((q - posture.reference) ** 2))
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(InputError, match="Posture weight"):
            Posture(bad, q)


def rest_to_rest_time(distance: float, v: float, a: float, j: float) -> float:
    """The shortest rest-to-rest time (s) of a 1-dof move of ``distance`` under velocity,
    acceleration and jerk limits ``v``, ``a``, ``j``, in closed form where the velocity
    limit is reached: D/v + v/a + a/j when the acceleration limit is too (v >= a^2/j),
    D/v + 2 sqrt(v/j) when it is not (an oracle for Ruckig's profiles)."""
    if v >= a * a / j:
        assert distance >= v * (v / a + a / j)  # the cruise is reached
        return distance / v + v / a + a / j
    assert distance >= 2 * v * math.sqrt(v / j)
    return distance / v + 2 * math.sqrt(v / j)


def test_joint_path_edges_are_straight_time_optimal_and_within_their_limits():
    """Each edge takes the closed-form shortest time of the joint whose limits bind, rounded
    up to whole ticks; every joint keeps its velocity and acceleration limits (finite
    differences) and the configuration stays on the straight edge."""
    robot = load_robot("kaerot").placed(np.eye(4))
    middle = (robot.limits.lower + robot.limits.upper) / 2
    vias = [middle.copy(), middle.copy(), middle.copy()]
    vias[1][2] += 2.0  # joint 2 by 2 rad
    vias[2][0] += 0.3  # then the platform by 0.3 m
    vias[2][2] += 2.0
    limits = MotionLimits(0.5 * robot.velocity_limits, np.full(8, 1.0), np.full(8, 5.0))
    dt = 0.004
    path = JointPath(robot, vias, limits, Posture(1.0, vias[0]), dt)
    spans = np.diff(path.times)
    # joint 2 (0.75 rad/s, 1 rad/s^2, 5 rad/s^3) binds the first edge, the platform (0.25
    # m/s) the second
    for span, (d, v) in zip(spans, [(2.0, 0.75), (0.3, 0.25)], strict=True):
        least = rest_to_rest_time(d, v, 1.0, 5.0)
        assert least - 1e-9 <= span < least + dt
        assert span / dt == pytest.approx(round(span / dt), abs=1e-9)
    times = np.arange(0.0, path.duration, 1e-3)
    qs = np.array([path.configuration(t)[0] for t in times])
    speed = np.abs(np.diff(qs, axis=0)) / 1e-3
    assert np.all(speed <= limits.velocity + 1e-6)
    assert np.all(np.abs(np.diff(speed, axis=0)) / 1e-3 <= limits.acceleration + 1e-2)
    first = qs[times <= spans[0]]  # on the first edge only joint 2 moves
    assert np.allclose(np.delete(first, 2, axis=1), vias[0][np.arange(8) != 2])
    assert np.allclose(qs[-1], vias[2], atol=1e-3)


def test_joint_path_twist_is_the_derivative_of_its_pose_and_it_moves_the_posture():
    robot = load_robot("kaerot").placed(np.eye(4))  # a path's poses are in a world
    rng = np.random.default_rng(1)
    vias = [robot.random_configuration(rng) for _ in range(3)]
    posture = Posture(1.0, vias[0])
    limits = MotionLimits(0.5 * robot.velocity_limits, np.full(8, 1.0), np.full(8, 5.0))
    path = JointPath(robot, vias, limits, posture, 0.004)
    h = 1e-6
    for t in np.linspace(0.1, path.duration - 0.1, 9):
        (a, _), (b, _) = path.at(t - h), path.at(t + h)
        pose, twist = path.at(t)
        v = (b[:3, 3] - a[:3, 3]) / (2 * h)
        w = (b[:3, :3] - a[:3, :3]) / (2 * h) @ pose[:3, :3].T
        assert np.allclose(twist[:3], v, atol=1e-5)
        assert np.allclose(twist[3:], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-5)
        assert np.allclose(posture.reference, path.configuration(t)[0])
    assert np.allclose(path.at(path.duration)[0], robot.fk(vias[-1]))


def short_job(tmp_path, pull_time: float) -> str:
    """install_dam.yaml's first stage cut to its pull-out (``pull_time`` s) and the second
    stage's reverse, at 200 Hz, with its files named by absolute path."""
    data = yaml.safe_load((TAUGHT / "install_dam.yaml").read_text())
    data["rate_hz"] = RATE
    for key in ("scene", "ik"):
        data[key] = str((TAUGHT / data[key]).resolve())
    for segment in data["segments"].values():
        segment["payload"] = str((TAUGHT / segment["payload"]).resolve())
    take = data["stages"][0]
    take["path"] = take["path"][:2]
    take["path"][1]["time"] = pull_time
    back = dict(take, name="side_1 back in", path=[dict(w) for w in reversed(take["path"])])
    back["path"][0]["time"], back["path"][1]["time"] = 0.0, 2.0
    data["stages"] = [take, back]
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_dampath_job_writes_its_results_and_prints_a_table_per_segment(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["job", short_job(tmp_path, 2.0), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "side_1" in text and "whole job" in text and text.count(" ok") == 2
    arrays = np.load(out / "trajectory.npz")
    for key in ("qp", "working_set"):
        ticks = len(arrays[f"{key}_time"])
        assert ticks == 2 * int(2.0 * RATE)
        assert arrays[f"{key}_q"].shape == (ticks + 1, 8)
        assert np.array_equal(np.unique(arrays[f"{key}_stage"]), [0, 1])
        assert np.all(np.diff(arrays[f"{key}_time"]) > 0)
    summary = yaml.safe_load((out / "summary.json").read_text())
    assert summary["ok"] and [s["name"] for s in summary["stages"]] == [
        "side_1 take and carry",
        "side_1 back in",
    ]


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_dampath_job_that_fails_a_check_stops_there_and_exits_1_naming_it(tmp_path, capsys):
    """The pull-out in 0.3 s instead of 2 s: the tool cannot keep up. Each method stops
    after that stage, as a crew would; the results say so, and the command names it."""
    out = tmp_path / "o"
    assert main(["job", short_job(tmp_path, 0.3), "--out", str(out), "--quiet"]) == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("dampath: job not done: side_1 take and carry (qp): ")
    summary = yaml.safe_load((out / "summary.json").read_text())
    assert not summary["ok"] and (summary["stages_run"], summary["stages_in_job"]) == (1, 2)
    assert set(summary["stages"][0]["methods"]) == {"qp", "working-set"}


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_the_untimed_tick_at_a_stage_start_leaves_the_run_as_it_was(tmp_path, monkeypatch):
    """``prepare`` readies a stage's solvers; the run after it is the run without it."""
    import dampath.job

    job = Job.from_yaml(short_job(tmp_path, 2.0))
    _, prepared = run_job(job, ["qp", "working-set"])
    monkeypatch.setattr(dampath.job, "prepare", lambda *args: None)
    _, cold = run_job(Job.from_yaml(short_job(tmp_path, 2.0)), ["qp", "working-set"])
    for a, b in zip(prepared, cold, strict=True):
        for run_a, run_b in zip(a.runs, b.runs, strict=True):
            assert np.allclose(run_a.q, run_b.q, atol=1e-12, rtol=0.0)
            assert run_a.active == run_b.active


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_the_job_viewer_draws_the_robot_and_the_segment_offline(tmp_path):
    """``dampath job --animate``: viewer.html opens offline and shows the robot and the held
    segment; the recording puts each segment on the tool while held (the tool's pose at
    the frame's q, composed with the grip) and hides the ones not yet taken."""
    from dampath.recording import load_job_recording
    from test_viewer import CHROMIUM, hsv, open_in_chromium

    out = tmp_path / "out"
    assert main(["job", short_job(tmp_path, 2.0), "--out", str(out), "--quiet", "--animate"]) == 0
    recording = load_job_recording(out, fps=10.0)
    track = recording.tracks[0]
    assert len(track.times) == 40  # 4 s at 10 frames per second
    by_name = {piece.name: piece for piece in recording.pieces}
    assert set(by_name) == {"side_1", "side_2", "centre"}
    held = by_name["side_1"]
    assert held.shown.all() and not by_name["side_2"].shown.any()
    job = Job.from_yaml(short_job(tmp_path, 2.0))
    placement = job.payloads["side_1"].placement
    for k in (0, 17, 39):
        assert np.allclose(held.poses[k], job.placed.fk(track.q[k]) @ placement, atol=1e-12)
    if CHROMIUM is None:
        pytest.skip("no Chromium to open viewer.html in (apt-get install chromium; .ci/run does)")
    image, urls = open_in_chromium(out / "viewer.html", tmp_path)
    assert urls == []
    h, s, v = np.moveaxis(hsv(image), 2, 0)
    robot = (h > 15 / 360) & (h < 45 / 360) & (s > 0.25) & (v > 0.3)
    segment = (h > 50 / 360) & (h < 85 / 360) & (s > 0.4) & (v > 0.5)
    assert robot.sum() > 500 and segment.sum() > 300, (robot.sum(), segment.sum())


# --- configurations refused before anything runs ------------------------------------------


def edited_job(tmp_path, edit) -> Path:
    """install_dam.yaml with its files named by absolute path, changed by ``edit(data)``."""
    data = yaml.safe_load((TAUGHT / "install_dam.yaml").read_text())
    for key in ("scene", "ik"):
        data[key] = str((TAUGHT / data[key]).resolve())
    for segment in data["segments"].values():
        segment["payload"] = str((TAUGHT / segment["payload"]).resolve())
    edit(data)
    path = tmp_path / "job.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def refused_at_load(path: Path, message: str) -> None:
    start = time.perf_counter()
    with pytest.raises(ConfigError, match=message) as error:
        Job.from_yaml(path)
    assert time.perf_counter() - start < 20.0 and "\n" not in str(error.value)


def test_a_seated_segment_inside_the_plant_is_refused_with_the_pair_and_the_depth(tmp_path):
    def into_the_wall(data):
        data["segments"]["side_1"]["xyz"][0] += 0.2  # 0.2 m off the nozzle's axis

    refused_at_load(
        edited_job(tmp_path, into_the_wall),
        r"segments.side_1 seated is 0.0\d+ m deep in the plant's nozzle \(side_1/nozzle\)",
    )


def test_segments_seated_together_must_not_overlap(tmp_path):
    def on_top(data):
        data["segments"]["side_2"] = dict(data["segments"]["side_1"])

    refused_at_load(
        edited_job(tmp_path, on_top), r"segments side_1 and side_2 seated together overlap by"
    )


def test_a_segment_held_inside_the_arm_is_refused_with_the_pair_and_the_depth(tmp_path):
    """The centre strip's grip moved 0.3 m back along the tool's z: inside link 5, a pair
    the distance engine drops (it touches at every configuration)."""
    payload = yaml.safe_load((CONFIGS / "dam_centre_b.yaml").read_text())
    payload["xyz"] = [0.0, 0.0, -0.3]
    (tmp_path / "centre.yaml").write_text(yaml.safe_dump(payload))

    def held_inside(data):
        data["segments"]["centre"]["payload"] = str(tmp_path / "centre.yaml")

    refused_at_load(
        edited_job(tmp_path, held_inside),
        r"segments.centre: the payload '.+' held at the tool is 0.\d+ m deep in link5",
    )


def test_a_stage_naming_no_segment_or_a_name_twice_is_refused(tmp_path):
    def no_segment(data):
        data["stages"][2]["segment"] = "side_9"

    def twice(data):
        data["stages"][3]["name"] = data["stages"][1]["name"]

    refused_at_load(edited_job(tmp_path, no_segment), r"stages\[2\]: unknown segment 'side_9'")
    refused_at_load(
        edited_job(tmp_path, twice), r"stages\[3\]: name 'side_1 insert' is already stages\[1\]'s"
    )


#: Where START settles from install_dam.yaml's seed (rounded): a seed START keeps.
SETTLED = [0.0, 0.342519, -0.11905, 1.526515, 0.969689, -0.69779, -1.136072, 0.019941]


def slow_transfer_job(tmp_path, scale: float) -> Path:
    """One stage, nothing held: a transfer from where START settles, joint 1 turned
    0.3 rad, at ``scale`` times its velocity limit (1.5 rad/s)."""

    def one_transfer(data):
        goal = list(SETTLED)
        goal[1] += 0.3
        data["rate_hz"] = RATE
        data["start"]["seed"] = SETTLED
        data["transfer"]["velocity_scale"] = scale
        data["stages"] = [{"name": "slow", "segment": "side_1", "transfer": goal}]

    return edited_job(tmp_path, one_transfer)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_slow_transfer_runs_or_is_refused_up_front(tmp_path, capsys):
    """A transfer too slow for any run (1e-4 of the velocity limits: hours across a joint's
    range) is refused at load, one line; a slow one within the range (0.05 rad/s, 15 times
    slower than the shipped jobs') runs: 0.3 rad in 6.2 s, the closed form's."""
    path = slow_transfer_job(tmp_path, 1e-4)
    refused_at_load(path, r"field 'transfer.velocity_scale' 0.0001: a transfer across \w+'s range")
    start = time.perf_counter()
    assert main(["job", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "velocity_scale" in err and time.perf_counter() - start < 20
    _, stages = run_job(Job.from_yaml(slow_transfer_job(tmp_path, 0.05 / 1.5)), ["qp"])
    (run,) = stages[0].runs
    least = rest_to_rest_time(0.3, 0.05, 1.0, 5.0)  # 6.2 s
    assert least <= stages[0].scenario.path.duration < least + 1.0 / RATE
    assert len(run.times) == round(stages[0].scenario.path.duration * RATE)
    assert stages[0].verdicts[0].ok, stages[0].verdicts[0].first_problem()


def test_a_planned_transfer_longer_than_a_run_is_one_line_before_it_runs(tmp_path, monkeypatch):
    import dampath.scenario

    job = Job.from_yaml(slow_transfer_job(tmp_path, 0.05 / 1.5))
    monkeypatch.setattr(dampath.scenario, "MAX_TICKS", 500)  # the 6.2 s transfer: 1240 ticks
    with pytest.raises(ConfigError, match=r"stages\[0\] \(slow\): the planned transfer") as error:
        run_job(job, ["qp"])
    ticks = round(rest_to_rest_time(0.3, 0.05, 1.0, 5.0) * RATE)
    assert f"{ticks} ticks; a run takes 1 to 500" in str(error.value) and ticks == 1240


def test_the_pictures_of_a_job_longer_than_an_hour_are_drawn_in_its_plant():
    """A whole job's scenario for its pictures is never run: however long the job, it is
    made (no waypoint's 3600 s bound, no run's ticks)."""
    job = load_at("install_dam.yaml")
    q = np.array(job.config.start.seed)
    ends = [job.placed.fk(q), job.placed.fk(q)]
    scenario = job.plant_scenario(ToolPath(ends, [0.0, 5000.0]))
    assert scenario.path.duration == 5000.0 and scenario.ticks == 5000 * RATE


# --- a job folder read back ---------------------------------------------------------------


@pytest.fixture(scope="module")
def job_folder(tmp_path_factory):
    """A job results folder as dampath writes it: the robot at START's seed for 20 ticks."""
    job = load_at("install_dam.yaml", 1000.0)
    ticks, seed = 20, np.array(job.config.start.seed)
    arrays = {
        "qp_time": np.arange(1, ticks + 1) / 1000.0,
        "qp_q": np.tile(seed, (ticks + 1, 1)),
        "qp_clearance": np.full(ticks, 0.05),
        "qp_stage": np.zeros(ticks, dtype=int),
        "qp_active": np.array(["joint4/max"] * ticks),
    }
    summary = {
        "job": str(TAUGHT / "install_dam.yaml"),
        "job_digest": job.digest(),
        "methods": {"qp": {"ticks": ticks}},
    }
    folder = tmp_path_factory.mktemp("job") / "run"
    with result_folder(folder, "job") as staging:
        np.savez_compressed(staging / "trajectory.npz", **arrays)
        (staging / "summary.json").write_text(json.dumps(summary))
    return folder, arrays, summary


def damaged_job(folder, tmp_path, arrays=None, summary=None) -> Path:
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    if arrays is not None:
        np.savez_compressed(copy / "trajectory.npz", **arrays)
    if summary is not None:
        (copy / "summary.json").write_text(json.dumps(summary))
    return copy


JOB_DAMAGES = {
    "a stage the job has not": ({"qp_stage": np.full(20, 12)}, None, r"qp_stage names a stage"),
    "time going back": (
        {"qp_time": np.arange(20, 0, -1) / 1000.0},
        None,
        r"qp_time does not increase",
    ),
    "NaN in q": ({"qp_q": np.full((21, 8), np.nan)}, None, r"qp_q holds nan"),
    "a 3-row q": ({"qp_q": np.zeros((3, 8))}, None, r"qp_q has shape \(3, 8\)"),
    "numbers for names": ({"qp_active": np.zeros(20)}, None, r"qp_active holds float64"),
    "another job": (None, {"job_digest": "0" * 16}, r"made by another job"),
    "no digest": (None, {"job_digest": None}, r"job_digest"),
    "more ticks than the arrays": (None, {"methods": {"qp": {"ticks": 30}}}, r"shape"),
}


@pytest.mark.parametrize("case", sorted(JOB_DAMAGES))
def test_a_damaged_job_folder_is_one_clean_error_per_case(job_folder, tmp_path, case):
    from dampath.recording import load_job_recording

    folder, arrays, summary = job_folder
    assert load_job_recording(folder, 10.0).tracks[0].q.shape == (1, 8)  # 20 ms: one frame
    array_change, summary_change, message = JOB_DAMAGES[case]
    copy = damaged_job(
        folder,
        tmp_path,
        None if array_change is None else {**arrays, **array_change},
        None if summary_change is None else {**summary, **summary_change},
    )
    with pytest.raises(ScenarioError, match=message) as error:
        load_job_recording(copy, 10.0)
    assert "\n" not in str(error.value) and str(copy) in str(error.value)


@pytest.mark.slow  # a short job at 200 Hz: about 4 s
def test_ticks_nearer_than_d_s_are_counted_not_failed(tmp_path):
    """The pull-out holds d_s (20 mm) on every tick; judged against a d_s of 0.5 m, its
    ticks are reported below it, and the run is still ok (a plan requires none)."""
    from dampath.checks import judge

    job = Job.from_yaml(short_job(tmp_path, 2.0))
    _, stages = run_job(job, ["qp"])
    stage = stages[0]
    (run,), (verdict,) = stage.runs, stage.verdicts
    assert verdict.ok and verdict.below_safety == []
    assert run.clearance.min() >= 0.02 - 1e-6
    distances = stage.scenario.ik_config.distances.model_copy(update={"safety_distance": 0.5})
    ik = stage.scenario.ik_config.model_copy(update={"distances": distances})
    strict = judge(run, job.robot, dataclasses.replace(stage.scenario, ik_config=ik))
    assert strict.ok and len(strict.below_safety) == int(np.sum(run.clearance < 0.5 - 1e-6)) > 0
