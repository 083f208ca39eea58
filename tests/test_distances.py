"""The distance engine: rows against finite differences, coal against python-fcl, and the
soundness of the pairs filtered when the engine is built."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import dampath
from conftest import exact_engine, ticks_in_a_process
from dampath import TickState
from dampath.distances import DistanceEngine, convex_shape
from dampath.distances.narrow_phase import (
    CoalNarrowPhase,
    NarrowPhase,
    _add_shape,
    cpp_available,
    cpp_chosen,
)
from dampath.scenario import Scenario, make_solver
from fcl_reference import FclDistances


def configurations(robot: dampath.Robot, count: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [robot.random_configuration(rng) for _ in range(count)]


def test_rows_match_central_differences(engine):
    robot, h = engine.robot, 1e-4
    model, data = robot.model, robot.model.createData()
    gdata = pin.GeometryData(engine.geometry)  # coal straight, outside the engine

    def pair_distance(q: np.ndarray, pair: int) -> float:
        gdata.distanceRequests[int(pair)].gjk_tolerance = 1e-12  # finite differences need it
        pin.updateGeometryPlacements(model, data, engine.geometry, gdata, q)
        return pin.computeDistance(engine.geometry, gdata, int(pair)).min_distance

    checked = self_checked = 0
    for q in configurations(robot, 150, seed=11):
        report = engine.compute(q)
        for i, pair in enumerate(report.contact_pair):
            if report.contact_distance[i] <= 1e-3 or checked >= 40 and self_checked:
                continue
            here = pair_distance(q, pair)
            plus = np.array([pair_distance(q + e, pair) for e in h * np.eye(robot.n)])
            minus = np.array([pair_distance(q - e, pair) for e in h * np.eye(robot.n)])
            if np.abs((plus - here) - (here - minus)).max() > 1e-4 * h:
                continue  # one-sided slopes differ: a kink (e.g. a capsule parallel to a face)
            fd = (plus - minus) / (2 * h)
            assert np.allclose(report.rows[i], fd, atol=2e-6), engine.pair_name(pair)
            checked += 1
            self_checked += engine.pairs.is_self[pair]
    assert checked >= 10 and self_checked >= 1


def test_coal_agrees_with_python_fcl(scene, kaerot):
    engine = exact_engine(kaerot.placed(scene.base_pose), scene)
    check = FclDistances(engine)
    separated = 0
    for q in configurations(engine.robot, 8, seed=5):
        report = engine.compute(q)
        fcl_distance, fcl_overlap = check.compute(q)
        apart = report.distance > 0
        assert np.array_equal(~apart, fcl_overlap)
        assert np.allclose(report.distance[apart], fcl_distance[apart], atol=1e-6, rtol=0)
        separated += int(apart.sum())
    assert separated > 100


def test_far_pairs_are_lower_bounds_and_near_ones_exact(scene, kaerot):
    exact = exact_engine(kaerot.placed(scene.base_pose), scene)
    fast = DistanceEngine(kaerot.placed(scene.base_pose), scene)
    for q in configurations(exact.robot, 10, seed=3):
        truth, report = exact.compute(q), fast.compute(q)
        assert np.all(report.exact[truth.distance <= fast.detection_distance])  # near: exact
        assert not report.exact.all()  # and this pose has far ones
        assert np.allclose(report.distance[report.exact], truth.distance[report.exact], atol=1e-9)
        assert np.all(report.distance <= truth.distance + 1e-9)  # far ones: lower bounds
        assert np.all(truth.distance[~report.exact] > fast.detection_distance)


def test_filtered_pairs_never_come_within_detection_distance(engine):
    """Every (body, solid) the engine did not pair stays beyond the detection distance."""
    paired = set(zip(engine.pairs.body.tolist(), engine.pairs.other.tolist(), strict=True))
    bodies = engine.body_objects()
    skipped = [
        (b, engine.n_bodies + s)
        for b in range(len(bodies))
        for s in range(len(engine.solids))
        if (b, engine.n_bodies + s) not in paired
    ]
    assert len(skipped) > 100
    shapes = {o: convex_shape(engine.solids[o - engine.n_bodies]) for _, o in skipped}
    robot = engine.robot
    gdata = pin.GeometryData(engine.geometry)
    request, identity = coal.DistanceRequest(), coal.Transform3s()
    extremes = [robot.limits.lower, robot.limits.upper]
    for q in configurations(robot, 20, seed=9) + extremes:
        pin.updateGeometryPlacements(robot.model, robot.data, engine.geometry, gdata, q)
        for b, o in skipped:
            pose = gdata.oMg[b]
            placed = coal.Transform3s(pose.rotation, pose.translation)
            result = coal.DistanceResult()
            distance = coal.distance(
                bodies[b].geometry, placed, shapes[o], identity, request, result
            )
            assert distance > engine.detection_distance


def test_adjacent_payload_pairs_are_filtered(engine):
    names = set(engine.names)
    assert "dam_segment/link7" not in names and "dam_segment/link6" not in names
    assert {"dam_segment/link5", "dam_segment/link2", "dam_segment/carriage"} <= names
    assert {"link7/bowl", "dam_segment/manway", "link3/nozzle_ring"} <= names
    # the carriage cannot reach the ring: monitored, but with no collision pair, never measured
    k = engine.names.index("carriage/nozzle_ring")
    assert k not in set(engine.pairs.group.tolist())
    report = engine.compute(engine.robot.neutral())
    assert not report.exact[k] and engine.detection_distance < report.distance[k] < np.inf


def test_link_pairs_are_monitored_but_adjacent_and_always_touching_ones(engine, rng):
    """Every two links but those on adjacent joints and link 5 / link 7, which meet at the
    wrist through link 6 (a sphere of no length) at every q; each monitored link pair's
    distance is coal's between the two capsules, measured here apart from the engine."""
    links = [f"link{i}" for i in range(1, 8)]
    names = set(engine.names)
    assert {"link3/link5", "link1/link7", "carriage/link2", "link4/link6"} <= names
    assert not {"link3/link4", "link6/link7", "carriage/link1", "link5/link7"} & names
    objects = {o.name: o for o in engine.body_objects()}
    model, data = engine.robot.model, engine.robot.model.createData()
    request = coal.DistanceRequest()
    for _ in range(5):
        q = rng.uniform(engine.robot.limits.lower, engine.robot.limits.upper)
        report = engine.compute(q)
        pin.forwardKinematics(model, data, q)
        chain = {"carriage", *links}
        for name in [n for n in engine.names if set(n.split("/")) <= chain]:
            a, b = (objects[part] for part in name.split("/"))
            poses = [data.oMi[o.parentJoint] * o.placement for o in (a, b)]
            shapes = [coal.Transform3s(p.rotation, p.translation) for p in poses]
            expected = coal.distance(
                a.geometry, shapes[0], b.geometry, shapes[1], request, coal.DistanceResult()
            )
            k = engine.names.index(name)
            if report.exact[k]:
                assert report.distance[k] == pytest.approx(expected, abs=1e-6), name
            else:
                assert report.distance[k] <= expected + 1e-9, name
    for _ in range(500):  # a self-collision shows in the report's minimum, which the checks read
        q = rng.uniform(engine.robot.limits.lower, engine.robot.limits.upper)
        pair, distance = engine.compute(q).minimum()
        if distance < 0.0 and set(pair.split("/")) <= {"carriage", *links}:
            break
    else:
        pytest.fail("no self-colliding configuration among 500 random ones")
    five_seven = [objects["link5"], objects["link7"]]
    for _ in range(20):
        q = rng.uniform(engine.robot.limits.lower, engine.robot.limits.upper)
        pin.forwardKinematics(model, data, q)
        poses = [data.oMi[o.parentJoint] * o.placement for o in five_seven]
        shapes = [coal.Transform3s(p.rotation, p.translation) for p in poses]
        overlap = coal.distance(
            five_seven[0].geometry,
            shapes[0],
            five_seven[1].geometry,
            shapes[1],
            request,
            coal.DistanceResult(),
        )
        assert overlap < 0.0


