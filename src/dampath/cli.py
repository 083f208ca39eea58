"""The ``dampath`` command line. The only module that knows about argv and exit codes.

Any :class:`dampath.DampathError` is printed as one line on stderr with exit code 2.

Its size (over 400 lines): every subcommand's arguments, their checks before a run, and
its output live here, because this is the only module that knows the command line.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import qpsolvers

import dampath
from dampath.checks import judge
from dampath.config import as_path, read_yaml, validate
from dampath.distances import DistanceEngine
from dampath.distances.engine import check_robot_in
from dampath.errors import (
    MESSAGE_LIMIT,
    DampathError,
    RobotModelError,
    ScenarioError,
    as_wait,
    clip,
)
from dampath.job import Job, run_job
from dampath.recording import check_fps
from dampath.report import summarize, summarize_job, write, write_job
from dampath.results import result_folder
from dampath.robots import Robot, UrdfRobot, load_robot, to_kaerot_notation, to_urdf
from dampath.scenario import Scenario, check_held
from dampath.scenes import load_scene
from dampath.simulate import run as run_scenario

#: What the library's messages call the options the command line gives it: its flags.
FLAGS = {
    "out": "--out",
    "force": "--force",
    "ticks": "--ticks",
    "readme": "--readme",
    "max_clients": "--max-clients",
    "allow_remote": "--allow-remote",
    "keys": "--keys",
    "keygen": "dampath serve --keygen DIR",
}


def robot_from_argument(spec: str, tool_frame: str | None) -> Robot:
    """A built-in robot by name, or a URDF file path (which then needs ``tool_frame``)."""
    if spec.endswith(".urdf"):
        if tool_frame is None:
            raise RobotModelError(f"robot {spec!r}: a URDF robot needs --tool-frame")
        return load_robot(UrdfRobot(urdf=spec, tool_frame=tool_frame))
    if tool_frame is not None:
        raise RobotModelError(f"--tool-frame is for a URDF robot; {spec!r} has its own")
    return load_robot(spec)


def _value_text(value: float, prismatic: bool) -> str:
    return f"{value * 1e3:9.2f} mm" if prismatic else f"{np.rad2deg(value):9.2f} deg"


def robot_info(robot: Robot) -> str:
    """A readable description: joints, limits in both notations, the tool frame."""
    lines = [f"robot {robot.name}: {robot.n} joints, tool frame {robot.tool_frame!r}", ""]
    kaerot_notation = robot.name == "kaerot"
    header = f"{'no.':>4} {'q idx':>5}  {'name':<10} {'type':<10} {'min (DH)':>13} {'max (DH)':>13}"
    if kaerot_notation:
        header += f" {'min (KAEROT)':>13} {'max (KAEROT)':>13}"
    lines.append(header)
    low_k = to_kaerot_notation(robot.limits.lower) if kaerot_notation else None
    high_k = to_kaerot_notation(robot.limits.upper) if kaerot_notation else None
    for k in np.argsort(robot.joint_numbers):
        prismatic = bool(robot.is_prismatic[k])
        row = (
            f"{robot.joint_numbers[k]:>4} {k:>5}  {robot.joint_names[k]:<10} "
            f"{'prismatic' if prismatic else 'revolute':<10} "
            f"{_value_text(robot.limits.lower[k], prismatic):>13} "
            f"{_value_text(robot.limits.upper[k], prismatic):>13}"
        )
        if low_k is not None and high_k is not None:
            row += (
                f" {_value_text(low_k[k], prismatic):>13} {_value_text(high_k[k], prismatic):>13}"
            )
        lines.append(row)
    tool = robot.model.frames[robot.tool_frame_id]
    parent = robot.model.names[tool.parentJoint]
    xyz = np.array2string(tool.placement.translation, precision=4, suppress_small=True)
    lines += ["", f"tool frame {robot.tool_frame!r}: in the frame of joint {parent!r}, at {xyz} m"]
    pose = robot.fk_base(robot.neutral())
    at_mid = np.array2string(pose[:3, 3], precision=4, suppress_small=True)
    lines.append(f"tool position at mid-range configuration: {at_mid} m (base frame)")
    return "\n".join(lines)


def scene_check(path: str, robot_spec: str, tool_frame: str | None = None) -> tuple[str, bool]:
    """A report of a scene file: its parts and the home pose's clearances; and whether the
    home pose is free of collision. The home pose must lie inside the robot's joint limits,
    and a payload must be clear of the arm there (as ``simulate`` checks its seed)."""
    scene = load_scene(path)
    robot = robot_from_argument(robot_spec, tool_frame)
    home = robot.check_within_limits(scene.home(robot.n), f"{path}: field 'robot.home'")
    check_robot_in(robot, scene, path)
    if scene.payload is not None:
        check_held(robot, scene.payload, home, f"{path}: at robot.home")
    robot = robot.placed(scene.base_pose)
    engine = DistanceEngine(robot, scene, detection_distance=10.0, coherent=False)  # all exact
    report = engine.compute(home)
    lines = [f"scene {path}: {len(scene.parts)} parts", f"  {'part':<14} {'convex solids':>13}"]
    lines += [f"  {part.name:<14} {len(part.solids):>13}" for part in scene.parts]
    base = np.array2string(scene.base_pose[:3, 3], precision=3, suppress_small=True)
    carried = "no payload"
    if scene.payload is not None:
        size = " x ".join(f"{v:.3f}" for v in scene.payload.size)
        carried = f"payload {scene.payload.name} {size} m"
    lines += [
        f"robot {robot.name} base at {base} m (world); {carried}",
        f"home pose clearance (m), {len(engine.names)} monitored pairs:",
    ]
    for part, (pair, distance) in report.per_part(scene.part_names).items():
        lines.append(f"  {part:<14} {distance:9.4f}  ({pair})")
    pair, distance = report.minimum()
    free = distance > 0.0
    verdict = "free of collision" if free else "IN COLLISION"
    lines.append(f"home pose {verdict}: nearest pair {pair} at {distance:.4f} m")
    return "\n".join(lines), free


def simulate(args: argparse.Namespace) -> tuple[str, int]:
    """Run the scenario; write the result files; the summary table and the exit code."""
    check_fps(args.fps, "--fps")
    if args.via:
        as_wait("--timeout", args.timeout)
    figures = None if args.no_figures else _figures()
    pictures = _pictures() if args.animate else None
    scenario = Scenario.from_yaml(args.config)
    methods = ["qp", "working-set"] if args.method == "both" else [args.method]
    remote = _remote(args, scenario, methods) if args.via else None
    with result_folder(Path(args.out), "simulate", args.force, names=FLAGS) as staging:
        start, runs = run_scenario(scenario, methods, args.solver, _progress(args.quiet), remote)
        robot = scenario.robot
        verdicts = [judge(run, robot, scenario) for run in runs]
        summary = summarize(runs, verdicts, start, scenario)
        write(staging, runs, summary, robot)
        if figures is not None:
            distances = scenario.ik_config.distances
            figures(runs, robot, distances.safety_distance, distances.detection_distance, staging)
        drawn = [] if pictures is None else pictures(staging, args.fps)
    table = summary_table(summary)
    if drawn:
        table += "\npictures: " + ", ".join(str(Path(args.out) / p.name) for p in drawn)
    failed = [
        f"{run.method}: {v.first_problem()}"
        for run, v in zip(runs, verdicts, strict=True)
        if not v.ok
    ]
    if failed:
        return table + "\n" + "\n".join(f"dampath: task not followed: {f}" for f in failed), 1
    return table, 0


def job(args: argparse.Namespace) -> tuple[str, int]:
    """Run a job; write summary.json and trajectory.npz; the per-segment table and the
    exit code."""
    check_fps(args.fps, "--fps")
    viewer = _job_viewer() if args.animate else None
    loaded = Job.from_yaml(args.config)
    methods = ["qp", "working-set"] if args.method == "both" else [args.method]
    with result_folder(Path(args.out), "job", args.force, names=FLAGS) as staging:
        start, stages = run_job(loaded, methods, _progress(args.quiet))
        summary = summarize_job(loaded, start, stages)
        write_job(staging, stages, summary)
        if viewer is not None:
            (staging / "viewer.html").write_text(viewer(staging, args.fps), "utf-8")
    table = job_table(summary)
    failed = [
        f"{row['name']} ({method}): {m['first_problem']}"
        for row in summary["stages"]
        for method, m in row["methods"].items()
        if not m["ok"]
    ]
    if failed:
        return table + "\n" + f"dampath: job not done: {failed[0]} ({len(failed)} stage runs)", 1
    return table, 0


def plan(args: argparse.Namespace) -> tuple[str, int]:
    """Plan and verify a job (``dampath.planning``); write its folder; exit 1 when the
    plant is infeasible or the search's budget is spent (plan.json and report.md then say
    what blocked)."""
    from dampath.plan import PlanConfig
    from dampath.plan_files import plan_files, write_plan
    from dampath.plan_mount import nearest, place

    path = as_path(args.config)
    config = validate(PlanConfig, read_yaml(path), str(path))
    note = (lambda text: None) if args.quiet else _note
    first = nearest(config, path, note, _progress(args.quiet))
    out = Path(args.out)
    writes = plan_files(first)
    with result_folder(out, "plan", args.force, names=FLAGS, writes=writes) as staging:
        planning, outcome = place(first)
        written = write_plan(staging, out, planning, outcome)
    text = (out / "report.md").read_text("utf-8").rstrip()
    text += "\nwritten: " + ", ".join(str(out / name) for name in written)
    if outcome.budget_spent:
        return text + "\ndampath: no plan within the search's budget (report.md)", 1
    if not outcome.ok:
        return text + "\ndampath: plan infeasible (report.md says what blocked)", 1
    return text, 0


def _note(text: str) -> None:
    print(f"dampath plan: {text}", file=sys.stderr, flush=True)


def job_table(summary: dict) -> str:
    """Per segment and for the whole job: worst error, clearance, violations, agreement."""
    head = f"{'segment':<16} {'ticks':>7} {'error mm':>9} {'deg':>7} {'clear mm':>9} "
    head += f"{'limits':>6} {'coll.':>5} {'unsolved':>8} {'same set':>9}  verdict"
    lines = [head]
    for name, g in [*summary["segments"].items(), ("whole job", summary)]:
        ticks = max(m["ticks"] for m in g["methods"].values())
        same = g.get("fraction_same_sets")
        lines.append(
            f"{name:<16} {ticks:>7} {1e3 * g['max_position_error_m']:>9.3f} "
            f"{np.rad2deg(g['max_orientation_error_rad']):>7.4f} "
            f"{1e3 * g['min_clearance_m']:>9.2f} {g['joint_limit_violations']:>6} "
            f"{g['collisions']:>5} {g['unsolved_ticks']:>8} "
            f"{'-' if same is None else f'{100 * same:.2f} %':>9}  {'ok' if g['ok'] else 'FAILED'}"
        )
    return "\n".join(lines)


def bench(args: argparse.Namespace) -> str:
    """Run the tick benchmark; write its files; its table."""
    from dampath.bench import harness

    if args.ticks is not None and args.ticks < 10:
        raise ScenarioError(f"--ticks must be at least 10, got {args.ticks}")
    readme = Path(args.readme) if args.readme else None
    result = harness.run(
        Path(args.config), args.ticks, Path(args.out), readme, not args.no_scaling, args.force,
        names=FLAGS,
    )  # fmt: skip
    return harness.table(result) + f"\nwrote {Path(args.out) / 'latest.json'}"


def _figures():
    """The figure writer, or a one-line error before the run when matplotlib is missing."""
    try:
        from dampath.plots import all_figures
    except ImportError as exc:
        raise ScenarioError(
            f"figures need matplotlib ({exc.name} is missing): pip install 'dampath[cli]', "
            f"or pass --no-figures"
        ) from None
    return all_figures


def _remote(args: argparse.Namespace, scenario: Scenario, methods: list[str]):
    """``simulate --via``: the service at ``args.via``, checked to serve this scenario with
    this method and backend (before anything runs), as a solver for the run's ticks."""
    client = _service("client")
    service = client.Client(args.via, args.timeout)
    info = service.server
    client.check_serves(info, scenario.digest(), scenario.source.name, methods, args.solver)
    return lambda local: client.Remote(service, local)


