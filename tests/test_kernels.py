"""The native kernels equal their numpy reference (the specification) on random inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dampath import kernels
from dampath.kernels import reference

pytestmark = pytest.mark.skipif(
    not kernels.NATIVE, reason="the native kernels are not built (numpy reference in use)"
)
native = kernels.implementation
seeds = st.integers(0, 2**32 - 1)


def rotations(rng, count):
    q, _ = np.linalg.qr(rng.normal(size=(count, 3, 3)))
    return np.ascontiguousarray(q * np.sign(np.linalg.det(q))[:, None, None])


def spatial(rng, n=8, joints=9):
    J = np.asfortranarray(rng.normal(size=(6, n)))  # Pinocchio's data.J is column-major
    support = np.tril(np.ones((joints, n)), k=-1)  # joint j moved by dofs 0..j-1
    return J, support


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 12))
def test_point_rows(seed, k):
    rng = np.random.default_rng(seed)
    J, support = spatial(rng)
    joints = rng.integers(0, 9, size=k)
    points, dirs = rng.normal(size=(k, 3)), rng.normal(size=(k, 3))
    a = native.point_rows(J, support, joints, points, dirs)
    assert np.allclose(a, reference.point_rows(J, support, joints, points, dirs), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 12))
def test_pair_rows(seed, k):
    rng = np.random.default_rng(seed)
    J, support = spatial(rng)
    body, other = rng.integers(0, 9, size=k + 3), rng.integers(0, 9, size=k + 3)  # tables
    pairs = rng.permutation(k + 3)[:k]
    a_points, b_points, dirs = (rng.normal(size=(k, 3)) for _ in range(3))
    args = (J, support, body, other, pairs, a_points, b_points, dirs)
    assert np.allclose(native.pair_rows(*args), reference.pair_rows(*args), atol=1e-12)
    body, other = body[pairs], other[pairs]
    # against the definition: the other side's point rows minus the body's
    expected = native.point_rows(J, support, other, b_points, dirs) - native.point_rows(
        J, support, body, a_points, dirs
    )
    assert np.allclose(native.pair_rows(*args), expected, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(seeds)
def test_manipulability(seed):
    rng = np.random.default_rng(seed)
    J, support = spatial(rng)
    mask = support[8].copy()  # up to two dofs off the tool's chain; six stay (rank 6)
    mask[rng.choice(8, size=int(rng.integers(0, 3)), replace=False)] = 0.0
    value, grad = native.manipulability(J, mask, 2.0, 1e-6)
    expected_value, expected_grad = reference.manipulability(J, mask, 2.0, 1e-6)
    jac = J * mask  # the two agree to rounding times the conditioning of J J^T
    tolerance = 1e-15 * np.linalg.cond(jac @ jac.T + 1e-6 * np.eye(6))
    assert value == pytest.approx(expected_value, rel=max(1e-12, tolerance))
    scale = np.abs(expected_grad).max()
    assert np.allclose(grad, expected_grad, rtol=0, atol=max(1e-12, tolerance) * scale)


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(1, 4))
def test_potential(seed, count):
    rng = np.random.default_rng(seed)
    J, support = spatial(rng)
    poses = np.tile(np.eye(4), (9, 1, 1))
    poses[:, :3, :3], poses[:, :3, 3] = rotations(rng, 9), rng.normal(size=(9, 3))
    joints = rng.integers(1, 9, size=2 * count)
    local = np.hstack([rng.normal(size=(2 * count, 3)), np.ones((2 * count, 1))])
    a = native.potential(poses, joints, local, J, support, count, 1e-4)
    b = reference.potential(poses, joints, local, J, support, count, 1e-4)
    assert a[0] == pytest.approx(b[0], rel=1e-12) and np.allclose(a[1], b[1], rtol=1e-10)


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(1, 12))
def test_displacement_and_due(seed, groups):
    rng = np.random.default_rng(seed)
    bodies, sides = 5, groups + 3
    R, t = rotations(rng, bodies), rng.normal(size=(bodies, 3))
    body, group = rng.integers(0, bodies, size=sides), rng.integers(0, groups, size=sides)
    R_ref, t_ref = rotations(rng, sides), rng.normal(size=(sides, 3))
    t_ref[0] = np.nan  # a side never looked at
    extent = rng.uniform(0.0, 1.0, size=sides)
    a = native.displacement(R, t, body, group, R_ref, t_ref, extent, groups)
    b = reference.displacement(R, t, body, group, R_ref, t_ref, extent, groups)
    assert np.allclose(a, b, equal_nan=True, atol=1e-12)
    near = rng.random(groups) < 0.5
    lower, has = rng.uniform(0.0, 0.3, size=groups), rng.random(groups) < 0.8
    due = native.due(a, near, lower, has, 0.02, 0.1)
    assert np.array_equal(due, reference.due(b, near, lower, has, 0.02, 0.1))
    assert set(due.tolist()) <= set(np.flatnonzero(has).tolist())
    assert set(np.flatnonzero(np.isnan(a) & has).tolist()) <= set(due.tolist())


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.floats(-1.0, 1.0)), max_size=30))
def test_group_minima_contacts_and_ranks(entries):
    group = np.array([g for g, _ in entries], dtype=np.int64)
    values = np.array([v for _, v in entries], dtype=float)
    d_min = native.group_minima(group, values, 5)
    assert np.array_equal(d_min, reference.group_minima(group, values, 5))
    for detection, band in ((2.0, 9.0), (0.3, 0.2)):  # every entry a contact; some of them
        found = native.contacts(group, values, d_min, detection, band)
        expected = reference.contacts(group, values, d_min, detection, band)
        assert all(np.array_equal(a, b) for a, b in zip(found, expected, strict=True))
    assert np.array_equal(found[0], np.flatnonzero((values < 0.3) & (values <= d_min[group] + 0.2)))
    measured = np.arange(group.size, dtype=np.int64)  # the summary of the same entries
    lower, delta = np.linspace(0.5, 1.0, 5), np.full(5, 0.1)
    has, reach = np.array([True, True, True, True, False]), np.full(5, 3.0)
    got = native.summary(measured, values, group, lower, delta, has, reach, 0.3, 0.2)
    want = reference.summary(measured, values, group, lower, delta, has, reach, 0.3, 0.2)
    assert all(np.array_equal(a, b) for a, b in zip(got, want, strict=True))
    assert np.array_equal(got[1], d_min) and np.array_equal(got[7], found[1])  # the ranks
    chosen = found[0]  # the contacts' pairs (measured is 0..k-1), distances, groups
    assert all(map(np.array_equal, got[4:7], (chosen, values[chosen], group[chosen])))
    assert np.array_equal(
        got[2], np.where(has, np.where(np.isfinite(d_min), d_min, lower - delta), 3.0)
    )
    for g in set(group.tolist()):  # and the ranks are those of a sort
        members = np.flatnonzero(group == g)
        order = members[np.lexsort((members, values[members]))]
        assert reference.ranks(group, values)[order].tolist() == list(range(1, members.size + 1))


def test_the_lookout_as_the_reference_on_the_channel_head(engine, rng):
    """The looks at due pairs and the settling of candidates, native against reference, on
    the real engine's arrays: the same pairs to measure, the same candidates, the same
    records of the looks (bounds, flags, poses), at random configurations in turn."""
    count = len(engine.names)
    has = engine._start < engine._stop
    looks = engine.coherence
    made = []
    for m in (native, reference):
        coherence = tuple(
            a.copy() for a in (looks.second, looks.side_body, looks.rotation, looks.translation)
        ) + (np.full(count, -np.inf), np.zeros(count, bool))
        records = m.Records(
            engine.pairs.body,
            engine.pairs.is_self,
            engine.pairs.group,
            np.full(engine.n_bodies, 0.3),
            count,
        )
        args = (engine._start, engine._stop, engine._is_self_group, engine.broad.arrays())
        lookout = m.Lookout(*args, coherence, records, 0.005, 0.02, 0.1, True)
        made.append((lookout, coherence, records))
    state = __import__("dampath").TickState(engine.robot)
    for _ in range(8):
        state.update(engine.robot.random_configuration(rng))
        poses = state.poses[engine._body_joint] @ engine._body_local
        placed = (poses[:, :3, :3], poses[:, :3, 3])
        due = np.flatnonzero(has & (rng.random(count) < 0.6))
        steady = np.flatnonzero(rng.random(len(engine.pairs.group)) < 0.01)
        found = [lookout.look(due, *placed, steady) for lookout, _, _ in made]
        assert np.array_equal(*found)
        measured = found[0]
        values = rng.uniform(0.0, 0.3, size=measured.size)
        group = engine.pairs.group[measured]
        d_min = reference.group_minima(group, values, count)
        settled = []
        for lookout, _, records in made:
            records.record(measured, values, *placed)  # as the engine does after measuring
            settled.append(lookout.settle(due, measured, values, group, d_min, *placed))
        assert np.array_equal(*settled)
        assert np.array_equal(made[0][0].candidates, made[1][0].candidates)
        for a, b in zip(made[0][1], made[1][1], strict=True):  # bounds to rounding
            assert np.allclose(a, b, rtol=0, atol=1e-12, equal_nan=True)


def test_the_native_lookout_and_records_refuse_arrays_that_do_not_fit(engine):
    """Their loops read by index: arrays that do not fit are refused when they are made."""
    count, looks = len(engine.names), engine.coherence
    records = native.Records(
        engine.pairs.body, engine.pairs.is_self, engine.pairs.group, np.ones(engine.n_bodies), count
    )
    coherence = [looks.second, looks.side_body, looks.rotation, looks.translation, looks.lower]
    args = (engine._start, engine._stop, engine._is_self_group, engine.broad.arrays())
    rest = (records, 0.005, 0.02, 0.1, True)
    native.Lookout(*args, (*coherence, looks.near.copy()), *rest)  # these fit
    with pytest.raises(ValueError, match="coherence's arrays do not fit"):
        native.Lookout(*args, (*coherence, np.zeros(count - 1, bool)), *rest)
    with pytest.raises(ValueError, match="body outside extent"):
        native.Records(
            engine.pairs.body, engine.pairs.is_self, engine.pairs.group, np.ones(2), count
        )


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(1, 40))
def test_records_skip_the_same_pairs(seed, count):
    """Records.skip and record, native against reference: random pairs of 9 bodies in 4
    groups (some of them self pairs), recorded at one pose, asked at another."""
    rng = np.random.default_rng(seed)
    body, group = rng.integers(0, 9, size=count), np.sort(rng.integers(0, 4, size=count))
    is_self, extent = rng.random(count) < 0.2, rng.uniform(0.0, 0.5, size=9)
    made = [m.Records(body, is_self, group, extent, 4) for m in (native, reference)]
    poses = [(rotations(rng, 9), rng.normal(scale=0.01, size=(9, 3))) for _ in range(2)]
    measured = np.flatnonzero(rng.random(count) < 0.8)  # the others have no record
    values = rng.uniform(0.0, 0.1, size=measured.size)
    candidates = np.flatnonzero(rng.random(count) < 0.9)
    found = []
    for records in made:
        records.record(measured, values, *poses[0])
        found.append(records.skip(candidates, *poses[1], 0.005))
    assert np.array_equal(*found)
    kept = np.zeros(count, dtype=bool)
    kept[found[0]] = True
    assert np.array_equal(found[0], np.sort(found[0]))  # in the candidates' order
    assert not kept[np.setdiff1d(np.arange(count), candidates)].any()
    assert kept[candidates[np.isin(candidates, measured, invert=True)]].all()  # no record
    assert kept[candidates[is_self[candidates]]].all()


@settings(max_examples=100, deadline=None)
@given(seeds, st.integers(0, 10), st.sampled_from([0.0, 1e-9, 1e-3, 1.0, np.nan, np.inf]))
def test_misses_as_the_reference(seed, k, push):
    """An answer near the boundary of random rows, pushed out by ``push``: native and
    reference say alike whether it misses (NaN, inf and over-fast answers included)."""
    rng = np.random.default_rng(seed)
    n = 8
    x = rng.normal(size=n)
    G, A = rng.normal(size=(k, n)), rng.normal(size=(6, n))
    h, b = G @ x + rng.uniform(0, 1e-3, size=k), A @ x
    x[rng.integers(n)] += push
    for speed in (1e4, 0.5):
        args = (G, h, A, b, x, 1e-9, speed)
        assert native.misses(*args) == reference.misses(*args)
    if push != 1e-9:  # at the tolerance itself either answer is right
        assert native.misses(G, h, A, b, x, 1e-9, 1e4) == (push != 0.0)


@settings(max_examples=100, deadline=None)
@given(seeds, st.sampled_from(["good", "nan", "inf", "far", "row", "skew", "mirror"]))
def test_pose_fault_as_the_reference(seed, fault):
    """A rigid pose, spoilt one way or not at all: native and reference find the same
    fault, and the one expected."""
    rng = np.random.default_rng(seed)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotations(rng, 1)[0], rng.uniform(-999, 999, size=3)
    i, j = rng.integers(3), rng.integers(3)
    if fault in ("nan", "inf"):
        pose[rng.integers(4), rng.integers(4)] = np.nan if fault == "nan" else -np.inf
    elif fault == "far":
        pose[i, 3] = 1000.5
    elif fault == "row":
        pose[3, j] = 1e-12
    elif fault == "skew":
        pose[i, j] += 1e-5
    elif fault == "mirror":
        pose[:3, j] *= -1.0
    expected = {"good": 0, "nan": 1, "inf": 1, "far": 2, "row": 2, "skew": 3, "mirror": 3}
    found = native.pose_fault(pose, 1000.0, 1e-6)
    assert found == reference.pose_fault(pose, 1000.0, 1e-6) == expected[fault]


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 30))
def test_pair_distances_as_the_reference(seed, count):
    """Measured pairs (finite minimum), bounded ones (+inf) and pairs with no collision
    pair: native and reference give the same distances and the same exact flags."""
    rng = np.random.default_rng(seed)
    d_min = np.where(rng.random(count) < 0.5, rng.uniform(-0.01, 0.3, count), np.inf)
    lower, delta = rng.uniform(0.0, 1.0, count), rng.uniform(0.0, 0.1, count)
    has, reach = rng.random(count) < 0.8, rng.uniform(0.5, 2.0, count)
    a = native.pair_distances(d_min, lower, delta, has, reach)
    b = reference.pair_distances(d_min, lower, delta, has, reach)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert np.array_equal(a[1], np.isfinite(d_min) & has)


@settings(max_examples=50, deadline=None)
@given(
    seeds,
    st.integers(0, 6),
    st.sampled_from([None, "c", "G", "h"]),
    st.sampled_from([np.nan, np.inf]),
)
def test_finite_as_the_reference(seed, k, where, bad):
    """A problem's c, G and h, one entry spoilt (or none): native and reference agree."""
    rng = np.random.default_rng(seed)
    c, G, h = rng.normal(size=8), rng.normal(size=(k, 8)), rng.normal(size=k)
    spoilt = {"c": c, "G": G, "h": h}.get(where)
    if spoilt is not None and spoilt.size:
        spoilt.flat[rng.integers(spoilt.size)] = bad
    expected = not (spoilt is not None and spoilt.size)
    assert native.finite(c, G, h) == reference.finite(c, G, h) == expected


