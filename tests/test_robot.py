"""The KAEROT model against an independent modified-DH product, finite differences and URDF."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import dampath
from conftest import dh_frames, panda_urdf, trans
from dampath.errors import ConfigError, RobotModelError
from dampath.robots import (
    KAEROT_URDF,
    KaerotOptions,
    from_kaerot_notation,
    to_kaerot_notation,
    to_urdf,
)
from dampath.scenario import check_held
from dampath.scene import Payload


def random_qs(robot: dampath.Robot, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    return [robot.random_configuration(rng) for _ in range(count)]


def test_flange_and_tool_match_independent_dh_product(kaerot, rng):
    for q in random_qs(kaerot, rng, 200):
        flange = dh_frames(q)[7]
        assert np.allclose(kaerot.frame_pose_base(q, "link7"), flange, atol=1e-9, rtol=0)
        assert np.allclose(kaerot.fk_base(q), flange @ trans(0, 0, 0.25), atol=1e-9, rtol=0)


def test_every_link_frame_matches_dh_product(kaerot, rng):
    for q in random_qs(kaerot, rng, 20):
        frames = dh_frames(q)
        for i in range(1, 8):
            assert np.allclose(kaerot.frame_pose_base(q, f"link{i}"), frames[i], atol=1e-9)


def test_platform_axis_is_configurable(rng):
    axis = (1.0, 2.0, -0.5)
    robot = dampath.kaerot(KaerotOptions(platform_axis=axis))
    for q in random_qs(robot, rng, 20):
        assert np.allclose(robot.frame_pose_base(q, "link7"), dh_frames(q, axis)[7], atol=1e-9)


def finite_difference_jacobian(robot: dampath.Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of fk: linear rows from the position, angular from dR/dq R^T."""
    jac = np.zeros((6, robot.n))
    rot = robot.fk_base(q)[:3, :3]
    for k in range(robot.n):
        step = np.zeros(robot.n)
        step[k] = h
        plus, minus = robot.fk_base(q + step), robot.fk_base(q - step)
        jac[:3, k] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        w = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ rot.T
        jac[3:, k] = [w[2, 1], w[0, 2], w[1, 0]]
    return jac


def test_jacobian_matches_finite_differences(kaerot, rng):
    for q in random_qs(kaerot, rng, 50):
        fd = finite_difference_jacobian(kaerot, q)
        assert np.allclose(kaerot.jacobian_base(q), fd, atol=1e-6)


def test_limits_follow_table_2_in_si(kaerot):
    deg = np.deg2rad
    order = kaerot.joint_numbers
    assert list(order) == [8, 1, 2, 3, 4, 5, 6, 7]
    assert kaerot.joint_index(8) == 0 and kaerot.joint_index(4) == 4
    assert kaerot.limits.lower[kaerot.joint_index(2)] == pytest.approx(deg(-156.68))
    assert kaerot.limits.upper[kaerot.joint_index(7)] == pytest.approx(deg(180.0))
    assert kaerot.limits.upper[kaerot.joint_index(8)] == pytest.approx(0.5)
    assert list(kaerot.is_prismatic) == [True] + [False] * 7


def test_kaerot_notation_limits_are_table_2_left_column(kaerot):
    left = {1: (-135, 135), 2: (-147.18, 122.82), 3: (-167.82, 102.18), 4: (-90, 90)}
    left |= {5: (-90, 90), 6: (-90, 90), 7: (-90, 90)}
    low, high = to_kaerot_notation(kaerot.limits.lower), to_kaerot_notation(kaerot.limits.upper)
    for number, (lo, hi) in left.items():
        k = kaerot.joint_index(number)
        assert np.rad2deg(low[k]) == pytest.approx(lo) and np.rad2deg(high[k]) == pytest.approx(hi)
    q = kaerot.neutral()
    assert np.allclose(from_kaerot_notation(to_kaerot_notation(q)), q)


