"""`dampath plan`: PLAN.yaml checked at the edge, the hand-over and seat poses against their
definitions (an independent computation on the payload's corners), the grips on a cut plate,
the infeasible answer for a manway too small, and a transfer's given `via` followed as given.
The whole plan of a preset is in tests/test_plan_slow.py."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, TAUGHT
from dampath.cli import main
from dampath.config import load, read_yaml, validate
from dampath.dam import cut_dam
from dampath.errors import ConfigError
from dampath.job import Job, JobConfig
from dampath.plan import PlanConfig, along_axis, grip_payload, in_frame, take_pose, tool_at
from dampath.planning import Planning
from dampath.scene import pose_from_xyz_rpy

PLAN = CONFIGS / "plans" / "westinghouse_51.yaml"


def plan_file(tmp_path, **changes) -> object:
    """The Westinghouse plan with ``changes`` (a dotted key -> value), written beside a copy
    of the files it names."""
    data = read_yaml(PLAN)
    data["scene"] = str(CONFIGS / "plants" / "westinghouse_51.yaml")
    data["ik"] = str(CONFIGS / "ik.yaml")
    for key, value in changes.items():
        where = data
        *path, last = key.split(".")
        for part in path:
            where = where.setdefault(part, {})
        where[last] = value
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("key", "value", "field"),
    [
        ("dam.cut.segments", 12, "dam.cut.segments"),
        ("seat.rolls", 0, "seat.rolls"),
        ("handover.depth", -0.1, "handover.depth"),
        ("grip.grips", ["c"], "grip.grips"),
        ("times.insert", 0, "times.insert"),
        ("search.verifications", 9, "search.verifications"),
        ("search.candidates", 0, "search.candidates"),
        ("safety.insert", 2.0, "safety.insert"),
        ("mount.x", [0.7], "mount.x"),
        ("mount.yaw", [], "mount.yaw"),
        ("mount.y", [0.1, 0.1], "mount.y"),
        ("mount.tries", 0, "mount.tries"),
    ],
)
def test_a_bad_plan_field_is_one_line_naming_it(tmp_path, key, value, field):
    with pytest.raises(ConfigError) as caught:
        load(PlanConfig, plan_file(tmp_path, **{key: value}))
    message = str(caught.value)
    assert field in message and "\n" not in message


def test_a_dam_is_cut_or_given_not_both(tmp_path):
    segments = {"side_1": {"payloads": ["a.yaml"], "xyz": [0, 0, 0.3]}}
    with pytest.raises(ConfigError, match="dam: give cut or segments"):
        load(PlanConfig, plan_file(tmp_path, **{"dam.segments": segments}))


def test_grips_hold_the_plate_by_its_face_from_each_end():
    """Grip b of the Westinghouse side plate is the shipped dam_side_b.yaml's grip to 1 cm:
    0.14 m from the +x end, in the middle of the width there, the face 0.02 m from the
    tool; a is its mirror."""
    side = cut_dam(0.787, 3)[0]
    b, a = (grip_payload(side, g, load(PlanConfig, PLAN).grip) for g in ("b", "a"))
    shipped = yaml.safe_load((CONFIGS / "dam_side_b.yaml").read_text())
    assert np.allclose(b.xyz, shipped["xyz"], atol=0.01)
    assert b.xyz[0] == pytest.approx(-(side.outline[:, 0].max() - 0.14), abs=1e-6)
    assert a.xyz[0] == pytest.approx(-b.xyz[0])
    assert b.xyz[2] == pytest.approx(0.02 + 0.025)
    assert b.mass == pytest.approx(side.mass, abs=1e-3)


def test_the_take_pose_holds_the_plate_lengthwise_in_the_bore_its_end_at_depth():
    """On the plate's corners, in the manway's frame: the far end at the depth, the
    section's box centred on the axis, the tool's z at the roll; the pulled-out pose
    0.45 m back along the axis."""
    side = cut_dam(0.787, 3)[0]
    manway = pose_from_xyz_rpy((0.3, -0.9, -0.5), (0.4, -1.1, 0.2))
    for grip in ("a", "b"):
        payload = grip_payload(side, grip, load(PlanConfig, PLAN).grip).to_payload()
        for roll in (0.0, 2.0, 4.5):
            take = take_pose(manway, payload, roll, 0.4)
            corners = payload.solid(take @ payload.placement).vertices
            local = (corners - manway[:3, 3]) @ manway[:3, :3]
            assert local[:, 2].max() == pytest.approx(0.4)
            assert np.allclose((local[:, :2].min(0) + local[:, :2].max(0)) / 2, 0, atol=1e-9)
            assert np.ptp(local[:, 2]) == pytest.approx(side.length)  # lengthwise
            z = np.linalg.inv(manway)[:3, :3] @ take[:3, 2]
            assert math.atan2(z[1], z[0]) % (2 * math.pi) == pytest.approx(roll)
            pulled = along_axis(manway, take, -0.45)
            assert np.allclose(
                np.linalg.inv(manway) @ pulled @ np.linalg.inv(take) @ manway,
                pose_from_xyz_rpy((0, 0, -0.45), (0, 0, 0)),
            )


def test_the_seated_tool_puts_the_plate_on_its_seat_and_round_trips_its_frame():
    payload = grip_payload(cut_dam(0.787, 3)[1], "b", load(PlanConfig, PLAN).grip).to_payload()
    seat = pose_from_xyz_rpy((0.01, -0.02, 0.303), (math.pi / 2, 0.0, 1.8))
    tool = tool_at(seat, payload)
    assert np.allclose(tool @ payload.placement, seat)
    frame = pose_from_xyz_rpy((1.0, 0.2, -0.3), (0.1, 0.2, 0.3))
    xyz, rpy = in_frame(frame, frame @ tool)
    assert np.allclose(pose_from_xyz_rpy(xyz, rpy), tool, atol=1e-8)


def test_a_manway_too_small_for_the_segment_is_an_answer_exit_1(tmp_path, capsys):
    """No search: the manway's 0.25 m bore cannot pass the side plate's 0.263 m section;
    exit 1, no job written, plan.json and report.md name the segment and the reason."""
    path = plan_file(tmp_path, **{"handover.bore_diameter": 0.25})
    out = tmp_path / "out"
    code = main(["plan", str(path), "--out", str(out), "--quiet"])
    captured = capsys.readouterr()
    assert code == 1 and "infeasible" in captured.out
    assert not (out / "install.yaml").exists() and not (out / "remove.yaml").exists()
    record = json.loads((out / "plan.json").read_text())
    assert record["ok"] is False
    assert record["blocked"]["segment"] == "side_1" and record["blocked"]["stage"] == "manway"
    assert "0.250 m bore" in record["blocked"]["reason"]
    assert "manway's 0.250 m bore" in (out / "report.md").read_text()


def test_a_plan_names_the_field_a_plant_does_not_give(tmp_path):
    """A plant of boxes has no manway frame and no bores: each is one line naming the field."""
    path = plan_file(tmp_path, scene=str(CONFIGS / "table_shelf.yaml"))
    with pytest.raises(ConfigError, match="field 'handover.frame': frame 'manway'"):
        Planning(load(PlanConfig, path), path)
    frames = {"handover.frame": "table/top", "seat.frame": "shelf/top"}
    path = plan_file(tmp_path, scene=str(CONFIGS / "table_shelf.yaml"), **frames)
    with pytest.raises(ConfigError, match="field 'handover.bore_diameter'"):
        Planning(load(PlanConfig, path), path)


def job_with_via(via):
    data = read_yaml(TAUGHT / "install_dam.yaml")
    stage = next(s for s in data["stages"] if "transfer" in s)
    stage["via"] = via
    return validate(JobConfig, data, "job")


def test_a_via_needs_as_many_values_as_the_transfer():
    with pytest.raises(ConfigError, match="every via needs 8 values"):
        job_with_via([[0.0] * 7])


def test_a_transfer_with_via_follows_them_and_plans_nothing(monkeypatch):
    """The given via configurations are the transfer's path: OMPL is not called."""
    import dampath.job

    def no_planner(*args, **kwargs):
        raise AssertionError("planned")

    monkeypatch.setattr(dampath.job, "Planner", no_planner)
    data = read_yaml(TAUGHT / "install_dam.yaml")
    k = next(i for i, s in enumerate(data["stages"]) if "transfer" in s)
    goal = np.array(data["stages"][k]["transfer"])
    middle = (goal + np.array(data["start"]["seed"])) / 2
    data["stages"][k]["via"] = [middle.tolist()]
    job = Job(validate(JobConfig, data, "job"), TAUGHT / "install_dam.yaml")
    q = np.array(data["start"]["seed"])
    job.scenario(k, q)
    assert [p.tolist() for p in job.planned(k)] == [q.tolist(), middle.tolist(), goal.tolist()]