@settings(max_examples=100, deadline=None)
@given(seeds, st.integers(0, 8), st.sampled_from([None, np.nan, np.inf, -np.inf, 2.0, -2.0]))
def test_bounded_as_the_reference(seed, k, bad):
    """A vector within +-1, one entry spoilt (or none): native and reference agree, for a
    finite bound and for none (inf is refused even then)."""
    x = np.random.default_rng(seed).uniform(-1.0, 1.0, size=k)
    if bad is not None and k:
        x[k // 2] = bad
    spoilt = bad is not None and k > 0
    for bound in (1.5, np.inf):
        expected = not spoilt or (bound == np.inf and np.isfinite(bad))
        assert native.bounded(x, bound) == reference.bounded(x, bound) == expected


@settings(max_examples=100, deadline=None)
@given(seeds, st.integers(0, 12), st.integers(0, 6))
def test_daqp_rows_as_the_reference(seed, k, m):
    """Random rows, equalities and a sorted set of previously active ids: native and
    reference give DAQP the same rows, bounds and senses; the senses mark exactly the
    previous ids."""
    rng = np.random.default_rng(seed)
    G, A = rng.normal(size=(k, 8)), np.asfortranarray(rng.normal(size=(m, 8)))
    h, b = rng.normal(size=k), rng.normal(size=m)
    ids = np.sort(rng.choice(100, size=k, replace=False)).astype(np.int64)
    previous = np.sort(rng.choice(100, size=rng.integers(0, 20), replace=False)).astype(np.int64)
    got, want = (
        native.daqp_rows(G, h, A, b, ids, previous),
        reference.daqp_rows(G, h, A, b, ids, previous),
    )
    for a, w in zip(got, want, strict=True):
        assert a.dtype == w.dtype and np.array_equal(a, w)
    assert set(ids[got[3][:k] == 1].tolist()) == set(ids.tolist()) & set(previous.tolist())
    assert np.array_equal(got[3][k:], np.full(m, 5)) and np.array_equal(got[2][k:], b)


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 12))
def test_body_poses_as_the_reference(seed, count):
    """Bodies placed on random joints of 9: native and reference give the same world poses
    (to rounding: numpy's matrix product sums in its own order)."""
    rng = np.random.default_rng(seed)
    joints = np.tile(np.eye(4), (9, 1, 1))
    joints[:, :3, :3], joints[:, :3, 3] = rotations(rng, 9), rng.normal(size=(9, 3))
    local = np.tile(np.eye(4), (count, 1, 1))
    local[:, :3, :3], local[:, :3, 3] = rotations(rng, count), rng.normal(size=(count, 3))
    body_joint = rng.integers(0, 9, size=count)
    got = native.body_poses(joints, body_joint, local)
    assert got.shape == (count, 4, 4) and got.flags.c_contiguous
    assert np.allclose(got, reference.body_poses(joints, body_joint, local), rtol=0, atol=1e-14)