def test_capsules_join_consecutive_joint_origins(kaerot, rng):
    q = kaerot.random_configuration(rng)
    frames = dh_frames(q)
    data = kaerot.model.createData()
    gdata = pin.GeometryData(kaerot.geometry)
    pin.forwardKinematics(kaerot.model, data, q)
    pin.updateGeometryPlacements(kaerot.model, data, kaerot.geometry, gdata)
    ends = {f"link{i}": (frames[i][:3, 3], frames[i + 1][:3, 3]) for i in range(1, 6)}
    ends["link7"] = (frames[7][:3, 3], (frames[7] @ trans(0, 0, 0.25 + 0.015 - 0.10))[:3, 3])
    for k, obj in enumerate(kaerot.geometry.geometryObjects):
        if obj.name not in ends:
            continue
        assert isinstance(obj.geometry, coal.Capsule)
        pose = gdata.oMg[k]
        tips = [pose.act(np.array([0, 0, s * obj.geometry.halfLength])) for s in (-1, 1)]
        expected = ends[obj.name]
        assert np.allclose(tips[0], expected[0], atol=1e-12)
        assert np.allclose(tips[1], expected[1], atol=1e-12)
    names = [o.name for o in kaerot.geometry.geometryObjects]
    assert names == ["carriage", *[f"link{i}" for i in range(1, 8)], "gripper"]


def test_the_gripper_is_a_box_past_link_7_that_ends_15_mm_beyond_the_tool_point(kaerot, rng):
    """The gripper's box (0.07 x 0.03 x 0.10 m in the tool frame, its far face 15 mm past
    the tool point): its corners against the independent DH product; it and link 7's
    capsule lie inside the old link-7 capsule (radius 0.04 m, {7} to the tool point), so
    no clearance but the gripped plate's can be smaller than with the old model."""
    k = [o.name for o in kaerot.geometry.geometryObjects].index("gripper")
    obj = kaerot.geometry.geometryObjects[k]
    assert isinstance(obj.geometry, coal.Box) and obj.parentJoint == 8
    assert np.allclose(2 * obj.geometry.halfSide, [0.07, 0.03, 0.10])
    data, gdata = kaerot.model.createData(), pin.GeometryData(kaerot.geometry)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    for q in random_qs(kaerot, rng, 20):
        pin.forwardKinematics(kaerot.model, data, q)
        pin.updateGeometryPlacements(kaerot.model, data, kaerot.geometry, gdata)
        tool = dh_frames(q)[7] @ trans(0, 0, 0.25)
        local = signs * [0.035, 0.015, 0.05] + [0.0, 0.0, 0.015 - 0.05]
        expected = local @ tool[:3, :3].T + tool[:3, 3]
        got = signs * obj.geometry.halfSide
        got = np.array([gdata.oMg[k].act(c) for c in got])
        assert np.allclose(got, expected, atol=1e-12)
    corners = signs * [0.035, 0.015, 0.05] + [0.0, 0.0, 0.25 + 0.015 - 0.05]  # in {7}
    radial = np.hypot(corners[:, 0], corners[:, 1])
    assert radial.max() < 0.04 and corners[:, 2].min() >= 0.0
    assert corners[:, 2].max() <= 0.25 + 0.04  # the old capsule's end cap


def test_a_plate_held_20_mm_past_the_tool_point_is_5_mm_off_the_gripper(kaerot):
    """The plan's grip pad (20 mm from the tool point to the plate's face) leaves 5 mm
    between the gripper's tip and the plate; a pad of 10 mm puts the plate 5 mm deep in
    the gripper, which a job refuses at load (check_held), naming the pair."""
    q = 0.5 * (kaerot.limits.lower + kaerot.limits.upper)
    box = coal.Box(0.75, 0.05, 0.25)  # a plate held by its edge, 0.25 m along tool z
    k = [o.name for o in kaerot.geometry.geometryObjects].index("gripper")
    obj = kaerot.geometry.geometryObjects[k]
    for pad, gap in ((0.02, 0.005), (0.01, -0.005)):
        placement = np.eye(4)
        placement[2, 3] = pad + 0.125  # the plate's face pad past the tool point, along z
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        tool = pin.SE3(kaerot.model.frames[kaerot.tool_frame_id].placement)
        face = coal.distance(
            obj.geometry,
            coal.Transform3s(obj.placement),
            box,
            coal.Transform3s(tool * pin.SE3(placement)),
            request,
            result,
        )
        assert face == pytest.approx(gap, abs=1e-9)
        payload = Payload("plate", np.array([0.75, 0.05, 0.25]), placement)
        if gap > 0:
            check_held(kaerot, payload, q, "here")
        else:
            with pytest.raises(ConfigError, match=r"0.0050 m deep in gripper"):
                check_held(kaerot, payload, q, "here")


