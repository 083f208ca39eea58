"""The tick benchmark: every method against Pink and against the native floor, on the same
states, in one run (``dampath bench``, ``make bench``).

States: the scenario's path followed at its control rate by the QP from START, one state per
tick, consecutive, so that each solver's tick-to-tick state (the distance engine's coherence,
the warm starts) works as in a real control loop. At every state every row is timed in turn,
so a machine that slows down or speeds up during the run affects all rows alike.

Rows: dampath's QP with every installed backend, the working-set method, dampath's QP
without obstacles (joint limits only, like for like with Pink), Pink's ``solve_ik`` without
obstacles (one ``Configuration`` kept and updated, as Pink's users run
it), Pink with its ``SelfCollisionBarrier`` over the same geometry model and pairs, and the
*native floor*: the native calls a tick cannot avoid (the joint Jacobians, coal on the
pairs the QP's engine measured at that state, reached as the engine
reaches it, DAQP on the QP's problem), timed in the same run right after the QP's tick.

Scaling: the QP tick against the number of collision pairs (the channel head's facet
tolerance) and against the number of joints (serial chains in a room of boxes).
"""

from __future__ import annotations

import json
import os
import platform
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import qpsolvers

from dampath import kernels, results
from dampath.bench.peers import NativeFloor, dampath_tick, pink_tick
from dampath.bench.readme import check_readme, replace_section
from dampath.bench.scaling import plot_scaling, scaling_joints, scaling_pairs
from dampath.bench.states import State, Tick, path_states
from dampath.errors import ScenarioError
from dampath.qp import VelocityIK
from dampath.realtime import gc_paused
from dampath.result import StepResult
from dampath.results import result_folder
from dampath.scenario import Scenario, make_solver

PACKAGES = ("dampath", "numpy", "pin", "coal", "qpsolvers", "daqp", "pin-pink")


PHASES = ("kinematics", "distances", "objective", "assembly", "solve")


PINK = "Pink solve_ik, no obstacles"


BARRIER = "Pink solve_ik + collision barrier"


FLOOR = "native floor"


def measure(scenario: Scenario, ticks: int, block: int = 200, cold: int = 3) -> dict:
    """The benchmark over ``ticks`` consecutive states: per row, median/p95/p99 (us), ratios
    to Pink and to the floor, dampath's phases.

    Rows take turns by blocks of ``block`` consecutive states, the first ``cold`` of each
    block untimed: a controller runs one solver, hot in the caches, and interleaving eight
    solvers tick by tick would time their cache misses instead. The floor replays the
    QP's (daqp) block: its states, the pairs its engine measured, the problems it solved.
    Pink with its collision barrier (about 10 ms a tick) runs the first block only. Every
    row runs with the cyclic garbage collector paused, as a controller's loop should
    (:mod:`dampath.realtime`).
    """
    dt = scenario.dt
    installed = qpsolvers.available_solvers
    backends = [b for b in ("daqp", "proxqp", "osqp", "quadprog") if b in installed]
    solvers = {b: make_solver(scenario, "qp", b) for b in backends}
    reference = solvers["daqp"]
    assert isinstance(reference, VelocityIK)
    calls: dict[str, Tick] = {f"dampath QP ({b})": dampath_tick(s, dt) for b, s in solvers.items()}
    calls["dampath working set"] = dampath_tick(make_solver(scenario, "working-set"), dt)
    free = VelocityIK(reference.robot, None, scenario.ik_config)  # the placed robot, no scene
    calls["dampath QP (daqp), no obstacles"] = dampath_tick(free, dt)
    for name, barrier in ((PINK, False), (BARRIER, True)):
        call = pink_tick(reference, dt, barrier)
        if call is not None:
            calls[name] = call
    states = path_states(scenario, ticks)
    with gc_paused():  # every row as a controller's loop runs (dampath.realtime)
        samples, phases = _timed(calls, states, NativeFloor(reference), block, cold)
    return {
        "scenario": str(scenario.source),
        "ticks": len(states),  # measured: the path has no more states than its ticks
        "block": block,
        "rate_hz": scenario.config.rate_hz,
        "native_kernels": kernels.NATIVE,
        "daqp_from_c": kernels.NATIVE and kernels.implementation.daqp_bound(),
        "machine": machine(),
        "versions": versions(),
        "rows": rows(samples, phases),
    }


def _timed(
    calls: dict[str, Tick], states: list[State], floor: NativeFloor, block: int, cold: int
) -> tuple[dict[str, list[float]], dict[str, dict[str, list[float]]]]:
    """Each row's tick times (us) and dampath's phases, by turns of ``block`` states; the
    floor replays the QP's (daqp) blocks."""
    samples: dict[str, list[float]] = {name: [] for name in [*calls, FLOOR]}
    phases: dict[str, dict[str, list[float]]] = {}
    qp = calls["dampath QP (daqp)"]
    for first in range(0, len(states), block):
        replay = []
        for name, call in calls.items():
            if name == BARRIER and first:
                continue
            for i, state in enumerate(states[first : first + block]):
                start = time.perf_counter()
                result = call(state)
                elapsed = time.perf_counter() - start
                if call is qp:
                    replay.append((state, floor.engine.narrow.measured, result))
                if i < cold:
                    continue
                samples[name].append(1e6 * elapsed)
                if isinstance(result, StepResult):
                    for phase, seconds in result.timings.items():
                        phases.setdefault(name, {}).setdefault(phase, []).append(1e6 * seconds)
        for i, (state, measured, result) in enumerate(replay):
            seconds = floor.seconds(state, measured, result)
            if i >= cold:
                samples[FLOOR].append(1e6 * seconds)
    return samples, phases