@settings(max_examples=100, deadline=None)
@given(seeds, st.integers(0, 20))
def test_distance_rows_as_the_reference(seed, k):
    """Contacts of 6 monitored pairs, ranks 1..3 (ties of local ids included): native and
    reference give the same dampers in the same (stable) order of local ids."""
    rng = np.random.default_rng(seed)
    group, rank = rng.integers(0, 6, size=k), rng.integers(1, 4, size=k)
    distance, rows = rng.uniform(-0.01, 0.1, size=k), rng.normal(size=(k, 8))
    velocity = rng.uniform(0.1, 2.0, size=8)
    got = native.distance_rows(group, rank, distance, rows, 6, 0.02, 0.5, 1e-3, velocity, 0.5)
    want = reference.distance_rows(group, rank, distance, rows, 6, 0.02, 0.5, 1e-3, velocity, 0.5)
    for index in (0, 1, 3, 4):  # ids, G, R, gains: exactly
        assert np.array_equal(got[index], want[index])
    assert np.allclose(got[2], want[2], rtol=1e-14, atol=1e-15)  # h: a sum in either order
    assert np.array_equal(got[0], np.sort(group + 6 * (rank - 1)))
    # h is -gain R / dt, but never asks a contact away faster than half of what the joints'
    # limits could take it (the recovery from inside the safety distance)
    reach = np.abs(got[1]) @ velocity
    assert np.all(got[2] >= -0.5 * reach * (1 + 1e-12))
    plain = (-0.5 / 1e-3) * got[3]
    assert np.allclose(got[2], np.maximum(plain, -0.5 * reach), rtol=1e-12, atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 12), st.floats(-1.0, 1.0))