def test_what_blocked_is_the_candidate_that_got_furthest():
    """Of the failures, the latest phase, then the latest segment of the install (the
    earliest of the removal), then the largest clearance."""
    from dampath.planning import furthest

    order = ["side_1", "side_2", "centre"]
    rows = [
        {"phase": "install", "segment": "side_1", "ok": False, "clearance_m": 0.05},
        {"phase": "install", "segment": "side_2", "ok": False, "clearance_m": 0.01},
        {"phase": "install", "segment": "side_2", "ok": False, "clearance_m": 0.02},
        {"phase": "install", "segment": "centre", "ok": True, "clearance_m": 0.03},
    ]
    assert furthest(rows, order) is rows[2]
    rows.append({"phase": "removal", "segment": "centre", "ok": False, "clearance_m": 0.0})
    rows.append({"phase": "removal", "segment": "side_2", "ok": False, "clearance_m": 0.0})
    assert furthest(rows, order) is rows[-1]
    assert furthest([r for r in rows if r["ok"]], order) is None


def test_both_verifications_run_at_once_and_their_records_come_back(tmp_path, monkeypatch):
    """The removal's verification runs in a forked process beside the install's (two
    cores or more): its summary and its record come back, the answer is both's."""
    import os

    path = plan_file(tmp_path)
    planning = Planning(load(PlanConfig, path), path)

    def verify(self, kind, *args):
        self.outcome.verified[kind] = {"kind": kind, "pid": os.getpid()}
        self.record({"phase": "verification", "job": kind, "pid": os.getpid()}, kind != "remove")
        return kind != "remove"

    monkeypatch.setattr(Planning, "verify", verify)
    assert planning.verify_both({"install": (), "remove": ()}) is False
    rows = planning.outcome.candidates
    assert [r["job"] for r in rows] == ["install", "remove"]
    assert set(planning.outcome.verified) == {"install", "remove"}
    if len(os.sched_getaffinity(0)) >= 2:
        assert rows[0]["pid"] == os.getpid() != rows[1]["pid"]
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    planning.outcome.candidates.clear()
    assert planning.verify_both({"install": (), "remove": ()}) is False
    assert {r["pid"] for r in planning.outcome.candidates} == {os.getpid()}