def test_urdf_round_trip_gives_same_fk_and_shapes(kaerot, rng, tmp_path):
    path = tmp_path / "kaerot.urdf"
    path.write_text(to_urdf(kaerot))
    loaded = dampath.Robot.from_urdf(path, tool_frame="tool", cylinders_as_capsules=True)
    assert loaded.joint_names == kaerot.joint_names
    assert np.array_equal(loaded.limits.lower, kaerot.limits.lower)
    assert np.array_equal(loaded.limits.upper, kaerot.limits.upper)
    for q in random_qs(kaerot, rng, 50):
        assert np.allclose(loaded.fk_base(q), kaerot.fk_base(q), atol=1e-12)
        assert np.allclose(loaded.jacobian_base(q), kaerot.jacobian_base(q), atol=1e-12)
    for a, b in zip(loaded.geometry.geometryObjects, kaerot.geometry.geometryObjects, strict=True):
        assert type(a.geometry) is type(b.geometry)
        if isinstance(b.geometry, coal.Box):
            assert np.allclose(a.geometry.halfSide, b.geometry.halfSide)
        else:
            assert a.geometry.radius == pytest.approx(b.geometry.radius)
        assert a.placement.isApprox(b.placement, 1e-12)


def test_shipped_urdf_is_generated_from_the_tables(kaerot):
    assert KAEROT_URDF.read_text() == to_urdf(kaerot)


def test_panda_from_example_robot_data_matches_pinocchio(rng):
    path, package_dir = panda_urdf()
    fingers = ["panda_finger_joint1", "panda_finger_joint2"]
    panda = dampath.Robot.from_urdf(
        path, tool_frame="panda_hand_tcp", package_dirs=[package_dir], locked_joints=fingers
    )
    reference = pin.buildModelFromUrdf(path)
    ref_data = reference.createData()
    frame = reference.getFrameId("panda_hand_tcp")
    assert panda.n == reference.nq - 2 and len(panda.geometry.geometryObjects) > 0
    with pytest.raises(RobotModelError, match="panda_finger_joint2.*mimics"):
        dampath.Robot.from_urdf(path, tool_frame="panda_hand_tcp", package_dirs=[package_dir])
    for q in random_qs(panda, rng, 50):
        pin.framesForwardKinematics(reference, ref_data, np.concatenate([q, [0.02, 0.02]]))
        assert np.allclose(panda.fk_base(q), ref_data.oMf[frame].homogeneous, atol=1e-12)
        assert np.allclose(panda.jacobian_base(q), finite_difference_jacobian(panda, q), atol=1e-6)


@pytest.mark.parametrize(
    ("q", "message"),
    [
        (np.zeros(7), r"q must have shape \(8,\), got shape \(7,\)"),
        (np.full(8, np.nan), "q must be finite"),
        ("eight", "q must hold real numbers"),
    ],
)
def test_bad_configuration_raises_input_error(kaerot, q, message):
    with pytest.raises(dampath.InputError, match=message):
        kaerot.fk_base(q)
    with pytest.raises(dampath.InputError, match=message):
        kaerot.jacobian_base(q)


def test_bad_models_raise_clear_errors(tmp_path):
    with pytest.raises(RobotModelError, match="platform_axis"):
        KaerotOptions(platform_axis=(0.0, 0.0, 0.0))
    with pytest.raises(RobotModelError, match=r"link_radius.link3 must be in \(0, 1\) m"):
        KaerotOptions(link_radius={"link3": -0.1})
    with pytest.raises(RobotModelError, match="does not exist"):
        dampath.Robot.from_urdf(tmp_path / "missing.urdf", tool_frame="tool")
    with pytest.raises(RobotModelError, match="tool_frame 'nope'"):
        dampath.Robot.from_urdf(KAEROT_URDF, tool_frame="nope")