def test_above_and_residual_norm_as_the_reference(seed, k, threshold):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, size=k)
    assert np.array_equal(native.above(x, threshold), reference.above(x, threshold))
    assert np.array_equal(native.above(x, threshold), np.flatnonzero(x > threshold))
    A, y, b = rng.normal(size=(k, 5)), rng.normal(size=5), rng.normal(size=k)
    norm = native.residual_norm(A, y, b)
    assert norm == pytest.approx(reference.residual_norm(A, y, b), rel=1e-12, abs=1e-15)
    assert norm == pytest.approx(float(np.linalg.norm(A @ y - b)), rel=1e-12, abs=1e-15)


@settings(max_examples=50, deadline=None)
@given(seeds)
def test_frame_jacobian_as_the_reference(seed):
    rng = np.random.default_rng(seed)
    J, support = spatial(rng)
    point = rng.normal(size=3)
    got = native.frame_jacobian(J, support[5], point)
    assert np.allclose(got, reference.frame_jacobian(J, support[5], point), rtol=0, atol=1e-14)
    rows = native.point_rows(J, support, np.full(3, 5), np.tile(point, (3, 1)), np.eye(3))
    assert np.allclose(got[:3], rows, rtol=0, atol=1e-14)  # the point's rows, along the axes


@settings(max_examples=50, deadline=None)
@given(seeds, st.lists(st.integers(0, 5), max_size=4))
def test_stack_rows_as_the_reference(seed, sizes):
    rng = np.random.default_rng(seed)
    from dampath.limits import Rows

    parts = [
        Rows.position(
            [f"r{i}" for i in range(k)], rng.normal(size=k), rng.normal(size=(k, 8)), 0.5, 1e-3
        )
        for k in sizes
    ]
    shifts = [int(s) for s in rng.integers(0, 100, size=len(sizes))]
    if parts and sum(sizes):
        got, want = native.stack_rows(parts, shifts), reference.stack_rows(parts, shifts)
        assert all(
            a.dtype == b.dtype and np.array_equal(a, b) for a, b in zip(got, want, strict=True)
        )


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(1, 10))
def test_pairs_of_and_looked_as_the_reference(seed, groups):
    """The collision pairs of random groups (the reference's, against their definition),
    and a look recorded at random pairs (some of two bodies): native and reference write
    the same poses, bounds and flags."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(0, 4, size=groups)
    stops = np.cumsum(sizes).astype(np.int64)
    starts = (stops - sizes).astype(np.int64)
    chosen = np.sort(rng.choice(groups, size=rng.integers(0, groups + 1), replace=False))
    got = reference.pairs_of(starts, stops, chosen)
    assert got.tolist() == [c for g in chosen.tolist() for c in range(starts[g], stops[g])]
    second = np.where(rng.random(groups) < 0.3, groups + np.arange(groups), -1)
    side_body = rng.integers(0, 5, size=2 * groups)
    R, t = rotations(rng, 5), rng.normal(size=(5, 3))
    lower, near = rng.normal(size=chosen.size), rng.random(chosen.size) < 0.5
    written = []
    for kernel in (native.looked, reference.looked):
        refs = (np.zeros((2 * groups, 3, 3)), np.zeros((2 * groups, 3)))
        flags = (np.zeros(groups), np.zeros(groups, dtype=bool))
        kernel(chosen, lower, near, second, side_body, R, t, *refs, *flags)
        written.append((*refs, *flags))
    assert all(np.array_equal(a, b) for a, b in zip(*written, strict=True))


def rotation_about(axis, angle):
    """Rodrigues' rotation by ``angle`` (rad) about the unit ``axis``: an independent R."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