def _service(module: str):
    """``dampath.service`` or ``dampath.client``, or a one-line error when the service
    extra is missing."""
    try:
        return importlib.import_module(f"dampath.{module}")
    except ImportError as exc:
        raise ScenarioError(
            f"the service needs the service extra ({exc.name} is missing): "
            f"pip install 'dampath[service]'"
        ) from None


def serve(args: argparse.Namespace) -> str:
    """Write CURVE keys, or answer requests until SIGINT or SIGTERM; the closing line. A
    signal is noted, never raised (:class:`Stopping`): at any moment it ends the command
    at its next step, with the closing line and exit code 0."""
    stopping = getattr(args, "stopping", None) or Stopping()
    service = _service("service")
    if args.keygen:
        written = service.keygen(Path(args.keygen))
        return "\n".join(f"wrote {path}" for path in written)
    if args.config is None:
        raise ScenarioError("serve needs a scenario file (or --keygen DIR)")
    if args.cpu is not None:
        pin_to_cpu(args.cpu)
    print(f"dampath serve: loading {args.config}", flush=True)
    server = None
    try:
        if not stopping.signal:
            scenario = Scenario.from_yaml(args.config)
        if not stopping.signal:
            server = service.Server(
                scenario.robot,
                scenario.scene,
                scenario.ik_config,
                args.method,
                args.solver,
                args.bind,
                name=scenario.source.name,
                rate_hz=scenario.config.rate_hz,
                allow_remote=args.allow_remote,
                keys=Path(args.keys) if args.keys else None,
                max_clients=args.max_clients,
                names=FLAGS,
            )
        if not stopping.signal:
            backend = server.info["backend"] or "its own solver"
            print(f"dampath serve: {scenario.source.name}, {args.method} ({backend}), ready at "
                  f"{server.address}", flush=True)  # fmt: skip
            server.serve(lambda: bool(stopping.signal), spin=args.spin)
    finally:
        if server is not None:
            server.close()
    why = f"stopped by {stopping.signal}" if stopping.signal else "stopped"
    if server is None:
        return f"dampath serve: {why} before serving"
    return (
        f"dampath serve: {why} after {server.requests} requests ({server.errors} errors) "
        f"from {server.opened} clients"
    )


