"""What a real-time loop may ask of the Python process: the tick makes no reference cycles,
so the cyclic garbage collector can stay paused (dampath.realtime)."""

from __future__ import annotations

import gc

import pytest

from conftest import CONFIGS
from dampath.realtime import gc_paused
from dampath.scenario import Scenario, make_solver
from dampath.start import optimal_start


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("method", ["qp", "working-set"])
def test_a_tick_leaves_nothing_for_the_cyclic_collector(method):
    """Ticks along the demo's path with the collector off: a collection afterwards finds no
    unreachable object, so no pass of the collector is needed while the loop runs."""
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    solver = make_solver(scenario, method)
    qp, ws = make_solver(scenario, "qp"), make_solver(scenario, "working-set")
    start = optimal_start(scenario, qp, ws)
    solver.reset(start.working_set)
    q = start.q.copy()
    pose, twist = scenario.path.at(0.0)
    solver.step(q, twist, scenario.dt, target=pose)  # first tick: lazy set-up done
    gc.collect()
    gc.disable()
    try:
        for k in range(200):
            pose, twist = scenario.path.at(k * scenario.dt)
            result = solver.step(q, twist, scenario.dt, target=pose)
            q = q + scenario.dt * result.qdot
        del result
        assert gc.collect() == 0
    finally:
        gc.enable()


def test_gc_paused_pauses_and_restores():
    """Paused inside; after: a cycle made inside is collected, none is left frozen, the
    collector is as it was."""
    import weakref

    class Node:
        pass

    assert gc.isenabled()
    with gc_paused():
        assert not gc.isenabled() and gc.get_freeze_count() > 0
        cycle = Node()
        cycle.self = cycle  # garbage only a collection finds
        alive = weakref.ref(cycle)
        del cycle
        assert alive() is not None  # not collected while paused
    assert alive() is None
    assert gc.isenabled() and gc.get_freeze_count() == 0
    gc.disable()
    try:
        with gc_paused():
            pass
        assert not gc.isenabled()  # left as it was
    finally:
        gc.enable()
