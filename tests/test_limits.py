"""Limits and their rows: the paper's ids and names, row stacking, distance rows keyed by their
monitored pair, and a limit written here, outside the package, treated by both methods
exactly as the built-ins."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dampath
from dampath import Rows, StepStatus, TickState, VelocityIK, WorkingSetIK
from dampath.config import IKConfig
from dampath.limits import DistanceLimits, JointLimits

#: Table 2, DH column, typed again: (min, max) of joints 1..7 in deg, the platform in mm.
TABLE_2 = {
    1: (-135.0, 135.0),
    2: (-156.68, 113.32),
    3: (-158.32, 111.68),
    4: (-90.0, 90.0),
    5: (-180.0, 0.0),
    6: (-180.0, 0.0),
    7: (0.0, 180.0),
    8: (0.0, 500.0),
}


class PointAbovePlane:
    """A user's limit: the origin of ``frame`` stays above the plane ``z = height`` (world).

    R = height - z_p <= 0, grad R = -e_z^T J_p, held on the predicted pose with ``gain``."""

    def __init__(self, frame: str, height: float, gain: float = 0.5) -> None:
        self.frame, self.height, self.gain = frame, height, gain
        self.names = (f"{frame}/above_floor",)

    def rows(self, state: TickState, dt: float) -> Rows:
        pose = state.frame_pose(self.frame)
        joint = state.model.frames[state.frame_id(self.frame)].parentJoint
        jac = state.point_jacobians(np.array([joint]), pose[:3, 3][None])[0]
        return Rows.position(self.names, [self.height - pose[2, 3]], -jac[2], self.gain, dt)


def test_joint_limit_rows_have_the_paper_ids_names_and_values(kaerot):
    ik = VelocityIK(kaerot)
    q = kaerot.neutral() + 0.05
    dt, gain = 2e-3, ik.config.joint_limits.gain
    rows = ik.build(q, np.zeros(6), dt).rows
    for i, (lo, hi) in TABLE_2.items():
        scale = 1e-3 if i == 8 else np.pi / 180
        k = kaerot.joint_index(i)
        for side, row_id, value in (
            ("min", 2 * i - 1, lo * scale - q[k]),
            ("max", 2 * i, q[k] - hi * scale),
        ):
            row = rows.index(f"{kaerot.joint_names[k]}/{side}")
            assert rows.ids[row] == row_id
            assert rows.value[row] == pytest.approx(value, abs=1e-12)
            assert rows.h[row] == pytest.approx(-gain * value / dt)
            expected = np.zeros(8)
            expected[k] = -1.0 if side == "min" else 1.0
            assert np.array_equal(rows.G[row], expected)
    assert (
        rows.names[rows.index("joint4/max")] == "joint4/max"
        and rows.ids[rows.index("joint4/max")] == 8
    )
    with pytest.raises(dampath.InputError, match="no row 'joint9/max'"):
        rows.index("joint9/max")


def random_rows(draw, n: int) -> Rows:
    k = draw(st.integers(0, 4))
    value = draw(st.lists(st.floats(-1, 1), min_size=k, max_size=k))
    gradient = np.array(draw(st.lists(st.floats(-1, 1), min_size=k * n, max_size=k * n)))
    names = [f"r{draw(st.integers(0, 10**6))}_{i}" for i in range(k)]
    return Rows.position(names, value, gradient.reshape(k, n), 0.5, 1e-3)


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_stacking_rows_keeps_every_row_in_order(data):
    n = 3
    parts = [random_rows(data.draw, n) for _ in range(data.draw(st.integers(0, 4)))]
    stacked = Rows.stack(parts, n)
    assert len(stacked) == sum(len(p) for p in parts)
    assert stacked.G.shape == (len(stacked), n)
    assert stacked.names == tuple(name for p in parts for name in p.names)
    offset = 0
    for part in parts:
        block = slice(offset, offset + len(part))
        assert np.array_equal(stacked.G[block], part.G)
        assert np.array_equal(stacked.h[block], part.h) and np.array_equal(
            stacked.ids[block], part.ids
        )
        assert np.allclose(part.h, -0.5 * part.value / 1e-3)
        offset += len(part)
    firsts = [17 * (k + 1) for k in range(len(parts))]
    shifted = Rows.stack(parts, n, firsts)
    assert shifted.names == stacked.names and np.array_equal(shifted.G, stacked.G)
    want = [part.ids + first for part, first in zip(parts, firsts, strict=True) if len(part)]
    assert np.array_equal(shifted.ids, np.concatenate(want) if want else np.zeros(0))


def test_velocity_limits_follow_the_joint_limits(kaerot):
    ik = VelocityIK(
        kaerot, None, IKConfig.model_validate({"joint_limits": {"velocity": [0.1] * 8}})
    )
    rows = ik.build(kaerot.neutral(), np.zeros(6), 1e-3).rows
    row = rows.index("joint4/+v")
    n = kaerot.n  # velocity limits follow the 2n joint limits, in joint-number order
    assert rows.ids[row] == 2 * n + 2 * 4 and rows.h[row] == 0.1 and rows.gain[row] == 0.0
    assert rows.ids[rows.index("platform/-v")] == 2 * n + 2 * 8 - 1


def test_distance_rows_are_named_and_numbered_by_their_monitored_pair(scene, kaerot):
    """At the home pose the carriage is 15 mm under the tube sheet: inside d_s."""
    ik = VelocityIK(kaerot, scene)
    names = ik.engine.names
    problem = ik.build(scene.home(8), np.zeros(6), 1e-3)
    rows, report = problem.rows, problem.distances
    row = rows.index("carriage/tube_sheet")
    first = 4 * kaerot.n + 1  # the first id after the joint and velocity limits
    assert rows.ids[row] == first + names.index("carriage/tube_sheet")
    assert rows.value[row] == pytest.approx(0.02 - 0.015, abs=1e-9)
    assert rows.family[row] == "carriage/tube_sheet"
    distance = [k for k in range(len(rows)) if rows.ids[k] >= first]
    assert len(distance) == report.contact_pair.size > 0
    for k in distance:
        pair, _, rank = rows.names[k].partition("~")
        p = names.index(pair)
        assert rows.family[k] == pair
        assert rows.ids[k] == first + p + len(names) * (int(rank or 1) - 1)
    assert list(rows.ids) == sorted(rows.ids)


def test_distance_row_ids_do_not_change_with_the_tiling(tmp_path, scene, kaerot, rng):
    from conftest import write_scene

    def finer(data):
        data["geometry"]["facet_tolerance"] = 0.0015

    fine = dampath.load_scene(write_scene(tmp_path, finer))
    coarse_ik, fine_ik = VelocityIK(kaerot, scene), VelocityIK(kaerot, fine)
    compared = 0
    for _ in range(30):
        q = kaerot.random_configuration(rng)
        a = coarse_ik.build(q, np.zeros(6), 1e-3).rows
        b = fine_ik.build(q, np.zeros(6), 1e-3).rows
        nearest_a = {n: i for n, i in zip(a.names, a.ids.tolist(), strict=True) if "~" not in n}
        nearest_b = {n: i for n, i in zip(b.names, b.ids.tolist(), strict=True) if "~" not in n}
        for name in set(nearest_a) & set(nearest_b):
            assert nearest_a[name] == nearest_b[name]
            compared += 1
    assert compared > 50


def test_distance_limits_need_a_state_with_distances(kaerot):
    with pytest.raises(dampath.InputError, match="needs a state with a distance engine"):
        limit = DistanceLimits(("a/b",), 0.02, 0.5, kaerot.velocity_limits)
        limit.rows(TickState(kaerot).update(kaerot.neutral()), 1e-3)


def binding_ticks(robot, frame: str, count: int, seed: int):
    """(q, xdot, dt, height) of ticks where the free solution moves ``frame`` down fast
    enough that a plane just under it cuts the motion to 30 %."""
    free = VelocityIK(robot)
    state = TickState(robot)
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        q = robot.random_configuration(rng)
        xdot, dt = rng.normal(scale=0.2, size=6), 1e-3
        qdot = free.step(q, xdot, dt).qdot
        state.update(q)
        joint = robot.model.frames[state.frame_id(frame)].parentJoint
        pose = state.frame_pose(frame)
        v_z = (state.point_jacobians(np.array([joint]), pose[:3, 3][None])[0] @ qdot)[2]
        if v_z < -0.01:
            gap = 0.3 * -v_z * dt / 0.5  # the row allows 30 % of the free descent
            found.append((q, xdot, dt, pose[2, 3] - gap))
    return found


def test_a_user_limit_binds_alike_in_both_methods(kaerot):
    """The issue's test: a limit class defined here, passed to both methods on ticks where
    it binds; same qdot, same active set, the row by name in both results."""
    seen = 0
    for q, xdot, dt, height in binding_ticks(kaerot, "link4", 25, seed=3):
        limit = PointAbovePlane("link4", height)
        qp = VelocityIK(kaerot, limits=[limit])
        ws = WorkingSetIK(kaerot, limits=[limit])
        problem = qp.build(q, xdot, dt)
        a, b = qp.solve(problem), ws.solve(problem)
        if a.status is not StepStatus.SOLVED:
            continue
        assert b.status is StepStatus.SOLVED
        assert np.array_equal(np.sort(a.active), np.sort(b.active))
        assert np.allclose(a.qdot, b.qdot, atol=1e-9 * max(1.0, np.abs(a.qdot).max()))
        assert "link4/above_floor" in a.active_names and "link4/above_floor" in b.active_names
        mu_a, mu_b = (
            a.named_multipliers["link4/above_floor"],
            b.named_multipliers["link4/above_floor"],
        )
        assert mu_a > 0 and mu_a == pytest.approx(mu_b, rel=1e-6)
        row = problem.rows.index("link4/above_floor")
        assert problem.rows.ids[row] == 4 * kaerot.n + 1  # the first id after joint, velocity
        assert problem.rows.G[row] @ a.qdot == pytest.approx(problem.rows.h[row], abs=1e-9)
        seen += 1
        # a step along the answer closes half the gap, up to the second-order term of the
        # linear prediction ((dt |qdot|)^2 times a lever of about a metre: under 1e-5 m)
        q_next = q + dt * a.qdot
        z = TickState(kaerot).update(q_next).frame_pose("link4")[2, 3]
        assert (
            z - height
            >= 0.5 * (TickState(kaerot).update(q).frame_pose("link4")[2, 3] - height) - 1e-5
        )
    assert seen >= 10


def test_a_user_limit_in_the_channel_head_comes_after_the_static_rows(scene, kaerot):
    limit = PointAbovePlane("link4", -1.5)
    ik = VelocityIK(kaerot, scene, limits=[limit])
    rows = ik.build(scene.home(8), np.zeros(6), 1e-3).rows
    first = 4 * kaerot.n + 1  # after the joint and velocity limits
    assert rows.ids[rows.index("link4/above_floor")] == first
    pair = ik.engine.names.index("carriage/tube_sheet")
    assert rows.ids[rows.index("carriage/tube_sheet")] == first + 1 + pair


class Twin:
    names = ("joint4/max",)

    def rows(self, state, dt):
        raise AssertionError("never called: refused at construction")


class BadShapes:
    names = ("bad/row",)

    def rows(self, state, dt):
        return Rows.position(self.names, [0.0, 1.0], np.zeros((2, 8)), 0.5, dt)


def test_limits_that_break_the_protocol_are_named_in_the_error(kaerot):
    with pytest.raises(dampath.InputError, match=r"limits\[0\] .* needs names and rows"):
        VelocityIK(kaerot, limits=[object()])
    with pytest.raises(dampath.InputError, match=r"repeated: \['joint4/max'\]"):
        VelocityIK(kaerot, limits=[Twin()])
    ik = VelocityIK(kaerot, limits=[BadShapes()])
    with pytest.raises(dampath.InputError, match="BadShapes.rows"):
        ik.step(kaerot.neutral(), np.zeros(6), 1e-3)


def test_joint_limits_alone_have_no_names_beyond_the_robot(kaerot):
    limits = JointLimits(kaerot, 0.5)
    assert len(limits.names) == 16 and limits.names[:2] == ("joint1/min", "joint1/max")
    assert limits.names[-2:] == ("platform/min", "platform/max")


def test_distance_row_names_follow_the_pair_and_the_rank():
    """Local id p + (r - 1) P names the r-th contact of monitored pair p (of P)."""
    limit = DistanceLimits(("link3/bowl", "link5/manway"), 0.02, 0.5, np.ones(8))
    names = [limit.row_name(k) for k in (5, 0, 1, 2, 3, 4)]  # out of order: grown on demand
    assert names == [
        "link5/manway~3",
        "link3/bowl",
        "link5/manway",
        "link3/bowl~2",
        "link5/manway~2",
        "link3/bowl~3",
    ]


def test_a_joint_limit_margin_moves_the_rows_inside_and_brings_a_joint_back_out(kaerot):
    """With margin_rad 2 deg and margin_m 5 mm, every upper row of eq. (16) stands that far
    inside Table 2's limits (its value R = q - (hi - margin)); joint 4, 1 deg under its
    limit and so inside the margin, is moved back out at the recovery speed, its row
    active; without the margin its row is not active (the objective alone moves it). A margin that
    leaves a joint no range is refused, naming the field and the joint."""
    margin, dt = np.radians(2.0), 2e-3

    def with_margin(rad: float, m: float) -> IKConfig:
        joints = IKConfig().joint_limits.model_copy(update={"margin_rad": rad, "margin_m": m})
        return IKConfig().model_copy(update={"joint_limits": joints})

    q = kaerot.neutral().copy()
    k = kaerot.joint_index(4)
    q[k] = np.radians(90.0 - 1.0)
    moved = {}
    for rad, m in ((margin, 0.005), (0.0, 0.0)):
        ik = VelocityIK(kaerot, config=with_margin(rad, m))
        still = ik.fk(q)
        rows = ik.build(q, np.zeros(6), dt, still).rows
        for i, (_, hi) in TABLE_2.items():
            j = kaerot.joint_index(i)
            limit = hi * 1e-3 - m if i == 8 else np.radians(hi) - rad
            assert rows.value[rows.index(f"{kaerot.joint_names[j]}/max")] == pytest.approx(
                q[j] - limit, abs=1e-12
            )
        result = ik.step(q, np.zeros(6), dt, still)
        moved[rad] = result.qdot[k], result.status, "joint4/max" in result.active_names
    assert moved[0.0][1] is StepStatus.SOLVED and not moved[0.0][2]  # the row not active
    # back out at the recovery speed (0.5 of 1.5 rad/s), the task relaxed where the other
    # joints cannot hold the tool that fast; not "recovering": the hard limit is not passed
    assert moved[margin][0] == pytest.approx(-0.75, abs=1e-6) and moved[margin][2]
    assert moved[margin][1] in (StepStatus.SOLVED, StepStatus.TASK_RELAXED)
    from conftest import probe_robot

    probe = probe_robot(np.zeros(3), 0.01)  # a prismatic joint of +-1 mm
    with pytest.raises(dampath.ConfigError, match=r"field 'joint_limits.margin_m' 0.001: .*probe"):
        VelocityIK(probe, config=with_margin(0.0, 0.001))