def test_monitored_pairs_do_not_depend_on_the_tiling(tmp_path, scene, kaerot, engine):
    """Halving the facet tolerance doubles the solids of the concave parts, not the pairs."""
    from conftest import write_scene

    def finer(data):
        data["geometry"]["facet_tolerance"] = 0.0015

    fine_scene = dampath.load_scene(write_scene(tmp_path, finer))
    fine = DistanceEngine(kaerot.placed(fine_scene.base_pose), fine_scene)
    assert len(fine.solids) > 1.5 * len(engine.solids)
    assert fine.names == engine.names
    bodies = [o.name for o in engine.body_objects()]
    parts = scene.part_names
    links = [b for b in bodies if b not in ("dam_segment", "link6", "link7", "gripper")]
    expected = [f"{b}/{p}" for b in bodies for p in parts] + [f"dam_segment/{b}" for b in links]
    chain = bodies[:-1]  # carriage, link1..7, gripper (on link 7's joint)
    joint = {name: k for k, name in enumerate(chain[:-1])} | {"gripper": 7}
    expected += [  # two joints apart or more, but link5 / link7 (they touch everywhere)
        f"{a}/{b}"
        for i, a in enumerate(chain)
        for b in chain[i + 1 :]
        if joint[b] - joint[a] >= 2 and (a, b) != ("link5", "link7")
    ]
    assert list(engine.names) == expected