def test_a_users_file_of_a_payload_name_is_refused_before_the_search(tmp_path, monkeypatch, capsys):
    """A given dam's payload file is named for its segment (payload_plate.yaml): with
    --force, a user's file of that name in --out stops the command before any planning,
    one line naming it, and the file stays as it was."""
    from slot_plant import write_plate_plan

    def no_search(self):
        raise AssertionError("planned")

    monkeypatch.setattr(Planning, "run", no_search)
    path = write_plate_plan(tmp_path, CONFIGS / "ik_job.yaml")
    out = tmp_path / "out"
    out.mkdir()
    (out / "payload_plate.yaml").write_text("mine\n")
    code = main(["plan", str(path), "--out", str(out), "--force", "--quiet"])
    err = capsys.readouterr().err
    assert code != 0 and "payload_plate.yaml" in err and "never replaces" in err
    assert (out / "payload_plate.yaml").read_text() == "mine\n"


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_search_that_spends_its_budget_stops_and_says_so(tmp_path, capsys):
    """``search.candidates`` 3 on the plant of boxes (its plan takes 19): the search stops
    at the third candidate with exit 1 and no job, plan.json says the budget was spent and
    lists the 3, report.md says that no plan was found within it (not that none exists)."""
    from slot_plant import write_plate_plan

    path = write_plate_plan(tmp_path, CONFIGS / "ik_job.yaml")
    data = yaml.safe_load(path.read_text())
    data["search"]["candidates"] = 3
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    code = main(["plan", str(path), "--out", str(out), "--quiet"])
    captured = capsys.readouterr()
    assert code == 1 and "no plan within the search's budget" in captured.out
    assert not (out / "install.yaml").exists() and not (out / "remove.yaml").exists()
    record = json.loads((out / "plan.json").read_text())
    assert record["ok"] is False and record["budget_spent"] is True
    assert len(record["candidates"]) == 3 and record["blocked"] in record["candidates"]
    report = (out / "report.md").read_text()
    assert "budget of 3 candidates" in report and "Infeasible" not in report