class Stopping:
    """SIGINT and SIGTERM noted, not raised (``dampath serve``): ``signal`` is the name of
    the first one (None before). A handler that raised could do so anywhere: inside a
    finaliser (``Exception ignored``) or before a ``try`` (exit 143)."""

    def __init__(self, early: Sequence[int] = ()) -> None:
        self.signal: str | None = None
        self._early = early  # what dampath.launch noted before the library loaded
        self._saved: list[object] = []

    def note(self, signum: int, frame: object) -> None:
        self.signal = self.signal or signal.Signals(signum).name

    def __enter__(self) -> Stopping:
        self._saved = [signal.signal(s, self.note) for s in (signal.SIGINT, signal.SIGTERM)]
        if self._early:  # read once the handlers are set: nothing falls between
            self.note(self._early[0], None)
        return self

    def __exit__(self, *exc: object) -> None:
        for sent, previous in zip((signal.SIGINT, signal.SIGTERM), self._saved, strict=True):
            signal.signal(sent, previous)  # type: ignore[arg-type]


def pin_to_cpu(cpu: int) -> None:
    """Run this process, and the threads it starts (ZeroMQ's I/O thread), on CPU ``cpu``."""
    allowed = sorted(os.sched_getaffinity(0))
    if cpu not in allowed:
        raise ScenarioError(f"--cpu {cpu} is not one of this process's CPUs {allowed}")
    os.sched_setaffinity(0, {cpu})


