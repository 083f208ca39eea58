"""The boxes builder (a table with a shelf): parts, frames, free space, and probe distances
against the analytic distance to a box."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIGS, exact_engine, probe_robot, write_scene
from dampath import ConfigError
from dampath.scenes import load_scene


@pytest.fixture(scope="module")
def table():
    return load_scene(CONFIGS / "table_shelf.yaml")


def box_distance(point, centre, size) -> float:
    """Distance from a point outside an axis-aligned box (analytic)."""
    gap = np.maximum(np.abs(point - centre) - 0.5 * np.asarray(size), 0.0)
    return float(np.linalg.norm(gap))


def test_parts_frames_and_free_space(table):
    assert table.part_names == ["floor", "table", "shelf"]
    assert table.payload is None
    top = table.frame("table/top")
    assert np.allclose(top[:3, 3], [0.70, 0.0, 0.32])  # centre 0.30 + half of 0.04
    assert table.inside(np.array([0.7, 0.0, 0.5]))
    assert not table.inside(np.array([0.7, 0.0, 0.30]))  # inside the table top
    assert not table.inside(np.array([2.0, 0.0, 0.5]))  # outside the workspace


@pytest.mark.parametrize("point", [[0.7, 0.1, 0.5], [1.1, 0.6, 0.31], [0.4, -0.3, 0.1]])
def test_probe_distance_to_the_table_is_the_box_distance(table, point):
    point = np.array(point)
    engine = exact_engine(probe_robot(point, 0.02), table)
    report = engine.compute(np.zeros(1))
    k = report.names.index("probe/table")
    expected = box_distance(point, [0.70, 0.0, 0.30], [0.50, 1.00, 0.04]) - 0.02
    assert report.distance[k] == pytest.approx(expected, abs=1e-9)


def test_rotated_box_distance(tmp_path):
    def turn(data):
        data["geometry"]["boxes"]["table"]["rpy"] = [0.0, 0.0, np.pi / 2]

    scene = load_scene(write_scene(tmp_path, turn, "table_shelf.yaml"))
    point = np.array([0.70, 0.40, 0.50])  # above the turned top (now 1.0 m along x)
    engine = exact_engine(probe_robot(point, 0.02), scene)
    report = engine.compute(np.zeros(1))
    expected = box_distance(point, [0.70, 0.0, 0.30], [1.00, 0.50, 0.04]) - 0.02
    assert report.distance[report.names.index("probe/table")] == pytest.approx(expected, abs=1e-9)


def test_a_named_frame_is_where_its_xyz_and_rpy_put_it(tmp_path):
    """A frame of ``frames`` (a slot's axis, say): its pose is RotZ(yaw) RotY(pitch)
    RotX(roll) at xyz, built here from the three rotations by hand."""

    def name(data):
        data["geometry"]["frames"] = {"slot": {"xyz": [0.5, 0.1, 0.6], "rpy": [0.3, -0.2, 1.1]}}

    frame = load_scene(write_scene(tmp_path, name, "table_shelf.yaml")).frame("slot")

    def turn(axis, a):
        c, s = np.cos(a), np.sin(a)
        i, j = [k for k in range(3) if k != axis]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m if axis != 1 else m.T  # about y the signs of the off-diagonal swap

    expected = turn(2, 1.1) @ turn(1, -0.2) @ turn(0, 0.3)
    assert np.allclose(frame[:3, :3], expected) and np.allclose(frame[:3, 3], [0.5, 0.1, 0.6])


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d["geometry"].update(boxes={}), "field 'geometry.boxes'"),
        (
            lambda d: d["geometry"].update(frames={"table/top": {"xyz": [0, 0, 0]}}),
            "frames: 'table/top' is already a box's frame",
        ),
        (
            lambda d: d["geometry"].update(frames={"slot": {"xyz": [0, 0]}}),
            "field 'geometry.frames.slot.xyz.2'",
        ),
        (
            lambda d: d["geometry"]["workspace"].update(low=[0, 0, 2.0]),
            r"low \[0.0, 0.0, 2.0\] must be below high",
        ),
        (
            lambda d: d["geometry"]["boxes"]["table"].update(size=[0.5, -1.0, 0.04]),
            r"field 'geometry.boxes.table.size.1'",
        ),
    ],
)
def test_bad_boxes_give_one_line(tmp_path, mutate, message):
    with pytest.raises(ConfigError, match=message):
        load_scene(write_scene(tmp_path, mutate, "table_shelf.yaml"))


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_room_of_more_boxes_than_the_budget_is_refused_before_it_is_built(tmp_path):
    """2001 boxes (a file well under the 1 MB and 100,000-value bounds): one solid each,
    over the default max_solids of 2000; raised in the file, they load."""

    def crowd(data):
        data["geometry"]["boxes"] = {
            f"b{k}": {"size": [0.01, 0.01, 0.01], "xyz": [0.5, 0.0, 0.001 * k]} for k in range(2001)
        }

    path = write_scene(tmp_path, crowd, "table_shelf.yaml")
    with pytest.raises(ConfigError, match="2001 convex solids, more than max_solids 2000"):
        load_scene(path)
    path.write_text(path.read_text() + "max_solids: 2001\n")
    assert len(load_scene(path).parts) == 2001