# angles over the whole range and at both of log3's seams: near 0 (its Taylor series) and
# near pi (its axis from the diagonal)
angles = st.one_of(
    st.floats(0.0, np.pi),
    st.floats(0.0, 1e-4),
    st.floats(np.pi - 1e-2, np.pi),
)


@settings(max_examples=200, deadline=None)
@given(seeds, angles)
def test_log3_as_pinocchio(seed, angle):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    R = np.asfortranarray(rotation_about(axis, angle))  # any layout
    got = native.log3(R)
    # the same formulas as Pinocchio's; near pi they amplify rounding by about
    # 1 / (pi - angle)^2 (acos and theta / sin theta), so the two agree to that
    tolerance = max(1e-14, min(1e-9, 3e-14 / max(np.pi - angle, 1e-9) ** 2))
    assert np.allclose(got, reference.log3(R), rtol=0, atol=tolerance)
    if angle < np.pi - 1e-6:  # away from pi the rotation vector is unique: axis * angle
        assert np.allclose(got, axis * angle, rtol=0, atol=1e-9)
    else:  # at pi, +axis and -axis are the same rotation
        assert min(np.abs(got - axis * angle).max(), np.abs(got + axis * angle).max()) < 1e-6


def target_near(rng, pose, angle):
    """A 4x4 target (column-major: any layout) turned by ``angle`` (rad) from ``pose``."""
    axis = rng.normal(size=3)
    target = np.asfortranarray(np.eye(4))
    target[:3, :3] = rotation_about(axis / np.linalg.norm(axis), angle) @ pose[:3, :3]
    target[:3, 3] = rng.normal(size=3)
    return target


