"""Plant presets and the real dam: every preset validates with its geometry checks, the bore
walls keep the facet tolerance on the bowl's side, the nozzle is frusto-conical then
cylindrical with the seat in its cylindrical portion, the tube-end layer and the mount are
in the model, each dam segment passes the manway and the seated dam spans the bore."""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
import yaml
from scipy.spatial import ConvexHull

import dampath
from conftest import CONFIGS
from dampath.cli import main
from dampath.distances import DistanceEngine
from dampath.scene import PayloadConfig

PRESETS = sorted((CONFIGS / "plants").glob("*.yaml"))
SCENES = [*PRESETS, CONFIGS / "channel_head.yaml"]


def payload(name: str) -> dampath.Payload:
    return PayloadConfig.model_validate(yaml.safe_load((CONFIGS / name).read_text())).to_payload()


@pytest.fixture(scope="module", params=PRESETS, ids=lambda p: p.stem)
def preset(request) -> dampath.Scene:
    return dampath.load_scene(request.param)


def test_there_are_a_westinghouse_and_a_ce_preset():
    assert {"westinghouse_51", "ce_2700"} <= {p.stem for p in PRESETS}


@pytest.mark.parametrize("path", PRESETS, ids=lambda p: p.stem)
def test_every_preset_validates_and_its_home_is_free(path, capsys):
    assert main(["scene", "check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "free of collision" in out and "tube_ends" in out and "mount" in out


def test_every_value_of_a_preset_says_where_it_comes_from():
    """Each numeric line of geometry carries a source or the word ESTIMATE, or is one of the
    modelling values (wall panels, tolerance)."""
    modelling = ("wall_thickness", "facet_tolerance", "thickness: 0.02", "width: 0.025")
    for path in PRESETS:
        body = path.read_text().split("geometry:", 1)[1]
        for line in body.splitlines():
            value = line.split("#")[0]
            if ":" in value and any(c.isdigit() for c in value.split(":", 1)[1]):
                if any(m in value for m in modelling):
                    continue
                assert "#" in line, f"{path.name}: {line.strip()!r} names no source"


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_bore_walls_stand_off_the_sphere_by_at_most_the_facet_tolerance(path):
    """On the bowl's side, every face of a bore wall (its convex hull, as coal sees it)
    lies inside the true sphere by at most ``facet_tolerance``: sampled densely on every
    face, the same bound as the bowl's own panels."""
    scene = dampath.load_scene(path)
    radius, tol = scene.builder.bowl.inner_radius, scene.builder.facet_tolerance
    grid = np.array([(i, j, 12 - i - j) for i in range(13) for j in range(13 - i)]) / 12.0
    for part in scene.parts:
        if part.name not in ("manway", "nozzle", "bowl"):
            continue
        worst = 0.0
        for solid in part.solids:
            hull = ConvexHull(solid.vertices)
            points = np.einsum("fk,tkd->tfd", grid, solid.vertices[hull.simplices])
            worst = max(worst, float(np.max(radius - np.linalg.norm(points, axis=2))))
        assert worst <= tol, f"{part.name}: {worst * 1e3:.2f} mm in front of the sphere"


def probe(scene: dampath.Scene, point: np.ndarray, radius: float = 0.01) -> dict[str, float]:
    """Per part, the exact distance of a small sphere at ``point`` (world, m)."""
    sphere, request = coal.Sphere(radius), coal.DistanceRequest()
    placed = coal.Transform3s(np.eye(3), point)
    out = {}
    for part in scene.parts:
        best = np.inf
        for solid in part.solids:
            shape = dampath.distances.convex_shape(solid)
            best = min(
                best,
                coal.distance(
                    sphere, placed, shape, coal.Transform3s(), request, coal.DistanceResult()
                ),
            )
        out[part.name] = best
    return out


def test_the_nozzle_narrows_through_its_cone_and_seats_the_dam_in_the_cylinder(preset):
    """A sphere moved along the nozzle axis touches the wall where the bore's radius says:
    the cone's radius falls linearly from the mouth, then the cylinder's is constant; the
    seat (nozzle_ring) lies past the cone, in the cylindrical portion."""
    nozzle = preset.builder.nozzle
    frame = preset.frame("nozzle")
    half_angle = math.atan((nozzle.mouth_radius - 0.5 * nozzle.bore_diameter) / nozzle.cone.length)
    tol = preset.builder.facet_tolerance
    for depth in (0.3 * nozzle.cone.length, 0.7 * nozzle.cone.length):
        r = nozzle.radius_at(depth)
        offset = r - 0.1  # a probe 0.1 m in from the wall, radially
        point = frame[:3, :3] @ np.array([offset, 0.0, depth]) + frame[:3, 3]
        expected = 0.1 * math.cos(half_angle) - 0.01  # normal distance to the cone, minus the probe
        assert expected - tol - 1e-6 <= probe(preset, point)["nozzle"] <= expected + 1e-6
    depth = 0.5 * (nozzle.cone.length + nozzle.ring.depth)  # in the cylinder, before the seat
    point = frame[:3, :3] @ np.array([0.5 * nozzle.bore_diameter - 0.1, 0.0, depth]) + frame[:3, 3]
    assert 0.09 - tol - 1e-6 <= probe(preset, point)["nozzle"] <= 0.09 + 1e-6
    assert nozzle.ring.depth >= nozzle.cone.length


def test_the_tube_end_layer_and_the_mount_are_obstacles(preset):
    layer = preset.builder.tube_sheet.tube_end_layer
    below = np.array([0.8, 0.0, -layer - 0.05])
    assert probe(preset, below)["tube_ends"] == pytest.approx(0.05 - 0.01, abs=1e-9)
    robot = dampath.kaerot().placed(preset.base_pose)
    engine = DistanceEngine(robot, preset)
    names = set(engine.names)
    assert "carriage/mount" not in names and "link1/mount" not in names  # they ride on it
    assert {"link2/mount", "link5/mount", "carriage/tube_ends"} <= names


def test_each_dam_segment_passes_the_manway_lengthwise(preset):
    """The segment's cross-section across its length (its outline's width by its thickness,
    every corner of that rectangle) fits inside the manway's bore, with d_s to spare."""
    bore = preset.builder.manway.bore_diameter
    for name in ("dam_centre.yaml", "dam_side.yaml", "dam_centre_b.yaml", "dam_side_b.yaml"):
        segment = payload(name)
        width, thickness = segment.size[2], segment.size[1]
        assert math.hypot(width, thickness) + 2 * 0.02 < bore, name


def seated_outlines() -> list[np.ndarray]:
    """The three segments' outlines in the nozzle's cross-section (m): the centre strip on
    the axis (0.254 m wide), the side segments' chords 0.13 m either side, turned half a
    turn apart: a 3 mm joint between the centre and each side."""
    centre = payload("dam_centre.yaml").outline
    side = payload("dam_side.yaml").outline
    upper = side + [0.0, 0.13]
    lower = -upper
    return [centre[:, [0, 1]], upper, lower]


def inside(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Which points (k, 2) lie in the convex polygon (its corners in order)."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = points[:, None, :] - polygon[None, :, :]
    cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]
    return np.all(cross >= -1e-9, axis=1) | np.all(cross <= 1e-9, axis=1)


def test_the_seated_dam_spans_the_bore_and_each_segment_fits_it():
    """Westinghouse preset: the three segments, seated side by side, cover the bore's disc
    but a rim of at most 7 mm (a 5 mm seal gap and the polygons' chords of the circle) and
    the two 3 mm joints between them (|y| in (0.127, 0.13) m); none reaches past the bore;
    they do not overlap."""
    scene = dampath.load_scene(CONFIGS / "plants" / "westinghouse_51.yaml")
    r_bore = 0.5 * scene.builder.nozzle.bore_diameter
    outlines = seated_outlines()
    rng = np.random.default_rng(0)
    angle, rho = rng.uniform(0, 2 * np.pi, 20000), np.sqrt(rng.uniform(0, 1, 20000))
    disc = np.column_stack([np.cos(angle), np.sin(angle)]) * rho[:, None] * (r_bore - 0.007)
    covered = np.zeros(len(disc), dtype=int)
    for outline in outlines:
        assert np.linalg.norm(outline, axis=1).max() <= r_bore - 0.005 + 1e-4  # 4 decimals
        covered += inside(outline, disc)
    joints = (np.abs(disc[:, 1]) > 0.127 - 1e-9) & (np.abs(disc[:, 1]) < 0.13 + 1e-9)
    assert np.all(covered[~joints] >= 1)
    assert np.all(covered[joints] == 0) and 0 < joints.sum() < 0.02 * len(disc)
    assert np.all(covered <= 1)  # no two overlap
