"""The tick state: one kinematics pass, point Jacobians against finite differences and against
Pinocchio's own frame Jacobians, the kinematic-Hessian layout, the support masks of a
branched robot (the Panda's fingers), and the distances it carries."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import dampath
from dampath import TickState
from dampath.distances import DistanceEngine
from dampath.errors import RobotModelError


def positions(robot, q, joints, local):
    """World positions of points fixed in joint frames, by plain forward kinematics."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    return np.array([data.oMi[int(j)].act(p) for j, p in zip(joints, local, strict=True)])


def test_point_jacobians_match_central_differences(kaerot, rng):
    state = TickState(kaerot)
    for _ in range(20):
        q = kaerot.random_configuration(rng)
        joints = rng.integers(1, kaerot.model.njoints, size=6)
        local = rng.normal(scale=0.3, size=(6, 3))
        state.update(q)
        world = np.array(
            [state.data.oMi[int(j)].act(p) for j, p in zip(joints, local, strict=True)]
        )
        jac = state.point_jacobians(joints, world)
        h = 1e-6
        for k in range(kaerot.n):
            e = np.zeros(kaerot.n)
            e[k] = h
            fd = positions(kaerot, q + e, joints, local) - positions(kaerot, q - e, joints, local)
            assert np.allclose(jac[:, :, k], fd / (2 * h), atol=1e-8)


def test_point_jacobian_of_the_tool_point_is_pinocchio_frame_jacobian(kaerot, rng):
    state = TickState(kaerot)
    joint = kaerot.model.frames[kaerot.tool_frame_id].parentJoint
    for _ in range(10):
        state.update(kaerot.random_configuration(rng))
        tool = state.frame_pose("tool")
        jac = state.point_jacobians(np.array([joint]), tool[:3, 3][None])[0]
        frame = state.frame_jacobian("tool")
        assert np.allclose(jac, frame[:3], atol=1e-12)
        pinocchio = pin.getFrameJacobian(
            kaerot.model, state.data, kaerot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        assert np.allclose(frame, pinocchio, atol=1e-12)
        assert np.allclose(tool, kaerot.fk_base(state.q), atol=1e-12)


def branched_robot() -> dampath.Robot:
    """A base joint carrying two branches of two joints each (a two-fingered hand)."""
    import coal

    model, geometry = pin.Model(), pin.GeometryModel()
    limits = (np.ones(1), np.ones(1), np.array([-2.0]), np.array([2.0]))
    root = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "root", *limits)
    for side, y in (("left", 0.1), ("right", -0.1)):
        parent = root
        for k in range(2):
            offset = pin.SE3(np.eye(3), np.array([0.2, y if k == 0 else 0.0, 0.0]))
            parent = model.addJoint(parent, pin.JointModelRY(), offset, f"{side}{k}", *limits)
            shape = coal.Sphere(0.02)
            geometry.addGeometryObject(
                pin.GeometryObject(f"{side}{k}", parent, 0, pin.SE3.Identity(), shape)
            )
    model.addFrame(pin.Frame("tip", parent, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return dampath.Robot(model, geometry, "tip", name="hand")


def test_joint_jacobians_follow_the_supports_of_a_branched_robot(rng):
    """A branch's Jacobian must not hold the other branch's columns."""
    hand = branched_robot()
    state = TickState(hand)
    data = hand.model.createData()
    for _ in range(5):
        q = hand.random_configuration(rng)
        state.update(q)
        pin.computeJointJacobians(hand.model, data, q)
        for j in range(1, hand.model.njoints):
            reference = pin.getJointJacobian(hand.model, data, j, pin.WORLD)
            assert np.allclose(state.joint_jacobian(j), reference, atol=1e-12)
        pin.forwardKinematics(hand.model, data, q)
        pin.updateFramePlacements(hand.model, data)
        for f in range(1, hand.model.nframes):  # each branch's frames move with it alone
            reference = pin.getFrameJacobian(hand.model, data, f, pin.LOCAL_WORLD_ALIGNED)
            name = hand.model.frames[f].name
            assert np.allclose(state.frame_jacobian(name), reference, atol=1e-12), name
    left, right = hand.model.getJointId("left1"), hand.model.getJointId("right0")
    assert state.support[left, hand.model.joints[right].idx_v] == 0.0


def test_kinematic_hessian_layout_matches_finite_differences(kaerot):
    state = TickState(kaerot)
    joint = kaerot.model.njoints - 1
    q, h = kaerot.neutral() + 0.1, 1e-6
    hessian = state.update(q).kinematic_hessian(joint)
    probe = TickState(kaerot)

    def jac(x):
        return probe.update(x).joint_jacobian(joint)

    for k, e in enumerate(np.eye(kaerot.n)):
        assert np.allclose(hessian[:, :, k], (jac(q + h * e) - jac(q - h * e)) / (2 * h), atol=1e-8)


def test_the_manipulability_kernel_derivatives_are_pinocchio_kinematic_hessians(kaerot, rng):
    """dJ/dq from the joints' axes (S_k x S_i), as the manipulability kernel takes it, is
    Pinocchio's kinematic Hessian, on the KAEROT and on both branches of a hand."""
    from dampath.kernels import reference

    for robot in (kaerot, branched_robot()):
        state = TickState(robot)
        for _ in range(5):
            state.update(robot.random_configuration(rng))
            for joint in range(1, robot.model.njoints):
                mask = state.support[joint]
                got = reference.joint_axis_derivatives(state.J * mask, mask)
                assert np.allclose(got, state.kinematic_hessian(joint), atol=1e-12), joint


def test_update_checks_q_and_carries_the_distances(scene, kaerot):
    plain = TickState(kaerot)
    with pytest.raises(dampath.InputError, match="q must be finite"):
        plain.update(np.full(8, np.nan))
    assert plain.update(kaerot.neutral()).distances is None
    with pytest.raises(RobotModelError, match="frame 'nope'"):
        plain.frame_pose("nope")
    placed = kaerot.placed(scene.base_pose)
    engine = DistanceEngine(placed, scene)
    state = TickState(placed).update(scene.home(8))
    state.distances = engine.measure(state)  # as the solver gives them
    assert set(state.timings) == {"kinematics", "distances"}
    assert np.allclose(state.distances.distance, engine.compute(scene.home(8)).distance, atol=1e-9)
    with pytest.raises(dampath.InputError, match="another robot"):
        engine.measure(plain)


def test_poses_follow_every_pass(kaerot, rng):
    """The state reads the joints' poses through views of Pinocchio's data.oMi: after each
    pass they equal the poses of a separate forward kinematics at the same q."""
    state, data = TickState(kaerot), kaerot.model.createData()
    for _ in range(3):
        q = kaerot.random_configuration(rng)
        state.update(q)
        pin.forwardKinematics(kaerot.model, data, q)
        expected = np.array([m.homogeneous for m in data.oMi])
        assert np.array_equal(state.poses, expected)