@settings(max_examples=50, deadline=None)
@given(seeds, st.booleans(), st.floats(0.0, 3.0))
def test_pose_error_and_pose_task_as_the_reference(seed, with_target, angle):
    """Away from log3's seam at pi (turns of at most 3 rad), to rounding."""
    rng = np.random.default_rng(seed)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotations(rng, 1)[0], rng.normal(size=3)
    target = target_near(rng, pose, angle)
    error = native.pose_error(pose, target)
    assert np.allclose(error, reference.pose_error(pose, target), rtol=0, atol=1e-12)
    J, support = spatial(rng)
    poses = np.tile(np.eye(4), (9, 1, 1))
    poses[:, :3, :3], poses[:, :3, 3] = rotations(rng, 9), rng.normal(size=(9, 3))
    frame = poses[5] @ pose  # the task's frame, at pose on joint 5
    target = target_near(rng, frame, angle)
    xdot, gain = rng.normal(size=6), float(rng.uniform(0.0, 10.0))
    goal = target if with_target else None
    args = (poses, 5, pose, J, support, xdot, gain, goal)
    (jac_a, b_a, *far_a), (jac_b, b_b, *far_b) = (
        native.pose_task(*args),
        reference.pose_task(*args),
    )
    assert np.allclose(jac_a, jac_b, rtol=0, atol=1e-13)
    assert np.allclose(b_a, b_b, rtol=0, atol=1e-11)
    expected = xdot + gain * reference.pose_error(frame, target) if with_target else xdot
    assert np.allclose(b_a, expected, rtol=0, atol=1e-11)  # b from its definition
    error = reference.pose_error(frame, target) if with_target else np.zeros(6)
    norms = [np.linalg.norm(error[:3]), np.linalg.norm(error[3:])]  # how far the target is
    assert np.allclose(far_a, norms, rtol=0, atol=1e-12)
    assert np.allclose(far_b, norms, rtol=0, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seeds, st.integers(0, 6))
def test_homogeneous_as_the_reference(seed, k):
    rng = np.random.default_rng(seed)
    R = [np.asfortranarray(r) for r in rotations(rng, k)]  # Eigen's column-major views
    t = list(rng.normal(size=(k, 3)))
    assert np.array_equal(native.homogeneous(R, t), reference.homogeneous(R, t))


@settings(max_examples=100, deadline=None)
@given(seeds, st.integers(0, 4), st.sampled_from(["random", "dependent", "nearly", "nan"]))
def test_equality_as_the_reference(seed, w, case):
    """Random KKT systems of 8 joints, the task and w working rows; rows made dependent,
    nearly dependent (a sine of 1e-9, beyond MIN_SINGULAR) or not finite: native and
    reference agree on rank deficiency and, where solved, on x and nu."""
    rng = np.random.default_rng(seed)
    n, m = 8, 3
    M = np.diag(rng.uniform(0.5, 2.0, size=n))
    J, G = rng.normal(size=(m, n)), rng.normal(size=(w, n))
    if w and case == "dependent":
        G[-1] = J[0] - 2.0 * J[1]
    if w and case == "nearly":
        G[-1] = J[0] + 1e-9 * rng.normal(size=n)
    if case == "nan":
        J[0, 0] = np.nan
    c, b, h, grad = rng.normal(size=n), rng.normal(size=m), rng.normal(size=w), rng.normal(size=n)
    got = native.equality(M, J, G, c, b, h, grad, 1e-6)
    want = reference.equality(M, J, G, c, b, h, grad, 1e-6)
    assert (got is None) == (want is None)
    if case == "random" or (case != "nan" and not w):
        assert got is not None
    if got is not None:
        assert np.allclose(got[0], want[0], rtol=1e-10, atol=1e-12)
        assert np.allclose(got[1], want[1], rtol=1e-10, atol=1e-12)
        J_ew = np.vstack([J, G])  # and the answer is that of the KKT system
        assert np.allclose(J_ew @ got[0], np.concatenate([b, h]), atol=1e-10)
        assert np.allclose(M @ got[0] + c + J_ew.T @ got[1][:, 0], 0.0, atol=1e-10)


