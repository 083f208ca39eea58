"""The benchmark's states: the scenario's path followed by the QP from START, one state
per tick, consecutive (so that each solver's tick-to-tick state works as in a control
loop)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dampath.scenario import Scenario, make_solver
from dampath.start import optimal_start

#: One state: q (n,), the path's twist (6,) and pose (4x4) at that tick.
State = tuple[np.ndarray, np.ndarray, np.ndarray]


Tick = Callable[[State], object]


def path_states(scenario: Scenario, ticks: int) -> list[State]:
    """``ticks`` consecutive states of the QP following the path from START."""
    qp = make_solver(scenario, "qp")
    start = optimal_start(scenario, qp, make_solver(scenario, "working-set"))
    q, states = start.q, []
    for k in range(min(ticks, scenario.ticks)):
        pose, twist = scenario.path.at(k * scenario.dt)
        states.append((q.copy(), twist, pose))
        q = q + scenario.dt * qp.step(q, twist, scenario.dt, target=pose).qdot
    return states
