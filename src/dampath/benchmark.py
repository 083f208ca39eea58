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

import dataclasses
import json
import os
import platform
import tempfile
import time
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import qpsolvers
import yaml

from dampath import kernels
from dampath.distances.narrow_phase import CoalNarrowPhase, distance_data
from dampath.errors import ScenarioError
from dampath.qp import SOLVER_SETTINGS, VelocityIK, daqp_arrays, tick_qp
from dampath.realtime import gc_paused
from dampath.result import StepResult
from dampath.results import result_folder
from dampath.robots.robot import Robot
from dampath.scenario import Scenario, make_solver
from dampath.scenes import load_scene
from dampath.solver import IKSolver
from dampath.start import optimal_start

#: One state: q (n,), the path's twist (6,) and pose (4x4) at that tick.
State = tuple[np.ndarray, np.ndarray, np.ndarray]
Tick = Callable[[State], object]
PACKAGES = ("dampath", "numpy", "pin", "coal", "qpsolvers", "daqp", "pin-pink")
PHASES = ("kinematics", "distances", "objective", "assembly", "solve")
PINK = "Pink solve_ik, no obstacles"
BARRIER = "Pink solve_ik + collision barrier"
FLOOR = "native floor"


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


class NativeFloor:
    """The native calls of a QP tick, on copies of its data, with the pairs its engine
    measured and the problem it solved (both taken outside the timed span): the joint
    Jacobians, coal on those pairs as the engine reaches it (from
    C++, or through Pinocchio's placements and ``computeDistances``), and DAQP."""

    def __init__(self, qp: VelocityIK) -> None:
        self.model = qp.robot.model
        self.data = self.model.createData()
        self.engine = qp.engine
        self.core = self.gdata = None
        if isinstance(getattr(qp.engine, "narrow", None), CoalNarrowPhase):
            self.core = CoalNarrowPhase(qp.engine.geometry, qp.engine.n_bodies, qp.engine.pairs)
        elif qp.engine is not None:
            self.gdata = distance_data(qp.engine.geometry)
            self.active = np.ones(len(qp.engine.geometry.collisionPairs), dtype=bool)

    def seconds(self, state: State, measured: np.ndarray, result: StepResult) -> float:
        """Time of the native calls of the tick ``result`` solved at ``state``, coal on the
        collision pairs ``measured`` (indices)."""
        engine, poses = self.engine, None
        if self.gdata is not None:
            wanted = np.zeros(self.active.size, dtype=bool)
            wanted[measured] = True
            for k in np.flatnonzero(wanted != self.active).tolist():
                switch = (
                    self.gdata.activateCollisionPair
                    if wanted[k]
                    else self.gdata.deactivateCollisionPair
                )
                switch(k)
            self.active = wanted.copy()
        if self.core is not None:
            pin.forwardKinematics(self.model, self.data, state[0])
            joints = np.array([m.homogeneous for m in self.data.oMi])
            poses = np.ascontiguousarray(joints[engine._body_joint] @ engine._body_local)
        arrays = daqp_arrays(tick_qp(result.problem))
        start = time.perf_counter()
        pin.computeJointJacobians(self.model, self.data, state[0])
        if self.core is not None:
            self.core.core.measure(poses, measured)
        elif self.gdata is not None:
            pin.updateGeometryPlacements(self.model, self.data, engine.geometry, self.gdata)
            pin.computeDistances(engine.geometry, self.gdata)
        kernels.daqp_solve(*arrays, SOLVER_SETTINGS["daqp"]["primal_tol"])  # as the tick
        return time.perf_counter() - start


def pink_tick(qp: VelocityIK, dt: float, barrier: bool) -> Tick | None:
    """Pink's ``solve_ik`` for the same robot (frame task, posture task, configuration
    limits, daqp), with its self-collision barrier over the same geometry model and pairs
    when ``barrier``; None when pin-pink is not installed."""
    try:
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.tasks import FrameTask, PostureTask
    except ImportError:
        return None
    robot = qp.robot
    task = FrameTask(robot.tool_frame, position_cost=1.0, orientation_cost=1.0, gain=1.0)
    posture = PostureTask(cost=1e-3)
    posture.set_target(robot.neutral())
    limits = [pink.limits.ConfigurationLimit(robot.model)]
    barriers, collision = [], {}
    if barrier and qp.engine is not None:
        geometry = qp.engine.geometry.copy()
        collision = {"collision_model": geometry, "collision_data": pin.GeometryData(geometry)}
        safety = qp.config.distances.safety_distance
        barriers = [SelfCollisionBarrier(n_collision_pairs=10, d_min=safety)]
    configuration = pink.Configuration(
        robot.model, robot.model.createData(), robot.neutral(), **collision
    )

    def tick(state: State) -> object:
        configuration.update(state[0])
        task.set_target(pin.SE3(state[2][:3, :3], state[2][:3, 3]))
        return pink.solve_ik(
            configuration, [task, posture], dt, solver="daqp", limits=limits, barriers=barriers
        )

    return tick


