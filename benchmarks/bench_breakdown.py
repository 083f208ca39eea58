"""Where the microseconds of a QP tick go: native calls, reads through the bindings, and
the Python around them.

On the demo path's consecutive states, each QP (daqp) tick is timed, and then, on the same
state and with the pairs its engine measured, each native call it makes is timed again
alone (on copies of its data), and each read of native results through the bindings
(Pinocchio's joint placements). What is left of the tick is Python and numpy around
them. Medians per state, in us. It needs the C++ narrow phase (``make`` builds it).

Run by ``make bench`` (or ``python benchmarks/bench_breakdown.py [ticks]``); writes the
breakdown section of ``README.md``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from dampath import kernels
from dampath.bench import readme
from dampath.bench.states import path_states
from dampath.distances.narrow_phase import CoalNarrowPhase
from dampath.qp import SOLVER_SETTINGS, VelocityIK, daqp_arrays, tick_qp
from dampath.result import StepResult
from dampath.scenario import Scenario, make_solver

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "configs" / "nozzle_dam.yaml"
NATIVE = (
    "Pinocchio: joint Jacobians",
    "coal from C++: the measured pairs",
    "coal from C++: witness points and normals",
    "DAQP: the solve",
)
READS = ("joint placements (oMi)",)
TICK, REST = "the whole tick", "Python and numpy around them"


def _seconds(call: Callable[[], object]) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


class Parts:
    """The native calls and binding reads of one QP tick, replayed alone on copies of its
    data: the joint Jacobians at q, coal (from C++) on the pairs its engine
    measured and the witnesses of its contacts, DAQP on its problem, and the read of the
    joint placements."""

    def __init__(self, qp: VelocityIK) -> None:
        engine = qp.engine
        assert engine is not None
        if not isinstance(engine.narrow, CoalNarrowPhase):
            raise RuntimeError("the breakdown needs the C++ narrow phase (make builds it)")
        self.model, self.data = qp.robot.model, qp.robot.model.createData()
        self.coal = CoalNarrowPhase(engine.geometry, engine.n_bodies, engine.pairs).core
        placements = [self.data.oMi[j] for j in range(self.model.njoints)]  # as the state
        self.rotations = [p.rotation for p in placements]
        self.translations = [p.translation for p in placements]

    def calls(self, q: np.ndarray, poses: np.ndarray, measured: np.ndarray, result: StepResult):
        """The parts of the tick ``result`` at ``q`` (the bodies at ``poses``, the collision
        pairs ``measured``), as calls, by name."""
        model, data, core = self.model, self.data, self.coal
        contacts = result.problem.distances.contact_pair
        qp = daqp_arrays(tick_qp(result.problem))
        return {
            NATIVE[0]: lambda: pin.computeJointJacobians(model, data, q),
            NATIVE[1]: lambda: core.measure(poses, measured),
            NATIVE[2]: lambda: core.witnesses(contacts),
            NATIVE[3]: lambda: kernels.daqp_solve(*qp, SOLVER_SETTINGS["daqp"]["primal_tol"]),
            READS[0]: lambda: kernels.homogeneous(self.rotations, self.translations),
        }


def measure(ticks: int, block: int = 200, cold: int = 3) -> dict[str, float]:
    """Median us per part over ``ticks`` states. By blocks of ``block`` consecutive states,
    as ``dampath bench`` runs its rows: the ticks (the first ``cold`` of a block untimed),
    then each part alone over the block's states, hot in the caches."""
    scenario = Scenario.from_yaml(CONFIG)
    qp = make_solver(scenario, "qp", "daqp")
    assert isinstance(qp, VelocityIK) and qp.engine is not None
    parts = Parts(qp)
    samples: dict[str, list[float]] = {}
    states = path_states(scenario, ticks)
    for first in range(0, len(states), block):
        replay = []
        for i, (q, twist, pose) in enumerate(states[first : first + block]):
            start = time.perf_counter()
            result = qp.step(q, twist, scenario.dt, target=pose)
            seconds = time.perf_counter() - start
            engine = qp.engine
            poses = qp.state.poses[engine._body_joint] @ engine._body_local
            replay.append((q, poses, engine.narrow.measured, result))
            if i >= cold:
                samples.setdefault(TICK, []).append(1e6 * seconds)
        calls = [parts.calls(*entry) for entry in replay]
        for name in NATIVE + READS:
            for i, call in enumerate(calls):
                seconds = _seconds(call[name])
                if i >= cold:
                    samples.setdefault(name, []).append(1e6 * seconds)
    medians = {name: float(np.median(values)) for name, values in samples.items()}
    medians[REST] = medians[TICK] - sum(medians[name] for name in NATIVE + READS)
    return medians


def markdown(medians: dict[str, float], ticks: int) -> str:
    """The breakdown as a table: part, median us, share of the tick."""
    tick = medians[TICK]
    lines = [
        f"{ticks} consecutive states of the demo path, the QP (daqp). Medians in us; the parts'",
        "medians need not add up to the tick's, so the last row is the difference.",
        "",
        "| part | kind | median | share |",
        "|---|---|---|---|",
    ]
    kinds = {**dict.fromkeys(NATIVE, "native"), **dict.fromkeys(READS, "binding read")}
    kinds[REST] = "Python"
    for name in (*NATIVE, *READS, REST, TICK):
        value = medians[name]
        lines.append(f"| {name} | {kinds.get(name, '')} | {value:.1f} | {value / tick:.0%} |")
    return "\n".join(lines)


def main(ticks: int = 2000) -> None:
    medians = measure(ticks)
    text = markdown(medians, ticks)
    print(text)
    readme.replace_section(HERE / "README.md", text, "breakdown")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