def _pictures(command: bool = False):
    """The pictures' writer into a folder (``animate.write_pictures``), or with ``command``
    the ``dampath animate`` command's; a one-line error when the viewer extra is missing."""
    try:
        from dampath.animate import animate, write_pictures
    except ImportError as exc:
        raise ScenarioError(
            f"animations need the viewer extra ({exc.name} is missing): "
            f"pip install 'dampath[viewer]'"
        ) from None
    return animate if command else write_pictures


def _job_viewer():
    """A job folder's viewer.html text, or a one-line error when the viewer extra is
    missing."""
    try:
        from dampath.viewer import job_page
    except ImportError as exc:
        raise ScenarioError(
            f"the viewer needs the viewer extra ({exc.name} is missing): "
            f"pip install 'dampath[viewer]'"
        ) from None
    return job_page


def animate(args: argparse.Namespace) -> str:
    """viewer.html and the animation of a run folder; the files written."""
    check_fps(args.fps, "--fps")
    written = _pictures(command=True)(Path(args.folder), args.fps)
    return "\n".join(f"wrote {path}" for path in written)


def _progress(quiet: bool):
    """A tqdm bar per method on stderr; none when quiet or when tqdm is not installed."""
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return lambda method, ticks: tqdm(
        total=ticks, desc=method, disable=quiet, file=sys.stderr, mininterval=1.0
    )


