"""The dam cut from its nozzle (dampath.dam): the shipped plates again, their masses by the
circular segment's closed form, their seats from the plant's ring, the disc covered for
two to five segments, and the manway's fit."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yaml

import dampath
from conftest import CONFIGS, TAUGHT
from dampath.dam import ALUMINIUM, cut_dam, manway_fit, seat_depth
from dampath.errors import ConfigError


def shipped(name: str) -> np.ndarray:
    return np.array(yaml.safe_load((CONFIGS / name).read_text())["outline"])


def test_the_shipped_plates_are_the_westinghouse_nozzle_cut_in_three():
    """configs/dam_side.yaml and dam_centre.yaml (their corners to 4 decimals) are the 31 in
    bore cut at chords 0.13 m off the centre, with a 5 mm seal gap and 3 mm joints."""
    side_1, centre, side_2 = cut_dam(0.787, 3, chords=(-0.13, 0.13))
    assert [s.name for s in (side_1, centre, side_2)] == ["side_1", "centre", "side_2"]
    for plate, name in ((side_1, "dam_side.yaml"), (side_2, "dam_side.yaml")):
        assert np.allclose(plate.outline, shipped(name), atol=5e-5)
    assert np.allclose(centre.outline, shipped("dam_centre.yaml"), atol=5e-5)
    assert centre.width == pytest.approx(0.254) and side_2.width == pytest.approx(0.2585)


def circular_segment(r: float, d: float) -> float:
    """The area (m^2) of the part of a disc of radius r beyond a chord d (m) from its centre."""
    return r * r * math.acos(d / r) - d * math.sqrt(r * r - d * d)


def test_masses_are_the_plates_areas_times_thickness_and_density():
    """Against the circular segment's closed form (the outline's chords of the arc take a
    little less than 1 %): aluminium 50 mm plates, about 18.5 kg a side and 26 kg the
    centre."""
    r = 0.787 / 2 - 0.005
    side_1, centre, side_2 = cut_dam(0.787, 3, chords=(-0.13, 0.13))
    side_area = circular_segment(r, 0.13)
    centre_area = math.pi * r * r - 2 * circular_segment(r, 0.127)
    for plate, area in ((side_1, side_area), (side_2, side_area), (centre, centre_area)):
        exact = area * 0.05 * ALUMINIUM
        assert 0.99 * exact < plate.mass <= exact
    assert side_1.mass == pytest.approx(18.5, abs=0.3) and centre.mass == pytest.approx(26, abs=1)


def test_seats_come_from_the_plants_ring_and_match_the_shipped_job():
    """The Westinghouse preset's ring (0.33 m deep) puts the plates' mid-planes at 0.303 m
    (faces 2 mm before it); at a roll of 105 deg the seats are install_dam.yaml's."""
    scene = dampath.load_scene(CONFIGS / "plants" / "westinghouse_51.yaml")
    depth = seat_depth(scene.builder.nozzle.ring.depth, 0.05)
    assert depth == pytest.approx(0.303)
    job = yaml.safe_load((TAUGHT / "install_dam.yaml").read_text())["segments"]
    for plate in cut_dam(0.787, 3, chords=(-0.13, 0.13)):
        xyz, rpy = plate.seat(math.radians(105), depth)
        assert np.allclose(xyz, job[plate.name]["xyz"], atol=1e-6)
        assert np.allclose(rpy, job[plate.name]["rpy"], atol=1e-6)


def seated_points(plate, roll: float, depth: float) -> np.ndarray:
    """The plate's corners seated, in the nozzle's frame, through Pinocchio's rpy."""
    xyz, rpy = plate.seat(roll, depth)
    rotation = pin.rpy.rpyToMatrix(np.array(rpy))
    corners = np.column_stack(
        [plate.outline[:, 0], np.zeros(len(plate.outline)), plate.outline[:, 1]]
    )
    return corners @ rotation.T + np.array(xyz)


def inside(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points strictly inside a convex polygon (either winding)."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = points[:, None, :] - polygon[None, :, :]
    cross = edges[None, :, 0] * rel[:, :, 1] - edges[None, :, 1] * rel[:, :, 0]
    return np.all(cross > 0, axis=1) | np.all(cross < 0, axis=1)


@pytest.mark.parametrize("segments", [2, 3, 4, 5])
def test_the_seated_plates_cover_the_disc_but_the_rim_and_the_joints(segments):
    """Seated at a roll of 40 deg: every plate in the seat's plane and within the disc; the
    disc less a 3 mm rim is covered once, but for the joints (3 mm each, across the roll's
    direction), which no plate covers."""
    bore, gap, roll, depth = 0.737, 0.003, math.radians(40), 0.3
    plates = cut_dam(bore, segments, joint_gap=gap)
    r = bore / 2 - 0.005
    rng = np.random.default_rng(segments)
    angle, rho = rng.uniform(0, 2 * np.pi, 20000), np.sqrt(rng.uniform(0, 1, 20000))
    disc = np.column_stack([np.cos(angle), np.sin(angle)]) * rho[:, None] * (r - 0.003)
    covered = np.zeros(len(disc), dtype=int)
    for plate in plates:
        points = seated_points(plate, roll, depth)
        assert np.allclose(points[:, 2], depth)
        assert np.linalg.norm(points[:, :2], axis=1).max() <= r + 1e-9
        covered += inside(points[:, :2], disc)
    across = disc @ np.array([math.cos(roll - math.pi / 2), math.sin(roll - math.pi / 2)])
    chords = [-r + 2 * r * k / segments for k in range(1, segments)]
    joints = np.zeros(len(disc), dtype=bool)
    for k, c in enumerate(chords):
        below_d, above_d = k == 0, k + 1 == segments - 1
        low = c - (0.0 if below_d and not above_d else gap if above_d and not below_d else gap / 2)
        joints |= (across > low - 1e-9) & (across < low + gap + 1e-9)
    assert np.all(covered[~joints] == 1)
    assert np.all(covered[joints] == 0)


def test_the_manway_fit_and_bad_cuts_are_one_line_each():
    plates = cut_dam(0.787, 3, chords=(-0.13, 0.13))
    assert all(manway_fit(p, 0.406, 0.02) is None for p in plates)  # the 16 in manway
    reason = manway_fit(plates[1], 0.28, 0.02)
    assert reason is not None and "centre" in reason and "0.254 x 0.050" in reason
    assert "0.280 m" in reason
    with pytest.raises(ConfigError, match="field 'segments' must be 2 to 9, got 1"):
        cut_dam(0.787, 1)
    with pytest.raises(ConfigError, match="field 'chords'"):
        cut_dam(0.787, 3, chords=(0.1, 0.0))
    with pytest.raises(ConfigError, match="field 'bore_diameter'"):
        cut_dam(0.008, 3)
