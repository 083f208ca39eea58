"""The tool task: the pose error against SE(3) by construction, and the task's rows."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dampath
from dampath import TickState
from dampath.task import PoseTask, check_target, pose_error

coordinates = st.floats(-2.0, 2.0)
vectors = st.tuples(coordinates, coordinates, coordinates)


def pose(rotation_vector, position) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = pin.exp3(np.array(rotation_vector))
    out[:3, 3] = position
    return out


@settings(max_examples=200, deadline=None)
@given(vectors, vectors, vectors, st.tuples(*[st.floats(-0.9, 0.9)] * 3))
def test_pose_error_recovers_the_world_twist_between_two_poses(rv, p, v, w):
    """target = (exp(w) R, p + v): the error is [v; w], whatever the start pose."""
    start = pose(rv, p)
    target = np.eye(4)
    target[:3, :3] = pin.exp3(np.array(w)) @ start[:3, :3]
    target[:3, 3] = start[:3, 3] + np.array(v)
    assert np.allclose(pose_error(start, target), np.concatenate([v, w]), atol=1e-9)
    assert np.allclose(pose_error(start, start), 0.0, atol=1e-12)


def test_task_rows_are_the_tool_jacobian_and_the_fed_back_twist(kaerot, rng):
    task = PoseTask(kaerot, gain=5.0)
    state = TickState(kaerot)
    for _ in range(5):
        q = kaerot.random_configuration(rng)
        target = kaerot.fk_base(kaerot.random_configuration(rng))
        xdot = rng.normal(size=6)
        J, b = task.rows(state.update(q), xdot, target)
        assert np.allclose(J, kaerot.jacobian_base(q), atol=1e-12)
        assert np.allclose(b, xdot + 5.0 * pose_error(kaerot.fk_base(q), target), atol=1e-12)
        J, b = task.rows(state, xdot, None)
        assert np.array_equal(b, xdot)


@pytest.mark.parametrize(
    ("target", "message"),
    [
        (np.eye(3), r"target must have shape \(4, 4\)"),
        (np.full((4, 4), np.nan), "target must be a finite 4x4 pose"),
        (np.diag([2.0, 2.0, 2.0, 1.0]), "orthonormal"),
        (2 * np.eye(4), "last row"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "determinant"),
        ("pose", "target must hold real numbers, got strings"),
        (np.eye(4, dtype=complex), "target must hold real numbers, got complex"),
    ],
)
def test_bad_targets(target, message):
    with pytest.raises(dampath.InputError, match=message):
        check_target(target)