def summary_table(summary: dict) -> str:
    """The summary as a readable table."""
    rows = [
        ("ticks", f"{summary['ticks']} at {summary['rate_hz']:g} Hz ({summary['duration_s']:g} s)")
    ]
    start = summary["start"]
    rows += [
        ("start: W(0)", f"{start['working_set']} {start['working_set_names']}"),
        ("start: conditions (7) (8) (10)", "hold" if start["conditions_hold"] else "do NOT hold"),
        ("start: |Z_w grad H|", f"{start['projected_gradient']:.2e}"),
        ("start: reduced Hessian min eig", f"{start['second_order_min_eigenvalue']:.3e}"),
    ]
    for method, m in summary["methods"].items():
        rows += [
            (f"{method}: max position error", f"{m['max_position_error_m'] * 1e3:.4f} mm"),
            (
                f"{method}: max orientation error",
                f"{np.rad2deg(m['max_orientation_error_rad']):.5f} deg",
            ),
            (f"{method}: min clearance", f"{m['min_clearance_m'] * 1e3:.1f} mm"),
            (
                f"{method}: limit violations / collisions",
                f"{m['joint_limit_violations']} / {m['collisions']}",
            ),
            (f"{method}: working-set transitions", _sets(m["working_set_transitions"])),
            (f"{method}: by name", _sets(m["working_set_transitions_by_name"])),
            (f"{method}: tick median / p99 / max", _tick_times(m["tick_time_us"])),
        ]
    if "agreement" in summary:
        a = summary["agreement"]
        rows += [
            ("agreement: same active set", f"{100 * a['fraction_same_sets']:.2f} % of ticks"),
            ("agreement: max |qdot_QP - qdot_WS|", f"{a['max_velocity_difference']:.2e}"),
            ("agreement: max |q_QP - q_WS|", f"{a['max_divergence']:.2e}"),
        ]
    rows.append(("verdict", "ok" if summary["ok"] else "FAILED"))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def _tick_times(t: dict) -> str:
    return (
        f"{t['median']:.0f} / {t['p99']:.0f} / {t['max']:.0f} us; {t['overruns']} ticks over "
        f"the {t['period']:.0f} us period"
    )


def _sets(sequence: list[list[int]]) -> str:
    text = " -> ".join("(" + ",".join(map(str, s)) + ")" for s in sequence)
    return text if len(text) < 200 else text[:197] + "..."


