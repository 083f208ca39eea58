"""The generic scene core: solids, parts, frames, payload, and the loading of scene files
through a builder named in the file (a builder defined here proves the registry is open)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dampath
from conftest import CONFIGS
from dampath import ConfigError, Scene
from dampath.config import Model
from dampath.scene import Part, box, pose_from_xyz_rpy, prism
from dampath.scenes import BUILDERS, load_scene, register_builder

angles = st.floats(-3.0, 3.0)
lengths = st.floats(0.01, 2.0)


def face_planes(solid):
    """Unit normal and offset of every triangle's plane, oriented away from the centre."""
    v = solid.vertices[solid.triangles]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    offset = np.einsum("ki,ki->k", normal, v[:, 0])
    flip = np.einsum("ki,i->k", normal, solid.centre) > offset
    return np.where(flip[:, None], -normal, normal), np.where(flip, -offset, offset)


@settings(max_examples=50, deadline=None)
@given(st.tuples(lengths, lengths, lengths), st.tuples(angles, angles, angles))
def test_a_placed_box_is_convex_with_its_centre_inside_and_radius_covering_it(size, rpy):
    pose = pose_from_xyz_rpy((0.3, -0.2, 0.5), rpy)
    half = 0.5 * np.array(size)
    solid = box(-half, half, pose)
    assert np.allclose(solid.centre, pose[:3, 3])
    assert np.all(np.linalg.norm(solid.vertices - solid.centre, axis=1) <= solid.radius + 1e-12)
    assert solid.radius == pytest.approx(np.linalg.norm(half))
    normal, offset = face_planes(solid)
    # every vertex on the inner side of every face plane: convex; the centre strictly inside
    assert np.all(solid.vertices @ normal.T <= offset + 1e-9)
    assert np.all(normal @ solid.centre < offset)
    local = (solid.vertices - pose[:3, 3]) @ pose[:3, :3]
    assert np.allclose(np.abs(local), half)


def test_prism_between_two_squares_has_twelve_triangles():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    solid = prism(square, square + [0, 0, 2])
    assert solid.vertices.shape == (8, 3) and solid.triangles.shape == (12, 3)
    assert np.allclose(solid.centre, [0.5, 0.5, 1.0])


def test_scene_in_code_frames_home_and_free_space():
    part = Part("crate", (box(np.zeros(3), np.ones(3)),))
    top = np.eye(4)
    top[2, 3] = 1.0
    scene = Scene((part,), frames={"crate/top": top}, home_q=np.zeros(2))
    assert np.array_equal(scene.frame("world"), np.eye(4))
    assert np.array_equal(scene.frame("crate/top"), top)
    with pytest.raises(ConfigError, match="frame 'lid' is not one of world, crate/top"):
        scene.frame("lid")
    assert scene.home(2).shape == (2,)
    with pytest.raises(ConfigError, match=r"field 'robot.home' must hold 3 finite joint values"):
        scene.home(3)
    assert scene.inside(np.array([5.0, 5.0, 5.0]))  # no builder: anywhere
    assert scene.part_names == ["crate"]


def test_scene_refuses_repeated_or_empty_parts():
    solid = box(np.zeros(3), np.ones(3))
    with pytest.raises(ConfigError, match="part names must be unique"):
        Scene((Part("a", (solid,)), Part("a", (solid,))))
    with pytest.raises(ConfigError, match="part 'a' has no solids"):
        Scene((Part("a", ()),))


def test_payload_narrowest_section():
    payload = dampath.Payload("plate", np.array([0.75, 0.06, 0.30]), np.eye(4))
    assert payload.narrowest_section_diagonal() == pytest.approx(np.hypot(0.06, 0.30))


class Pillar(Model):
    """A builder defined outside the package: one vertical pillar of ``height`` m."""

    height: float

    def parts(self, payload):
        return (Part("pillar", (box(np.array([-0.1, -0.1, 0.0]), [0.1, 0.1, self.height]),)),)

    def frames(self):
        top = np.eye(4)
        top[2, 3] = self.height
        return {"pillar/top": top}

    def inside(self, point):
        return bool(point[2] > 0.0)


def test_a_builder_registered_from_outside_loads_from_yaml(tmp_path):
    register_builder("pillar", Pillar)
    try:
        path = tmp_path / "pillar.yaml"
        path.write_text(
            "builder: pillar\nrobot: {base_xyz: [1, 0, 0]}\n"
            "payload: {size: [0.1, 0.2, 0.3]}\ngeometry: {height: 2.5}\n"
        )
        scene = load_scene(path)
        assert scene.part_names == ["pillar"] and isinstance(scene.builder, Pillar)
        assert scene.frame("pillar/top")[2, 3] == 2.5
        assert np.allclose(scene.base_pose[:3, 3], [1, 0, 0])
        assert scene.payload is not None and scene.payload.name == "payload"
        assert not scene.inside(np.array([0.0, 0.0, -1.0]))
    finally:
        del BUILDERS["pillar"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "builder: castle\nrobot: {base_xyz: [0, 0, 0]}\n",
            "unknown scene builder 'castle' "
            r"\(known: channel_head, boxes\)",
        ),
        ("robot: {base_xyz: [0, 0, 0]}\n", "missing field 'builder'"),
        ("builder: boxes\nrobot: {base_xyz: [0, 0]}\n", r"missing field 'robot.base_xyz.2'"),
        (
            "builder: boxes\nrobot: {base_xyz: [0, 0, 0]}\n"
            "geometry: {boxes: {a: {size: [1, 1, 1], xyz: [0, 0, 0]}}}\n",
            "missing field 'geometry.workspace'",
        ),
        ("- 1\n- 2\n", "expected a mapping at the top, got list"),
        ("builder: [unclosed\n", "not valid YAML"),
    ],
)
def test_bad_scene_files_give_one_line(tmp_path, text, message):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message) as error:
        load_scene(path)
    assert "\n" not in str(error.value)


def test_missing_scene_file():
    with pytest.raises(ConfigError, match="cannot read"):
        load_scene(CONFIGS / "no_such_scene.yaml")


def test_payload_clearance_is_the_least_distance_over_every_solid(scene, rng):
    """payload_clearance measures the solids nearest bound first and stops at the first
    bound not below what it found: over random poses in and around the channel head (inside
    parts too), it returns the part and the distance of a plain loop over every solid by
    coal, within 1e-12 m."""
    import coal

    from dampath.distances import convex_shape, payload_clearance

    assert scene.payload is not None
    box = coal.Box(*scene.payload.size)
    twins = [(p.name, convex_shape(s)) for p in scene.parts for s in p.solids]
    centre = scene.frame("nozzle")[:3, 3]
    negative = 0
    for _ in range(60):
        pose = pose_from_xyz_rpy(centre + rng.uniform(-1.8, 1.8, 3), rng.uniform(-3, 3, 3))
        placed = pose @ scene.payload.placement
        transform = coal.Transform3s(placed[:3, :3], placed[:3, 3])
        plain = min(
            (
                coal.distance(
                    box,
                    transform,
                    twin,
                    coal.Transform3s(),
                    coal.DistanceRequest(),
                    coal.DistanceResult(),
                ),
                name,
            )
            for name, twin in twins
        )
        part, distance = payload_clearance(scene, pose)
        assert distance == pytest.approx(plain[0], abs=1e-12)
        negative += distance < 0.0
        if distance != plain[0]:
            continue
        assert part == plain[1] or distance == pytest.approx(0.0, abs=1e-9)
    assert 0 < negative < 60  # the poses reach inside the parts and out of them
