"""The channel-head builder: validation of its YAML, and distances of probe spheres placed by
hand against analytic values (sphere, planes, cylinder)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, contact_of, exact_engine, probe_robot, write_scene
from dampath import ConfigError
from dampath.scenes import load_scene
from dampath.scenes.channel_head import direction


def test_channel_head_parts_and_robot_base_on_manway_axis(scene):
    names = [part.name for part in scene.parts]
    assert names == [
        "bowl",
        "tube_sheet",
        "divider_plate",
        "manway",
        "nozzle",
        "nozzle_ring",
        "nozzle_cap",
    ]
    assert all(len(part.solids) > 0 for part in scene.parts)
    base = scene.base_pose
    data = yaml.safe_load((CONFIGS / "channel_head.yaml").read_text())
    assert np.allclose(base[:3, 3], data["robot"]["base_xyz"])
    assert np.allclose(base[:3, 2], [0.0, 0.0, -1.0])  # hanging from the tube sheet
    assert np.allclose(base[:3, :3] @ base[:3, :3].T, np.eye(3))
    assert np.linalg.det(base[:3, :3]) == pytest.approx(1.0)
    assert tuple(scene.payload.size) == (0.75, 0.06, 0.30)
    assert set(scene.frames) == {"world", "manway", "nozzle"}


def test_manway_placement_helper_puts_the_base_on_the_axis(tmp_path):
    from conftest import manway_scene

    scene = manway_scene(tmp_path, offset=0.65)
    manway = scene.builder.manway
    axis = direction(manway.azimuth, manway.elevation)
    base = scene.base_pose
    assert np.allclose(base[:3, 2], -axis)  # base z points into the bowl along the axis
    assert np.allclose(np.cross(base[:3, 3], axis), 0.0, atol=1e-9)  # origin on the axis
    outer_end = math.sqrt(1.65**2 - 0.203**2) + 0.40
    assert np.linalg.norm(base[:3, 3]) == pytest.approx(outer_end + 0.65)


def delete(path: str):
    def mutate(data):
        *parents, last = path.split(".")
        for key in parents:
            data = data[key]
        del data[last]

    return mutate


def assign(path: str, value):
    def mutate(data):
        *parents, last = path.split(".")
        for key in parents:
            data = data[key]
        data[last] = value

    return mutate


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (delete("geometry.bowl.inner_radius"), r"missing field 'geometry.bowl.inner_radius'"),
        (
            assign("geometry.bowl.inner_radius", -1.65),
            r"field 'geometry.bowl.inner_radius': Input should be greater than or equal to 0.3 "
            r"\(got -1.65\)",
        ),
        (
            assign("geometry.manway.bore_diameter", 0.25),
            r"manway.bore_diameter 0.25 m is not larger than the payload's narrowest "
            r"cross-section \(diagonal 0.3059 m\)",
        ),
        (assign("geometry.bowl.colour", "grey"), r"unknown field 'geometry.bowl.colour'"),
        (
            assign("geometry.nozzle.azimuth", 1.5),
            r"nozzle: azimuth 1.5 rad, elevation -0.96 rad puts its wall across the divider",
        ),
        (
            assign("geometry.manway.wall_thickness", 0.05),
            r"manway.wall_thickness 0.05 m must be at least 0.\d+ m",
        ),
        (assign("geometry.nozzle.azimuth", -0.1), r"manway and nozzle are 0.\d+ rad apart"),
    ],
)
def test_bad_scene_file_gives_one_clear_error(tmp_path, mutate, message):
    with pytest.raises(ConfigError, match=message) as error:
        load_scene(write_scene(tmp_path, mutate))
    assert "\n" not in str(error.value)


def probe_distances(scene, position, radius=0.05):
    """Per scene part, the distance (m) of a probe sphere at ``position``, and the report."""
    robot = probe_robot(position, radius)
    engine = exact_engine(robot, scene, with_payload=False)
    engine_report = engine.compute(np.zeros(1))
    parts = {
        name.split("/")[1]: d
        for name, d in zip(engine_report.names, engine_report.distance, strict=True)
    }
    return parts, engine_report


def far_from_bores(scene, point: np.ndarray, margin: float) -> bool:
    for bore in (scene.builder.manway, scene.builder.nozzle):
        axis = direction(bore.azimuth, bore.elevation)
        outer = 0.5 * bore.bore_diameter + bore.wall_thickness
        limit = math.asin(outer / scene.builder.bowl.inner_radius) + margin
        if math.acos(point @ axis / np.linalg.norm(point)) < limit:
            return False
    return True


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_bowl_distance_matches_sphere_within_facet_tolerance(scene):
    radius, tol = scene.builder.bowl.inner_radius, scene.builder.facet_tolerance
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 40:
        az, el = rng.uniform(-1.4, 1.4), rng.uniform(-1.45, -0.25)
        point = direction(az, el) * rng.uniform(1.35, 1.6)
        if point[0] < 0.3 or not far_from_bores(scene, point, 0.1):
            continue
        parts, _ = probe_distances(scene, point)
        analytic = radius - np.linalg.norm(point) - 0.05
        # panels stand in front of the true surface by at most the facet tolerance
        assert analytic - tol - 1e-9 <= parts["bowl"] <= analytic + 1e-9
        checked += 1


def test_planes_match_analytic_distances(scene):
    half = 0.5 * scene.builder.divider_plate.thickness
    point = np.array([0.4, 0.3, -0.5])
    parts, _ = probe_distances(scene, point, radius=0.05)
    assert parts["divider_plate"] == pytest.approx(point[0] - half - 0.05, abs=1e-9)
    assert parts["tube_sheet"] == pytest.approx(-point[2] - 0.05, abs=1e-9)


@pytest.mark.parametrize("bore_name", ["manway", "nozzle"])
def test_bore_wall_distance_matches_cylinder(scene, bore_name):
    bore = getattr(scene.builder, bore_name)
    axis = direction(bore.azimuth, bore.elevation)
    side = np.cross(axis, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    r_bore, tol = 0.5 * bore.bore_diameter, scene.builder.facet_tolerance
    start = math.sqrt(scene.builder.bowl.inner_radius**2 - r_bore**2)
    for offset in (0.0, 0.05, 0.1):
        along = start + (bore.length if bore_name == "manway" else 0.45)
        point = axis * along + side * offset
        parts, _ = probe_distances(scene, point, radius=0.03)
        analytic = r_bore - offset - 0.03
        assert analytic - tol - 1e-9 <= parts[bore_name] <= analytic + 1e-9


def test_seating_ring_distance(scene):
    nozzle = scene.builder.nozzle
    axis = direction(nozzle.azimuth, nozzle.elevation)
    r_bore = 0.5 * nozzle.bore_diameter
    start = math.sqrt(scene.builder.bowl.inner_radius**2 - r_bore**2)
    point = axis * (start + nozzle.ring.depth + 0.5 * nozzle.ring.thickness)
    parts, _ = probe_distances(scene, point, radius=0.1)
    analytic = r_bore - nozzle.ring.width - 0.1
    assert (
        analytic - scene.builder.facet_tolerance - 1e-9 <= parts["nozzle_ring"] <= analytic + 1e-9
    )


@pytest.mark.parametrize("offset", [0.0, 0.25, 0.5])
def test_the_nozzle_is_closed_at_its_safe_end(scene, offset):
    """A probe on the nozzle's outer end, anywhere across the bore, is in the cap (the pipe
    beyond the safe end is not modelled, so it is closed); 0.1 m before the end, on the axis
    (0.1 m from the wall at most), it is 0.1 m less its radius from it."""
    nozzle = scene.builder.nozzle
    axis = direction(nozzle.azimuth, nozzle.elevation)
    side = np.cross(axis, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    r_bore = 0.5 * nozzle.bore_diameter
    end = math.sqrt(scene.builder.bowl.inner_radius**2 - nozzle.mouth_radius**2) + nozzle.length
    across = side * offset * r_bore * 0.99
    parts, _ = probe_distances(scene, axis * (end + 0.01) + across, radius=0.005)
    assert parts["nozzle_cap"] < 0.0
    if offset == 0.0:
        parts, _ = probe_distances(scene, axis * (end - 0.1), radius=0.02)
        assert parts["nozzle_cap"] == pytest.approx(0.08, abs=1e-6)


def test_penetration_gives_negative_distance_and_normal(scene):
    half = 0.5 * scene.builder.divider_plate.thickness
    point = np.array([half + 0.03, 0.2, -0.6])  # probe of radius 0.05: 0.02 m into the plate
    parts, report = probe_distances(scene, point, radius=0.05)
    k = report.names.index("probe/divider_plate")
    assert report.distance[k] == pytest.approx(-0.02, abs=1e-9)
    normal = report.contact_normal[contact_of(report, "probe/divider_plate")]
    assert np.allclose(normal, [-1.0, 0.0, 0.0], atol=1e-9)
    # into the bowl wall: depth 0.02 m, normal outwards along the radius
    radial = direction(1.2, -0.3)  # 99 deg from the manway, 53 deg from the nozzle
    point = radial * (scene.builder.bowl.inner_radius - 0.05 + 0.02)
    _, report = probe_distances(scene, point, radius=0.05)
    k = report.names.index("probe/bowl")
    tol = scene.builder.facet_tolerance
    assert -0.02 - tol - 1e-9 <= report.distance[k] <= -0.02 + 1e-9
    assert report.contact_normal[contact_of(report, "probe/bowl")] @ radial > 0.99


def test_home_configuration_is_checked(scene):
    assert scene.home(8).shape == (8,)
    with pytest.raises(ConfigError, match=r"field 'robot.home' must hold 7 finite joint values"):
        scene.home(7)


# --- scene size: the budget of convex solids ------------------------------------------------


def sized(radius: float, tolerance: float, bores: float = 1.0, wall: float | None = None):
    """The shipped channel head with the bowl's ``radius`` (m), the ``tolerance`` (m), the
    bores' diameters scaled by ``bores`` and their walls ``wall`` thick (m)."""

    def mutate(data):
        geometry = data["geometry"]
        geometry["bowl"]["inner_radius"] = radius
        geometry["facet_tolerance"] = tolerance
        for name in ("manway", "nozzle"):
            geometry[name]["bore_diameter"] *= bores
            if wall is not None:
                geometry[name]["wall_thickness"] = wall

    return mutate


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize(
    ("mutate", "count"),
    [
        (sized(10.0, 0.0005), 19783),  # the largest bowl at the finest tolerance
        (sized(10.0, 0.0005, 4.0, 1.0), 20886),  # and bores 1.6 and 4.3 m wide
        (sized(1.65, 0.0005), 4259),  # the shipped bowl at the finest tolerance
    ],
)
def test_a_scene_beyond_its_solid_budget_is_refused_up_front_with_the_count(
    tmp_path, mutate, count
):
    """Inside the documented ranges, and refused in seconds with the count and the way to
    raise the budget, before a solid is made (building their distance engine took 106 s
    for 4258 solids here, and grows with the cube of the count: some 20 minutes for
    10,000)."""
    path = write_scene(tmp_path, mutate)
    start = time.perf_counter()
    with pytest.raises(ConfigError) as error:
        load_scene(path)
    message = str(error.value)
    assert f"the scene would have {count} convex solids, more than max_solids 2000" in message
    assert "raise max_solids in the scene file" in message and "\n" not in message
    assert time.perf_counter() - start < 10.0