def dampath_tick(solver: IKSolver, dt: float) -> Tick:
    return lambda state: solver.step(state[0], state[1], dt, target=state[2])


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


def serial_chain(dofs: int, length: float = 1.4, radius: float = 0.03) -> Robot:
    """A synthetic arm of ``dofs`` revolute joints (axes alternating z and y), links of
    ``length / dofs`` along z with capsules of ``radius`` (m), a tool at its tip."""
    model, geometry = pin.Model(), pin.GeometryModel()
    link = length / dofs
    parent = 0
    for k in range(dofs):
        joint = pin.JointModelRZ() if k % 2 == 0 else pin.JointModelRY()
        offset = pin.SE3(np.eye(3), np.array([0.0, 0.0, link if k else 0.0]))
        parent = model.addJoint(
            parent,
            joint,
            offset,
            f"j{k + 1}",
            np.ones(1),
            np.ones(1),
            np.array([-2.5]),
            np.array([2.5]),
        )
        model.addJointFrame(parent)
        body = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5 * link]))
        geometry.addGeometryObject(
            pin.GeometryObject(f"link{k + 1}", parent, 0, body, coal.Capsule(radius, link))
        )
    model.addFrame(
        pin.Frame(
            "tool",
            parent,
            0,
            pin.SE3(np.eye(3), np.array([0.0, 0.0, link])),
            pin.FrameType.OP_FRAME,
        )
    )
    return Robot(model, geometry, "tool", name=f"chain{dofs}")