def rows(samples: dict[str, list[float]], phases: dict[str, dict[str, list[float]]]) -> list[dict]:
    """Per row: median, p95, p99 (us), the ratios of the medians to Pink's and to the floor's,
    and the median of each phase."""
    stats = {
        name: {p: float(np.percentile(s, q)) for p, q in (("median", 50), ("p95", 95), ("p99", 99))}
        for name, s in samples.items()
    }
    pink = stats.get(PINK, {}).get("median")
    floor = stats[FLOOR]["median"]
    return [
        {
            "name": name,
            **stat,
            "vs_pink": stat["median"] / pink if pink else None,
            "vs_floor": stat["median"] / floor,
            "phases_us": {p: float(np.median(v)) for p, v in phases.get(name, {}).items()},
        }
        for name, stat in stats.items()
    ]


def machine() -> dict[str, object]:
    """The CPU, its cores, the system and Python."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "system": platform.platform(),
        "python": platform.python_version(),
    }


def versions() -> dict[str, str | None]:
    """Installed versions of the packages a tick runs on (None: not installed)."""
    found: dict[str, str | None] = {}
    for package in PACKAGES:
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = None
    return found


def _cells(row: dict) -> list[str]:
    pink = "" if row["vs_pink"] is None else f"{row['vs_pink']:.2f}x"
    split = [f"{row['phases_us'][p]:.0f}" if p in row["phases_us"] else "" for p in PHASES]
    stats = [f"{row[k]:.1f}" for k in ("median", "p95", "p99")]
    return [row["name"], *stats, pink, f"{row['vs_floor']:.2f}x", *split]


def table(result: dict) -> str:
    """The printed table, one line per row (times in us)."""
    head = ["", "median", "p95", "p99", "vs Pink", "vs floor", *PHASES]
    lines = [[*head], *(_cells(row) for row in result["rows"])]
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    title = (
        f"tick, {result['ticks']} consecutive states of {result['scenario']} at "
        f"{result['rate_hz']:g} Hz; us (phases: medians of dampath's own timings)"
    )
    body = [
        "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w)
            for i, (c, w) in enumerate(zip(line, widths, strict=True))
        )
        for line in lines
    ]
    return "\n".join([title, *body])


def markdown(result: dict) -> str:
    """The generated table of ``benchmarks/README.md``, with the machine and versions."""
    m, v = result["machine"], result["versions"]
    kernels_used = "native" if result["native_kernels"] else "numpy reference"
    daqp_call = "from C" if result.get("daqp_from_c") else "through daqp.solve"
    lines = [
        f"Machine: {m['cpu']}, {m['cores']} cores, {m['system']}, Python {m['python']}.",
        "Versions: " + ", ".join(f"{k} {val}" for k, val in v.items() if val) + ".",
        f"Kernels: {kernels_used}; DAQP {daqp_call}. {result['ticks']} consecutive states at "
        f"{result['rate_hz']:g} Hz.",
        "Times in us; phases are the medians of dampath's own timings.",
        "",
        "| row | median | p95 | p99 | vs Pink | vs floor | " + " | ".join(PHASES) + " |",
        "|---" * (6 + len(PHASES)) + "|",
    ]
    lines += ["| " + " | ".join(_cells(row)) + " |" for row in result["rows"]]
    return "\n".join(lines)


#: How the messages name the parameters of :func:`run`; the CLI passes its flags.
NAMES = {**results.NAMES, "ticks": "ticks", "readme": "readme"}


def run(
    scenario_path: Path,
    ticks: int | None,
    out: Path,
    readme: Path | None,
    scaling: bool = True,
    force: bool = False,
    names: dict[str, str] = NAMES,
) -> dict:
    """The whole benchmark: the table's rows, the scaling studies, the files, written into
    ``out`` as a results folder of kind ``bench`` (:func:`dampath.results.result_folder`:
    never over a file dampath did not write; ``force`` to write beside such files).
    ``ticks`` consecutive states (None: the scenario's whole path; the longer, the steadier
    a p99 on a shared machine). What cannot be used is refused before anything is timed:
    more ticks than the path has states, an ``out`` that cannot take the run, a ``readme``
    without a bench section to update (:func:`check_readme`); the messages name the
    parameters by ``names`` (the CLI: its flags)."""
    scenario = Scenario.from_yaml(scenario_path)
    if ticks is not None and not 1 <= ticks <= scenario.ticks:
        raise ScenarioError(
            f"{names['ticks']} {ticks}: the path of {scenario.source.name} has "
            f"{scenario.ticks} states (one per tick at {scenario.config.rate_hz:g} Hz); give "
            "at most that"
        )
    ticks = scenario.ticks if ticks is None else ticks
    if readme is not None:
        check_readme(readme, "bench", names["readme"])
    with result_folder(out, "bench", force, names=names) as staging:
        result = measure(scenario, ticks)
        if scaling:
            states = path_states(scenario, min(ticks, 1000) + 50)
            result["scaling"] = {
                "pairs": scaling_pairs(scenario, [0.006, 0.003, 0.0015], states),
                "joints": scaling_joints([7, 10, 15, 20, 25, 30], min(ticks, 1000)),
            }
        (staging / "latest.json").write_text(json.dumps(result, indent=2) + "\n")
        if scaling:
            plot_scaling(result, staging)
    if readme is not None:
        replace_section(readme, markdown(result))
    return result
