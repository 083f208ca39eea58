"""Working-set method against the QP on random KAEROT ticks in the channel head.

Both solve the same tick problem (``dampath.compare.random_ticks``: collision-free q, some
joints at their limits); reports how often they agree and the time of each solve
(median, p95, p99 in microseconds, and the ratio to the QP, measured in this one run).
Run with ``make bench`` or ``python benchmarks/bench_methods.py [ticks]``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import dampath  # noqa: E402
from dampath import StepStatus  # noqa: E402
from dampath.compare import compare_tick, random_ticks  # noqa: E402
from timing import Timing, report  # noqa: E402

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def main(count: int = 800) -> None:
    robot = dampath.kaerot()
    scene = dampath.load_scene(CONFIGS / "channel_head.yaml")
    qp, ws = dampath.VelocityIK(robot, scene), dampath.WorkingSetIK(robot, scene)
    feasible, agree, worst, sizes = 0, 0, 0.0, {}
    qp_times, ws_times = [], []
    for q, xdot, dt in random_ticks(qp, count):
        problem = qp.build(q, xdot, dt)
        qp_times.append(_time(qp.solve, problem))
        ws.reset()
        ws_times.append(_time(ws.solve, problem))
        tick = compare_tick(qp, ws, q, xdot, dt)
        if not tick.feasible:
            continue
        feasible += 1
        sizes[tick.qp.active.size] = sizes.get(tick.qp.active.size, 0) + 1
        relative = tick.velocity_difference / max(1.0, np.abs(tick.qp.qdot).max())
        if tick.ws.status is StepStatus.SOLVED and tick.same_set and relative < 1e-8:
            agree += 1
        worst = max(worst, relative)
    print(f"{count} random ticks; the QP's hard problem was feasible in {feasible}")
    print(f"  active-set sizes among those: {dict(sorted(sizes.items()))}")
    print(f"  working set solved them with the same set and qdot (rel. 1e-8): {agree}")
    print(f"  largest velocity difference, relative to max(1, |qdot|): {worst:.2e}")
    qp_timing = Timing("QP solve (daqp via qpsolvers)", np.array(qp_times))
    ws_timing = Timing("working-set solve (BASIC)", np.array(ws_times))
    print(report("per-tick solve time, us", [qp_timing, ws_timing], qp_timing))


def _time(call: Callable[..., object], *args: object) -> float:
    """Wall time of one call, microseconds."""
    start = time.perf_counter_ns()
    call(*args)
    return (time.perf_counter_ns() - start) / 1e3


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 800)