def test_mounts_are_tried_nearest_first_ties_in_the_order_given():
    """hypot(dx, dy) + 0.5 m x |dyaw|: the plant's own first; 0.1 m in x and 0.2 rad of
    yaw (0.1 m) tie and keep the lists' order (x before yaw)."""
    from dampath.plan import MountConfig
    from dampath.plan_mount import moves

    mount = MountConfig(x=(0.1, 0.0, -0.05), y=(0.0, 0.3), yaw=(0.0, 0.2))
    got = moves(mount)
    assert got[:4] == [(0.0, 0.0, 0.0), (-0.05, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.0, 0.2)]
    key = [math.hypot(m[0], m[1]) + 0.5 * abs(m[2]) for m in got]
    assert key == sorted(key) and len(got) == len(set(got)) == 12


def test_a_moved_mount_moves_the_base_and_the_mount_with_it():
    """The plant with its mount moved (dx, dy, dyaw): every point of the robot (the tool
    at home, the mast's boxes, the anchor) is the plant's turned by dyaw about the world's
    z through the base, then shifted by (dx, dy, 0): an independent composition."""
    from dampath.plan import moved_plant
    from dampath.robots import load_robot
    from dampath.scenes import load_scene

    path = CONFIGS / "plants" / "westinghouse_51.yaml"
    data = read_yaml(path)
    before = load_scene(path)
    move = (0.03, -0.02, math.radians(4.0))
    after = load_scene(path, moved_plant(data, move, "plan.yaml"))
    assert data == read_yaml(path)  # the content given is left as it was
    c, s = math.cos(move[2]), math.sin(move[2])
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    base = before.base_pose[:3, 3]

    def moved(p):
        return turn @ (p - base) + base + np.array([move[0], move[1], 0.0])

    robot = load_robot("kaerot")
    q = before.home(robot.n)
    tool_before = robot.placed(before.base_pose).fk(q)[:3, 3]
    tool_after = robot.placed(after.base_pose).fk(q)[:3, 3]
    assert np.allclose(tool_after, moved(tool_before), atol=1e-9)
    assert np.allclose(after.anchor, moved(before.anchor), atol=1e-9)
    mast = {p.name: p for p in before.parts}["mount"].solids
    mast_after = {p.name: p for p in after.parts}["mount"].solids
    for a, b in zip(mast, mast_after, strict=True):
        assert np.allclose(b.vertices, [moved(v) for v in a.vertices], atol=1e-9)
    others = [p.name for p in after.parts if p.name != "mount"]
    assert all(
        np.array_equal(x.vertices, y.vertices)
        for name in others
        for x, y in zip(
            {p.name: p for p in before.parts}[name].solids,
            {p.name: p for p in after.parts}[name].solids,
            strict=True,
        )
    )


def test_every_mount_searched_is_answered_and_listed(tmp_path, capsys):
    """A manway too small at every mount: each of the two mounts is searched and answered
    infeasible; exit 1, no job nor plant written; plan.json lists both mounts, nearest
    first, and report.md gives their table."""
    path = plan_file(tmp_path, **{"handover.bore_diameter": 0.25, "mount.x": [0.02, 0.0]})
    out = tmp_path / "out"
    code = main(["plan", str(path), "--out", str(out), "--quiet"])
    assert code == 1 and "infeasible" in capsys.readouterr().out
    assert not (out / "plant.yaml").exists() and not (out / "install.yaml").exists()
    record = json.loads((out / "plan.json").read_text())
    assert [m["dx_m"] for m in record["mounts"]] == [0.0, 0.02]
    assert all(m["answer"] == "infeasible" for m in record["mounts"])
    assert all(m["blocked"]["stage"] == "manway" for m in record["mounts"])
    report = (out / "report.md").read_text()
    assert "| +20 | +0 | +0.0 | infeasible |" in report
    assert "at this mount" in report and "(over the 2 mounts searched)" in report


