"""The fast distance path against the reference: the coherence bound itself, no skipped pair
ever within the detection distance over a run, the same distances, contacts and rows, and
the native kernels against the numpy reference along the demo path."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import dampath
from conftest import CONFIGS, ticks_in_a_process
from dampath import TickState
from dampath.distances import DistanceEngine
from dampath.distances.narrow_phase import distance_data
from dampath.scenario import Scenario, make_solver
from dampath.start import optimal_start


def body_points(engine, rng, count=40):
    """Per body, points (count, 3) in its geometry frame spread over its core and radius."""
    points = []
    for obj in engine.body_objects():
        bounds = dampath.distances.shapes.body_bounds(
            obj.geometry, __import__("pinocchio").SE3.Identity()
        )
        t = rng.random(count)[:, None]
        core = (1 - t) * bounds.ends[0] + t * bounds.ends[1]
        direction = rng.normal(size=(count, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        points.append(core + direction * bounds.outer * rng.random((count, 1)))
    return points


def test_the_displacement_bound_holds_for_every_point(engine, rng):
    """|p(q) - p(q')| <= |t - t'| + rho |R - R'|_2 for points of every body, for random
    pairs of configurations near and far apart."""
    coherence, robot = engine.coherence, engine.robot
    state = TickState(robot)
    points = body_points(engine, rng)
    for scale in (1e-3, 0.05, 1.0):
        for _ in range(20):
            q0 = robot.random_configuration(rng)
            q1 = np.clip(
                q0 + scale * rng.normal(size=robot.n), robot.limits.lower, robot.limits.upper
            )
            poses = []
            for q in (q0, q1):
                state.update(q)
                poses.append(state.poses[engine._body_joint] @ engine._body_local)
            for b, local in enumerate(points):
                moved = [(local @ p[b][:3, :3].T) + p[b][:3, 3] for p in poses]
                actual = np.linalg.norm(moved[1] - moved[0], axis=1).max()
                side = np.flatnonzero(coherence.side_body == b)[:1]
                if not side.size:
                    continue
                rho = coherence.side_extent[side[0]]
                bound = np.linalg.norm(poses[1][b][:3, 3] - poses[0][b][:3, 3])
                bound += (
                    rho * np.linalg.norm(poses[1][b][:3, :3] - poses[0][b][:3, :3]) / np.sqrt(2)
                )
                assert actual <= bound + 1e-12


def same_near_pairs(fast, truth, detection):
    """Every pair the fast engine skipped is beyond the detection distance by the reference
    (measured there, or bounded beyond it); every pair within it is measured alike, with the
    same contacts and rows."""
    skipped = ~fast.exact
    assert np.all(truth.distance[skipped] > detection), [
        (fast.names[k], truth.distance[k])
        for k in np.flatnonzero(skipped & (truth.distance <= detection))
    ]
    near = truth.distance <= detection
    assert np.allclose(fast.distance[near], truth.distance[near], atol=1e-9)
    exact = truth.exact  # where the reference measured: the fast one's bounds are below
    assert np.all(fast.distance[exact] <= truth.distance[exact] + 1e-9)
    a, b = contacts(fast), contacts(truth)
    assert set(a) == set(b)
    for contact, i in a.items():
        j = b[contact]
        assert fast.contact_pair[i] == truth.contact_pair[j]
        assert abs(fast.contact_distance[i] - truth.contact_distance[j]) <= 1e-9
        assert np.allclose(fast.rows[i], truth.rows[j], atol=1e-9)


def contacts(report) -> dict[tuple[int, int], int]:
    """Contact index by (monitored pair, rank)."""
    keys = zip(report.contact_group.tolist(), report.contact_rank.tolist(), strict=True)
    return {key: i for i, key in enumerate(keys)}


def follow_the_path(ticks: int, every: int = 1):
    """Consecutive 1 kHz ticks of the QP along the demo path from START; yields its own
    distance report and a reference engine's, at every ``every``-th tick."""
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    qp = make_solver(scenario, "qp")
    start = optimal_start(scenario, qp, make_solver(scenario, "working-set"))
    truth = DistanceEngine(qp.robot, scenario.scene, coherent=False)
    q = start.q
    for k in range(ticks):
        pose, twist = scenario.path.at(k * scenario.dt)
        result = qp.step(q, twist, scenario.dt, target=pose)
        if k % every == 0:
            yield result.problem.distances, truth.compute(q), qp.engine.detection_distance
        q = q + scenario.dt * result.qdot


def check_the_path(ticks: int) -> None:
    """Each of the path's first ``ticks`` ticks against the reference engine."""
    count = 0
    for fast, truth, detection in follow_the_path(ticks):
        same_near_pairs(fast, truth, detection)
        count += 1
    assert count == ticks


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_fast_path_equals_the_reference_along_the_path():
    check_the_path(1500)


@pytest.mark.slow
def test_no_skipped_pair_comes_within_the_detection_distance_over_the_whole_run():
    """The demo's 8000 ticks, each one checked against the reference engine."""
    check_the_path(8000)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_candidates_are_left_out_only_when_no_contact_and_often():
    """Along the path: every candidate of the last tick that a tick does not measure was, by
    coal on every collision pair, farther than the seam band from its monitored pair's
    nearest (so it could be no contact); and more than a third of them were left out."""
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    qp = make_solver(scenario, "qp")
    start = optimal_start(scenario, qp, make_solver(scenario, "working-set"))
    engine = qp.engine
    every = distance_data(engine.geometry)  # all collision pairs active
    group = engine.pairs.group
    q, offered, left = start.q, 0, 0
    for k in range(600):
        pose, twist = scenario.path.at(k * scenario.dt)
        candidates = engine.lookout.candidates.copy()
        result = qp.step(q, twist, scenario.dt, target=pose)
        left_out = np.setdiff1d(np.flatnonzero(candidates), engine.narrow.measured)
        if left_out.size:
            pin.updateGeometryPlacements(qp.robot.model, qp.state.data, engine.geometry, every)
            pin.computeDistances(engine.geometry, every)
            values = np.array([r.min_distance for r in every.distanceResults])
            d_min = dampath.kernels.group_minima(group, values, len(engine.names))
            assert np.all(values[left_out] > d_min[group[left_out]] + engine.seam_band)
        offered += int(candidates.sum())
        left += left_out.size
        q = q + scenario.dt * result.qdot
    assert left > offered / 3, (left, offered)  # 44 % seen; 0 without the per-pair records


def test_fast_path_equals_the_reference_at_random_states(scene, kaerot, rng):
    placed = kaerot.placed(scene.base_pose)
    fast = DistanceEngine(placed, scene)
    truth = DistanceEngine(placed, scene, coherent=False)
    q = placed.random_configuration(rng)
    for k in range(300):  # jumps of every size: from a tick's step to a new configuration
        scale = (1e-4, 1e-2, 1.0)[k % 3]
        q = np.clip(q + scale * rng.normal(size=8), placed.limits.lower, placed.limits.upper)
        same_near_pairs(fast.compute(q), truth.compute(q), fast.detection_distance)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.skipif(not dampath.kernels.NATIVE, reason="the native kernels are not built")
@pytest.mark.parametrize("method", ["qp", "working-set"])
def test_native_and_reference_kernels_give_the_same_ticks(method):
    runs = [
        ticks_in_a_process("DAMPATH_KERNELS", k, 300, method)[0] for k in ("native", "reference")
    ]
    for (qdot_a, names_a), (qdot_b, names_b) in zip(*runs, strict=True):
        assert names_a == names_b
        assert np.allclose(qdot_a, qdot_b, atol=1e-9)