def test_a_scene_out_of_reach_everywhere_has_no_collision_pair_and_works():
    """Every scene pair filtered out (a box 4 m away): the engine still reports, with each
    pair's reach as its lower bound, and a tick solves with no row on the box."""
    from conftest import CONFIGS

    scenario = Scenario.from_yaml(CONFIGS / "free_space.yaml")
    solver = make_solver(scenario, "qp")
    assert not (~solver.engine.pairs.is_self).any()  # only the robot's own pairs remain
    q = scenario.robot.neutral()
    report = solver.distances(q)
    scene_pairs = [k for k, n in enumerate(report.names) if n.endswith("/far")]
    assert not report.exact[scene_pairs].any()
    assert np.array_equal(report.distance[scene_pairs], solver.engine.pairs.reach[scene_pairs])
    exact = exact_engine(solver.robot, scenario.scene).compute(q)
    assert exact.exact.all() and np.all(report.distance <= exact.distance + 1e-12)
    result = solver.step(q, np.zeros(6), 1e-3)
    assert str(result.status) == "solved" and not any("/far" in n for n in result.active_names)


# -- the C++ narrow phase ----------------------------------------------------------------------


needs_cpp = pytest.mark.skipif(
    not cpp_available(), reason="the C++ narrow phase is not built (setup.py; make builds it)"
)


@pytest.mark.skipif(not cpp_chosen(), reason="the engines do not take the C++ narrow phase")
def test_the_cpp_narrow_phase_equals_pinocchios_on_every_pair(engine):
    """Every collision pair of the channel head (scene pairs and the payload's and links'
    self pairs) at random configurations: coal from C++ gives Pinocchio's distances,
    witness points and normals (the same calls on the same shapes: seen equal to the bit)."""
    assert isinstance(engine.narrow, CoalNarrowPhase)
    through_pinocchio = NarrowPhase(engine.geometry, engine.n_bodies, engine.pairs)
    every = np.arange(len(engine.pairs.group), dtype=np.int64)
    state = TickState(engine.robot)
    cpp = CoalNarrowPhase(engine.geometry, engine.n_bodies, engine.pairs)
    for q in configurations(engine.robot, 4, seed=3):
        state.update(q)
        poses = state.poses[engine._body_joint] @ engine._body_local
        found = []
        for narrow in (cpp, through_pinocchio):
            narrow.place(state.model, state.data, poses)
            found.append((narrow.measure(every), *narrow.witnesses(every)))
        a, b = found
        for x, y in zip(a, b, strict=True):
            assert np.abs(x - y).max() <= 1e-12


def test_pinocchio_is_the_fallback(monkeypatch, scene, kaerot):
    """DAMPATH_NARROW=pinocchio (or a C++ module missing, or built against another coal, or
    a shape it has no twin for) gives the narrow phase through Pinocchio."""
    monkeypatch.setenv("DAMPATH_NARROW", "pinocchio")
    engine = DistanceEngine(kaerot.placed(scene.base_pose), scene)
    assert type(engine.narrow) is NarrowPhase
    with pytest.raises(NotImplementedError, match="Ellipsoid"):
        _add_shape(object(), coal.Ellipsoid(0.1, 0.2, 0.3))


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@needs_cpp
def test_both_narrow_phases_give_the_same_ticks():
    """The demo path's first 400 ticks with each narrow phase: the same joint velocities
    (to 1e-12; seen equal to the bit) and the same active rows."""
    runs = []
    for narrow, name in (("cpp", "CoalNarrowPhase"), ("pinocchio", "NarrowPhase")):
        ticks, used = ticks_in_a_process("DAMPATH_NARROW", narrow, 400)
        assert used == name
        runs.append(ticks)
    for (qdot_a, names_a), (qdot_b, names_b) in zip(*runs, strict=True):
        assert names_a == names_b
        assert np.abs(np.subtract(qdot_a, qdot_b)).max() <= 1e-12


@needs_cpp
def test_the_cpp_shapes_refuse_what_coal_could_not_hold():
    """A polyhedron with too few points or faces, or a face naming a vertex it has not,
    and a pair of shapes that do not exist: a Python error, never a crash."""
    from dampath.distances import _coal

    pairs = _coal.Pairs()
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    assert pairs.convex(tetra, faces) == 0
    with pytest.raises(ValueError, match="at least 4 points"):
        pairs.convex(tetra[:3], faces)
    with pytest.raises(IndexError, match="vertex index"):
        pairs.convex(tetra, faces + 1)
    with pytest.raises(IndexError, match="out of range"):
        pairs.pair(0, 5, 1e-9)
    pairs.sphere(0.1)
    pairs.pair(0, 1, 1e-9)
    with pytest.raises(IndexError, match="out of range"):
        pairs.measure(np.tile(np.eye(4), (2, 1, 1)), np.array([3], dtype=np.int64))