#: What --force does (docs/decisions.md, "Results folders").
FORCE_HELP = (
    "write into a folder that holds other files too: they stay, only dampath's own are "
    "replaced (a file of a name dampath writes that is not dampath's is still refused)"
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dampath", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"dampath {dampath.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    robot = commands.add_parser("robot", help="inspect a robot model")
    robot_commands = robot.add_subparsers(dest="robot_command", required=True)
    for name, text in (("info", "joints, limits and tool frame"), ("urdf", "print as URDF")):
        sub = robot_commands.add_parser(name, help=text)
        sub.add_argument("robot", help="kaerot, or a path to a .urdf file")
        sub.add_argument("--tool-frame", help="tool frame name (URDF robots)")
    scene = commands.add_parser("scene", help="inspect a scene file")
    scene_commands = scene.add_subparsers(dest="scene_command", required=True)
    check = scene_commands.add_parser("check", help="validate; print parts and home clearance")
    check.add_argument("path", help="scene YAML file, e.g. configs/channel_head.yaml")
    check.add_argument(
        "--robot", default="kaerot", help="kaerot, or a .urdf file (default: kaerot)"
    )
    check.add_argument("--tool-frame", help="tool frame name (URDF robots)")
    run = commands.add_parser("simulate", help="run a scenario; write results and figures")
    run.add_argument("config", help="scenario YAML file, e.g. configs/nozzle_dam.yaml")
    run.add_argument("--method", choices=("qp", "working-set", "both"), default="qp")
    run.add_argument(
        "--solver",
        help=f"QP backend (installed: {', '.join(qpsolvers.available_solvers)}; default: the "
        "IK file's)",
    )
    run.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    run.add_argument("--out", default="results", help="output folder (default: results)")
    run.add_argument("--force", action="store_true", help=FORCE_HELP)
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--animate", action="store_true", help="also write viewer.html, animation")
    run.add_argument("--via", metavar="ADDRESS", help="tick through dampath serve at ADDRESS")
    run.add_argument("--timeout", type=float, default=5.0, help="s per request with --via (5)")
    run.add_argument("--fps", type=float, default=25.0, help="animation frames per second (25)")
    work = commands.add_parser(
        "job", help="run a job of stages (a planned install.yaml); write results"
    )
    work.add_argument(
        "config", help="job YAML file, e.g. configs/jobs/westinghouse_51/install.yaml"
    )
    work.add_argument("--method", choices=("qp", "working-set", "both"), default="both")
    work.add_argument("--out", default="results/job", help="output folder (default: results/job)")
    work.add_argument("--force", action="store_true", help=FORCE_HELP)
    work.add_argument("--quiet", action="store_true", help="no progress bars")
    work.add_argument("--animate", action="store_true", help="also write viewer.html (3-D)")
    work.add_argument("--fps", type=float, default=25.0, help="viewer frames per second (25)")
    planner = commands.add_parser(
        "plan", help="plan and verify a dam job for a plant (PLAN.yaml); write the job files"
    )
    planner.add_argument("config", help="plan YAML file, e.g. configs/plans/westinghouse_51.yaml")
    planner.add_argument(
        "--out", default="results/plan", help="output folder (default: results/plan)"
    )
    planner.add_argument("--force", action="store_true", help=FORCE_HELP)
    planner.add_argument("--quiet", action="store_true", help="no progress notes or bars")
    pictures = commands.add_parser("animate", help="viewer.html and animation of a run folder")
    pictures.add_argument("folder", help="a folder written by dampath simulate")
    pictures.add_argument("--fps", type=float, default=25.0, help="frames per second (25)")
    service = commands.add_parser("serve", help="the IK service, one tick per request")
    service.add_argument("config", nargs="?", help="scenario YAML file")
    service.add_argument("--method", choices=("qp", "working-set"), default="qp")
    service.add_argument("--solver", help="QP backend (default: the IK file's)")
    service.add_argument("--bind", help="ipc://PATH or tcp://HOST:PORT (default: ipc, per user)")
    service.add_argument("--allow-remote", action="store_true", help="bind beyond loopback")
    service.add_argument("--keys", metavar="DIR", help="CURVE keys of --keygen")
    service.add_argument("--keygen", metavar="DIR", help="write CURVE key pairs into DIR, exit")
    service.add_argument("--max-clients", type=int, default=8, help="sessions at once (8)")
    service.add_argument("--cpu", type=int, help="pin the server (and its I/O thread) to a CPU")
    service.add_argument(
        "--spin", type=float, default=0.0, help="s to poll without sleeping after a reply (0)"
    )
    bench = commands.add_parser("bench", help="time the tick against Pink and the native floor")
    bench.add_argument("config", nargs="?", default="configs/nozzle_dam.yaml", help="scenario")
    bench.add_argument(
        "--ticks", type=int, default=None, help="consecutive states (default: the whole path)"
    )
    bench.add_argument("--out", default="benchmarks/results", help="folder for latest.json, plots")
    bench.add_argument(
        "--readme", default=None, help="a README whose bench section to update (none by default)"
    )
    bench.add_argument("--no-scaling", action="store_true", help="skip the scaling studies")
    bench.add_argument("--force", action="store_true", help=FORCE_HELP)
    return parser


def run(args: argparse.Namespace) -> tuple[str, int]:
    """Execute the parsed command; return what it prints and the exit code."""
    if args.command == "robot":
        robot = robot_from_argument(args.robot, args.tool_frame)
        text = robot_info(robot) if args.robot_command == "info" else to_urdf(robot).rstrip()
        return text, 0
    if args.command == "scene":
        text, free = scene_check(args.path, args.robot, args.tool_frame)
        return text, 0 if free else 1
    if args.command == "simulate":
        return simulate(args)
    if args.command == "job":
        return job(args)
    if args.command == "plan":
        return plan(args)
    if args.command == "bench":
        return bench(args), 0
    if args.command == "animate":
        return animate(args), 0
    if args.command == "serve":
        return serve(args), 0
    raise AssertionError(f"unhandled command {args.command}")  # argparse rejects others


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that a run unwinds as on Ctrl-C."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def main(argv: Sequence[str] | None = None, early: Sequence[int] = ()) -> int:
    """Run the command; one line on stderr and a non-zero exit code on any failure: 2 for
    an error, 130 for Ctrl-C, 143 for SIGTERM. ``serve`` notes both signals instead
    (:class:`Stopping`) and ends with its closing line and 0. ``early``: the signals that
    :mod:`dampath.launch` noted while the library loaded, which count as if they came
    now."""
    args = build_parser().parse_args(argv)
    if threading.current_thread() is not threading.main_thread():
        return _run(args)  # signals are the main thread's
    if args.command == "serve":
        with Stopping(early) as args.stopping:
            return _run(args)
    previous = [
        signal.signal(signal.SIGTERM, _terminate),
        signal.signal(signal.SIGINT, signal.default_int_handler),
    ]
    try:
        if early:  # before the command started: it ends as it would have on the signal
            raise Terminated if early[0] == signal.SIGTERM else KeyboardInterrupt
        return _run(args)
    except KeyboardInterrupt:
        print("dampath: interrupted; no results written", file=sys.stderr)
        return 130
    except Terminated:
        print("dampath: terminated; no results written", file=sys.stderr)
        return 143
    finally:
        signal.signal(signal.SIGTERM, previous[0])  # type: ignore[arg-type]
        signal.signal(signal.SIGINT, previous[1])  # type: ignore[arg-type]


def _run(args: argparse.Namespace) -> int:
    """Run the parsed command: its text on stdout, or one line on stderr; the exit code."""
    try:
        text, code = run(args)
    except (DampathError, OSError) as exc:  # OSError: a file that cannot be written
        print(f"dampath: error: {clip(' '.join(str(exc).split()), MESSAGE_LIMIT)}", file=sys.stderr)
        return 2
    print(text)
    return code


if __name__ == "__main__":
    sys.exit(main())