def scaling_joints(dofs: list[int], ticks: int) -> list[dict]:
    """The QP tick (median, us) of serial chains in a room of boxes, the tool on a circle."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "room.yaml"
        path.write_text(yaml.safe_dump(ROOM))
        scene = load_scene(path)
    out = []
    for n in dofs:
        robot = serial_chain(n)
        ik = VelocityIK(robot, scene)
        q = np.where(np.arange(n) % 2 == 1, -1.2 / (n // 2), 0.0)  # leaning away, to -x
        centre = ik.fk(q)
        times = []
        for k in range(ticks):
            phase = 2 * np.pi * k / ticks
            target = centre.copy()
            target[:3, 3] += 0.05 * np.array([np.cos(phase) - 1.0, np.sin(phase), 0.0])
            start = time.perf_counter()
            result = ik.step(q, np.zeros(6), 1e-3, target=target)
            times.append(1e6 * (time.perf_counter() - start))
            q = q + 1e-3 * result.qdot
        out.append(
            {
                "dofs": n,
                "pairs": len(ik.engine.pairs.group),
                "median_us": float(np.median(times)),
                "p99_us": float(np.percentile(times, 99)),
            }
        )
    return out


#: The room of the joint-scaling study: a floor, a pillar and a shelf beside a 1.4 m arm.
ROOM = {
    "builder": "boxes",
    "robot": {"base_xyz": [0.0, 0.0, 0.1]},
    "geometry": {
        "workspace": {"low": [-2.0, -2.0, 0.0], "high": [2.0, 2.0, 2.5]},
        "boxes": {
            "floor": {"size": [4.0, 4.0, 0.1], "xyz": [0.0, 0.0, -0.05]},
            "pillar": {"size": [0.2, 0.2, 1.6], "xyz": [0.5, 0.0, 0.8]},
            "shelf": {"size": [0.6, 0.6, 0.05], "xyz": [-0.5, 0.5, 1.0]},
        },
    },
}


def scaling_pairs(scenario: Scenario, tolerances: list[float], states: list[State]) -> list[dict]:
    """The QP tick (median, us) on the same states with the channel head tiled at each of
    ``tolerances`` (m)."""
    source = scenario.source.parent / scenario.config.scene
    data = yaml.safe_load(source.read_text())
    out = []
    with tempfile.TemporaryDirectory() as folder:
        for tolerance in tolerances:
            data["geometry"]["facet_tolerance"] = tolerance
            path = Path(folder) / source.name
            path.write_text(yaml.safe_dump(data))
            if isinstance(data.get("payload"), str):  # the payload file beside the scene
                (Path(folder) / data["payload"]).write_text(
                    (source.parent / data["payload"]).read_text()
                )
            scaled = dataclasses.replace(scenario, scene=load_scene(path))
            ik = make_solver(scaled, "qp")
            times = []
            for state in states:
                start = time.perf_counter()
                ik.step(state[0], state[1], scenario.dt, target=state[2])
                times.append(1e6 * (time.perf_counter() - start))
            warm = min(50, len(times) // 2)  # the first ticks fill the caches
            out.append(
                {
                    "facet_tolerance": tolerance,
                    "solids": len(ik.engine.solids),
                    "pairs": len(ik.engine.pairs.group),
                    "median_us": float(np.median(times[warm:])),
                    "p99_us": float(np.percentile(times[warm:], 99)),
                }
            )
    return out


def plot_scaling(result: dict, out: Path) -> list[Path]:
    """The two scaling plots (PNG), when matplotlib is installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    written = []
    for key, x, label in (
        ("pairs", "pairs", "collision pairs (facet tolerance)"),
        ("joints", "dofs", "joints (serial chains, room of boxes)"),
    ):
        points = result["scaling"][key]
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot([p[x] for p in points], [p["median_us"] for p in points], "o-", label="median")
        ax.plot([p[x] for p in points], [p["p99_us"] for p in points], "s--", label="p99")
        ax.set_xlabel(label)
        ax.set_ylabel("QP tick (us)")
        ax.set_ylim(bottom=0)
        ax.legend()
        ax.set_title(f"dampath QP tick against {label.split(' (')[0]}")
        fig.tight_layout()
        path = out / f"scaling_{key}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def run(
    scenario_path: Path,
    ticks: int | None,
    out: Path,
    readme: Path | None,
    scaling: bool = True,
    force: bool = False,
) -> dict:
    """The whole benchmark: the table's rows, the scaling studies, the files, written into
    ``out`` as a results folder of kind ``bench`` (:func:`dampath.results.result_folder`:
    never over a file dampath did not write; ``force`` to write beside such files).
    ``ticks`` consecutive states (None: the scenario's whole path; the longer, the steadier
    a p99 on a shared machine). What cannot be used is refused before anything is timed:
    more ticks than the path has states, an ``out`` that cannot take the run, a ``readme``
    without a bench section to update (:func:`check_readme`)."""
    scenario = Scenario.from_yaml(scenario_path)
    if ticks is not None and not 1 <= ticks <= scenario.ticks:
        raise ScenarioError(
            f"--ticks {ticks}: the path of {scenario.source.name} has {scenario.ticks} states "
            f"(one per tick at {scenario.config.rate_hz:g} Hz); give at most that"
        )
    ticks = scenario.ticks if ticks is None else ticks
    if readme is not None:
        check_readme(readme)
    with result_folder(out, "bench", force) as staging:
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


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def check_readme(readme: Path, name: str = "bench") -> None:
    """``readme`` must be a UTF-8 text file holding a section ``<!-- NAME:begin -->`` ...
    ``<!-- NAME:end -->`` (in that order) and be writable; else a ScenarioError."""
    begin, end = _markers(name)
    where = f"--readme {str(readme)!r}"
    if not readme.is_file():
        raise ScenarioError(f"{where} is not a file" if readme.exists() else f"{where} is missing")
    try:
        content = readme.read_text(encoding="utf-8")
        with open(readme, "r+b"):  # opened for writing, nothing written
            pass
    except UnicodeDecodeError:
        raise ScenarioError(f"{where} is not UTF-8 text") from None
    except OSError as exc:
        raise ScenarioError(f"{where} cannot be written: {exc.strerror}") from None
    if not (begin in content and end in content.split(begin, 1)[1]):
        raise ScenarioError(f"{where} has no section {begin} ... {end} to update")


def replace_section(readme: Path, text: str, name: str = "bench") -> None:
    """Put ``text`` between the README's ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``."""
    begin, end = _markers(name)
    content = readme.read_text(encoding="utf-8")
    if begin in content and end in content:
        head, rest = content.split(begin, 1)
        readme.write_text(f"{head}{begin}\n{text}\n{end}{rest.split(end, 1)[1]}", "utf-8")