def test_the_first_mount_that_plans_is_kept_else_the_furthest_answers(tmp_path, monkeypatch):
    """Each mount's search stubbed: the nearest two fail (the second further, in the
    removal), the third plans, the fourth is never searched. With the third failing too,
    the answer is the second's, whose search got furthest. Phases are summed over the
    mounts searched."""
    from dampath.plan_mount import nearest, place
    from dampath.planning import Outcome

    def run(self):
        k = [0.0, 0.01, 0.02, 0.03].index(self.move[0])
        if k in ok:
            return Outcome(ok=True, phases={"screening": 1.0})
        phase = "removal" if k == 1 else "install"
        blocked = {"ok": False, "phase": phase, "segment": "side_1", "stage": f"s{k}"}
        return Outcome(candidates=[blocked], blocked=blocked, phases={"screening": 1.0})

    monkeypatch.setattr(Planning, "run", run)
    path = plan_file(tmp_path, **{"mount.x": [0.03, 0.02, 0.01, 0.0]})
    config = load(PlanConfig, path)
    for ok, kept, searched in (({2, 3}, 0.02, 3), (set(), 0.01, 4)):
        planning, outcome = place(nearest(config, path))
        assert planning.move[0] == kept and len(outcome.mounts) == searched
        assert [m["dx_m"] for m in outcome.mounts] == [0.0, 0.01, 0.02, 0.03][:searched]
        assert outcome.phases["screening"] == searched
        assert outcome.ok == bool(ok)


def test_a_carry_in_joints_tries_the_pre_seat_when_no_approach_passes(tmp_path, monkeypatch):
    """IK and the transfers stubbed: every transfer to an approach configuration fails,
    one to the pre-seat configuration passes. The carry is then that transfer, the insert
    starts where it ends (the pre-seat configuration's tool pose, in the seat's frame:
    its forward kinematics, computed again here), and no approach stage is run."""
    import dampath.planning as planning_module
    from dampath.plan import in_frame
    from dampath.screening import Reached

    path = plan_file(tmp_path)
    planning = Planning(load(PlanConfig, path), path)
    home = planning.plant.home(planning.robot.n)
    at_approach, at_pre = home + 0.01, home - 0.01

    def reach(robot, scene, ik, goal, seeds, **kwargs):
        q = at_pre if np.allclose(goal, pre) else at_approach
        return [Reached(q, 1.0, "far")]

    transfers, chained = [], []

    def transfer(self, name, segment, start, goal, *args, **kwargs):
        transfers.append(goal)
        return {"name": name, "transfer": goal.tolist()} if goal is at_pre else None

    def chain(self, job, q, where):
        chained.append(job.config.stages)
        return q + 1.0

    monkeypatch.setattr(planning_module, "reach_pose", reach)
    monkeypatch.setattr(Planning, "transfer", transfer)
    monkeypatch.setattr(Planning, "chain", chain)
    seats = planning.seats(0.0)
    name = planning.order[0]
    grip = planning.grips[name][0]
    seat_tool = planning.seat_tool(seats[name], grip)
    pre = along_axis(planning.nozzle, seat_tool, -planning.config.seat.pre_seat)
    approach = along_axis(planning.nozzle, pre, -0.25)
    frame = planning.config.seat.frame
    insert = planning.path_stage(
        f"{name} insert", name, [(frame, pre, 0.0), (frame, seat_tool, 3.0)], holds=name
    )
    release = planning.path_stage(
        f"{name} release", name, [(frame, seat_tool, 0.0), (frame, pre, 3.0)], seated=[name]
    )
    got = planning.carry_in_joints(
        name, grip, seats, [], home, approach, pre, [insert, release], {"phase": "install"}
    )
    assert got is not None
    stages, q = got
    assert [s["name"] for s in stages] == [f"{name} carry", f"{name} insert", f"{name} release"]
    assert [g is at_approach for g in transfers] == [True, False]
    assert np.array_equal(q, at_pre + 1.0)
    xyz, rpy = in_frame(planning.plant.frame(frame), planning.fk(at_pre))
    assert stages[1]["path"][0]["xyz"] == xyz and stages[1]["path"][0]["rpy"] == rpy
    assert stages[1]["path"][1:] == insert["path"][1:] and stages[2] == release
    assert insert["path"][0]["xyz"] != xyz  # the given insert is left as it was