def test_max_solids_raises_the_budget(tmp_path):
    path = write_scene(tmp_path, sized(1.65, 0.001))
    with pytest.raises(ConfigError, match="2147 convex solids, more than max_solids 2000"):
        load_scene(path)
    data = yaml.safe_load(path.read_text())
    data["max_solids"] = 2200
    path.write_text(yaml.safe_dump(data))
    assert sum(len(part.solids) for part in load_scene(path).parts) == 2147


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize(
    ("larger", "tolerance"), [(1.0, 0.003), (1.0, 0.0015), (1.0, 0.0045), (1.2, 0.002)]
)
@pytest.mark.parametrize(
    "name", ["channel_head.yaml", "plants/westinghouse_51.yaml", "plants/ce_2700.yaml"]
)
def test_the_count_before_building_is_the_count_built(tmp_path, larger, tolerance, name):
    """``solid_count`` (from the tiling's sizes alone) equals the solids made, for the
    shipped plants (a cone, a tube-end layer), their bowls ``larger`` times as wide, at
    other tolerances."""
    data = yaml.safe_load((CONFIGS / name).read_text())
    data["geometry"]["bowl"]["inner_radius"] *= larger
    data["geometry"]["facet_tolerance"] = tolerance
    (tmp_path / "dam_segment.yaml").write_text((CONFIGS / "dam_segment.yaml").read_text())
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(data))
    scene = load_scene(tmp_path / "scene.yaml")
    built = sum(len(part.solids) for part in scene.parts if part.name != "mount")
    assert scene.builder.solid_count() == built


@pytest.mark.slow
def test_a_scene_at_its_budget_builds_its_distance_engine_in_reasonable_time(tmp_path, kaerot):
    """1966 solids (facet_tolerance 1.1 mm): accepted, and its engine built within a minute
    (12.5 s measured here)."""
    scene = load_scene(write_scene(tmp_path, sized(1.65, 0.0011)))
    assert sum(len(part.solids) for part in scene.parts) == 1966
    start = time.perf_counter()
    exact_engine(kaerot.placed(scene.base_pose), scene)
    assert time.perf_counter() - start < 60.0