def test_equality_beyond_the_native_size_is_the_references():
    rng = np.random.default_rng(3)
    n, m, w = 40, 6, 20  # 66 > MAX_KKT
    M, J, G = np.eye(n), rng.normal(size=(m, n)), rng.normal(size=(w, n))
    args = (M, J, G, rng.normal(size=n), rng.normal(size=m), rng.normal(size=w), np.zeros(n))
    got, want = native.equality(*args, 1e-6), reference.equality(*args, 1e-6)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


@settings(max_examples=100, deadline=None)
@given(seeds, st.integers(0, 15))
def test_violations_as_the_reference(seed, k):
    rng = np.random.default_rng(seed)
    G, x = rng.normal(size=(k, 8)), rng.normal(size=8)
    h = G @ x + rng.normal(scale=0.5, size=k)
    skip = np.sort(rng.choice(k, size=rng.integers(0, k + 1), replace=False)).astype(np.int64)
    got = native.violations(G, h, x, skip)
    assert np.array_equal(got, reference.violations(G, h, x, skip))
    excess = G @ x - h
    assert set(got.tolist()) == set(np.flatnonzero(excess > 1e-9 * (1 + np.abs(h))).tolist()) - set(
        skip.tolist()
    )
    assert np.all(np.diff(excess[got]) <= 0.0)


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 12), st.booleans())
def test_daqp_from_c_is_daqp_solve(seed, k, warm):
    """Random QPs (8 variables, k inequalities, 3 equalities, a working set to start from
    or not), some infeasible: DAQP reached from C gives daqp.solve's exit flag and, when
    solved, its x and multipliers, to the bit."""
    if not native.daqp_bound():
        pytest.skip("the installed daqp is not a version whose C structs are verified")
    rng = np.random.default_rng(seed)
    n, m = 8, 3
    H = np.diag(rng.uniform(0.5, 2.0, size=n))
    G, A = rng.normal(size=(k, n)), rng.normal(size=(m, n))
    h, b, f = rng.uniform(-0.1, 1.0, size=k), rng.normal(size=m), rng.normal(size=n)
    ids = np.arange(k, dtype=np.int64)
    previous = ids[rng.random(k) < 0.3] if warm else ids[:0]
    arrays = reference.daqp_rows(G, h, A, b, ids, previous)
    got = native.daqp_solve(H, f, *arrays, 1e-10)
    want = reference.daqp_solve(H, f, *arrays, 1e-10)
    assert got[2] == want[2]
    if got[2] >= 1:  # solved (else DAQP leaves its answer unset)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


@settings(max_examples=50, deadline=None)
@given(seeds, st.integers(0, 10))
def test_bound_rows_as_the_reference(seed, k):
    rng = np.random.default_rng(seed)
    q, index = rng.normal(size=8), rng.integers(0, 8, size=k)
    sign, bound = rng.choice([-1.0, 1.0], size=k), rng.normal(size=k)
    floor = np.where(rng.random(k) < 0.5, -np.inf, -rng.uniform(0.0, 300.0, size=k))
    got, want = (
        native.bound_rows(q, index, sign, bound, -500.0, floor),
        reference.bound_rows(q, index, sign, bound, -500.0, floor),
    )
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert np.all(got[0] >= floor)


# -- the service's wire ------------------------------------------------------------------------

layouts = st.sampled_from(["c", "fortran", "strided", "int32", "big-endian"])


def _laid_out(values: np.ndarray, layout: str) -> np.ndarray:
    """``values`` (2-d) as an array of another layout, the same numbers."""
    if layout == "fortran":
        return np.asfortranarray(values)
    if layout == "strided":
        wide = np.zeros((values.shape[0], 2 * values.shape[1]))
        wide[:, ::2] = values
        return wide[:, ::2]
    if layout == "int32":
        return np.round(values).astype(np.int32)
    if layout == "big-endian":
        return values.astype(">f8")
    return values


@settings(max_examples=100, deadline=None)
@given(
    seeds, st.lists(st.sampled_from(["bytes", "float", "f8", "i8", "pose"]), max_size=8), layouts
)
def test_to_wire_as_the_reference(seed, kinds, layout):
    """Bytes, floats (np.float64 too), float and integer arrays of any layout, one after
    the other: native and reference give the same bytes, those of numpy's <f8 / <i8."""
    rng = np.random.default_rng(seed)
    parts = []
    for kind in kinds:
        if kind == "bytes":
            parts.append(rng.bytes(int(rng.integers(0, 20))))
        elif kind == "float":
            parts.append(float(rng.normal()) if rng.random() < 0.5 else np.float64(rng.normal()))
        elif kind == "i8":
            parts.append(rng.integers(-(2**62), 2**62, int(rng.integers(0, 9))))
        else:
            shape = (4, 4) if kind == "pose" else (1, int(rng.integers(0, 9)))
            values = _laid_out(rng.normal(size=shape) * 100, layout)
            parts.append(values if kind == "pose" else values[0])
    wire = native.to_wire(tuple(parts))
    assert wire == reference.to_wire(tuple(parts))
    expected = b"".join(
        p
        if isinstance(p, bytes)
        else np.asarray(p, "<i8" if np.asarray(p).dtype.kind in "iub" else "<f8").tobytes()
        for p in parts
    )
    assert wire == expected


def _reply(rng, n, a, k, names):
    """A step reply's bytes as dampath.protocol.step_reply writes them."""
    from dampath import protocol

    head = protocol.REPLY_HEAD.pack(
        2, 4, int(rng.integers(0, 7)), n, int(rng.integers(0, 2**63)) * 2 + 1, a, k, 6, 7
    )
    text = ("\0".join(names) + "\0").encode() if names else b""
    floats = rng.normal(size=n + a + k + 6 + 1 + 7)
    return head + floats.tobytes() + rng.integers(1, 999, a + k).tobytes() + text


@settings(max_examples=100, deadline=None)
@given(
    seeds,
    st.integers(0, 9),
    st.lists(
        st.text(
            st.characters(blacklist_categories=("Cs",), blacklist_characters="\0"), max_size=12
        ),
        max_size=5,
    ),
    st.integers(0, 40),
    st.sampled_from(["whole", "cut", "flip", "noise"]),
)
def test_read_reply_and_read_step_as_the_reference(seed, n, names, k, spoil):
    """Step replies and step frames, whole or spoilt (cut short, a byte flipped, random
    bytes): native and reference read the same fields, or both refuse (None)."""
    from dampath import protocol

    rng = np.random.default_rng(seed)
    timings, statuses = protocol.TIMINGS, protocol.STATUSES
    reply = _reply(rng, n, len(names), k, names)
    target = rng.normal(size=(4, 4)) if rng.random() < 0.5 else None
    frame = protocol.step_request(
        int(rng.integers(0, 2**63)) * 2 + 1, rng.normal(size=n), rng.normal(size=6), 1e-3, target
    )
    if spoil != "whole":
        spoilt = []
        for payload in (reply, frame):
            data = bytearray(payload)
            if spoil == "cut":
                data = data[: int(rng.integers(0, len(data)))]
            elif spoil == "flip":
                data[int(rng.integers(0, min(len(data), 40)))] ^= 1 << int(rng.integers(8))
            else:
                data = bytearray(rng.bytes(len(data)))
            spoilt.append(bytes(data))
        reply, frame = spoilt
    a = native.read_reply(reply, 4, timings, statuses)
    b = reference.read_reply(reply, 4, timings, statuses)
    assert (a is None) == (b is None)
    if a is not None:
        assert a[0] == b[0] and len(a[1]) == len(b[1]) == 11
        for x, y in zip(a[1], b[1], strict=True):
            if isinstance(x, np.ndarray):
                assert (
                    x.dtype == y.dtype
                    and x.flags.writeable
                    and np.array_equal(x, y, equal_nan=True)
                )
            elif isinstance(x, float):
                assert x == y or (np.isnan(x) and np.isnan(y))
            elif isinstance(x, dict):
                assert list(x) == list(timings) and np.array_equal(
                    list(x.values()), list(y.values()), equal_nan=True
                )
            else:
                assert x == y
        if spoil == "whole":
            assert a[1][2] == tuple(names)
    for joints in (n, n + 1):
        c, d = native.read_step(frame, 4, joints), reference.read_step(frame, 4, joints)
        assert (c is None) == (d is None)
        if c is not None:
            assert c[0] == d[0] and c[3] == d[3] or (np.isnan(c[3]) and np.isnan(d[3]))
            for x, y in zip((c[1], c[2], c[4]), (d[1], d[2], d[4]), strict=True):
                assert (x is None) == (y is None)
                assert x is None or (x.shape == y.shape and np.array_equal(x, y, equal_nan=True))
        if spoil == "whole":
            assert (c is None) == (joints != n)
