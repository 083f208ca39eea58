"""Bad input of every class gets a typed, one-line error; every tick keeps its contract; the
command line never leaves a result that lies. The catalogue is ``docs/robustness.md``."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import qpsolvers
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dampath
from conftest import CONFIGS
from dampath import ConfigError, DampathError, IKConfig, InputError, StepStatus
from dampath.errors import MESSAGE_LIMIT, RobotModelError
from dampath.methods import make
from dampath.qp import ROW_TOLERANCE
from dampath.report import finite
from dampath.results import STAGING, result_folder
from dampath.robots import KaerotOptions
from dampath.scenario import Scenario, make_solver
from dampath.task import pose_error

BACKENDS = [b for b in ("daqp", "proxqp", "osqp", "quadprog") if b in qpsolvers.available_solvers]
SHIPPED = ("nozzle_dam.yaml", "channel_head.yaml", "dam_segment.yaml", "ik.yaml")


def one_line(error: BaseException) -> None:
    text = str(error)
    assert "\n" not in text and 0 < len(text) <= MESSAGE_LIMIT, text


def shipped_copy(tmp_path, edit=None, name=None):
    """The shipped scenario and the files it names in ``tmp_path``; ``edit(name, data)``
    may change any of them first. Returns the scenario's path."""
    for file in SHIPPED:
        data = yaml.safe_load((CONFIGS / file).read_text())
        if edit is not None:
            edit(file, data)
        (tmp_path / file).write_text(yaml.safe_dump(data))
    return tmp_path / (name or "nozzle_dam.yaml")


# --- reading files ---------------------------------------------------------------------

BAD_FILES = {
    "not UTF-8 in a comment": b"# caf\xe9\nbowl: 1\n",
    "binary": bytes(range(256)) * 4,
    "nested 20000 deep": b"a: " + b"[" * 20000 + b"]" * 20000,
    "nested as mappings": b"".join(b"  " * k + b"k:\n" for k in range(200)),
    "alias bomb": (
        "a: &a [x,x,x,x,x,x,x,x,x]\n"
        + "".join(
            f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 9)}]\n"
            for i in range(9)
        )
    ).encode(),
    "larger than 1 MB": b"a: [" + b"1, " * 400_000 + b"1]\n",
    "a list at the top": b"- 1\n- 2\n",
    "empty": b"",
    "a repeated key": b"rate_hz: 100\nrate_hz: 1000\n",
    "broken YAML": b"key: [unclosed\n",
    "a tab in the indentation": b"a:\n\tb: 1\n",
}


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
@pytest.mark.parametrize(
    "load",
    [dampath.load_scene, IKConfig.from_yaml, Scenario.from_yaml],
    ids=["scene", "ik", "scenario"],
)
def test_bad_files_give_one_short_line(tmp_path, kind, load):
    path = tmp_path / "bad.yaml"
    path.write_bytes(BAD_FILES[kind])
    start = time.perf_counter()
    with pytest.raises(ConfigError) as error:
        load(path)
    assert time.perf_counter() - start < 5.0  # bounded work, not a hang
    one_line(error.value)


@pytest.mark.parametrize("path", [5, None, CONFIGS, CONFIGS / "missing.yaml"])
def test_a_path_that_is_no_file(path):
    with pytest.raises(ConfigError) as error:
        dampath.load_scene(path)
    one_line(error.value)


# --- values refused at the edge ----------------------------------------------------------

NAN, INF = float("nan"), float("inf")
EDGE_VALUES = [
    ("channel_head.yaml", ("robot", "base_xyz", 0), NAN, "robot.base_xyz"),
    ("channel_head.yaml", ("robot", "base_rpy", 2), INF, "robot.base_rpy"),
    ("dam_segment.yaml", ("xyz", 1), NAN, "payload.xyz"),
    ("dam_segment.yaml", ("rpy", 0), -INF, "payload.rpy"),
    ("dam_segment.yaml", ("size", 0), 1e9, "payload.size"),
    ("nozzle_dam.yaml", ("rate_hz",), 1e7, "rate_hz"),
    ("nozzle_dam.yaml", ("rate_hz",), 0.01, "rate_hz"),
    ("ik.yaml", ("objective", "potential_points", 0, "xyz"), [NAN, 0, 0], "potential_points.0.xyz"),
    ("channel_head.yaml", ("geometry", "nozzle", "ring", "width"), 1e9, "ring.width"),
    ("channel_head.yaml", ("geometry", "nozzle", "ring", "depth"), 5.0, "nozzle.ring"),
    ("channel_head.yaml", ("geometry", "facet_tolerance"), 1e-9, "facet_tolerance"),
    ("channel_head.yaml", ("robot", "home", 1), 3.0, "robot.home"),
    ("nozzle_dam.yaml", ("start", "seed", 4), -3.0, "start.seed"),
    ("nozzle_dam.yaml", ("start", "settle_time"), 1e9, "start.settle_time"),
    ("nozzle_dam.yaml", ("path", 1, "time"), 1e9, "path.1.time"),
    ("ik.yaml", ("distances", "detection_distance"), 0.01, "detection_distance"),
    ("ik.yaml", ("solver", "max_iterations"), 0, "solver.max_iterations"),
    ("ik.yaml", ("task", "gain"), -1.0, "task.gain"),
]


def set_leaf(data, keys, value):
    for key in keys[:-1]:
        data = data[key]
    data[keys[-1]] = value


@pytest.mark.parametrize(("file", "keys", "value", "named"), EDGE_VALUES, ids=lambda v: str(v))
def test_values_outside_their_range_are_refused_naming_the_field(
    tmp_path, file, keys, value, named
):
    def edit(name, data):
        if name == file:
            set_leaf(data, keys, value)

    with pytest.raises(DampathError) as error:
        Scenario.from_yaml(shipped_copy(tmp_path, edit))
    one_line(error.value)
    assert named.split(".")[-1] in str(error.value), str(error.value)


def numeric_leaves(data, prefix=()):
    if isinstance(data, dict):
        for key, value in data.items():
            yield from numeric_leaves(value, (*prefix, key))
    elif isinstance(data, list):
        for k, value in enumerate(data):
            yield from numeric_leaves(value, (*prefix, k))
    elif isinstance(data, int | float) and not isinstance(data, bool):
        yield prefix


LEAVES = [
    (f, keys) for f in SHIPPED for keys in numeric_leaves(yaml.safe_load((CONFIGS / f).read_text()))
]


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.sampled_from(LEAVES), st.sampled_from([NAN, INF, -INF, -1.0, 0.0, 1e9]))
def test_config_fuzz_gives_a_config_error_or_a_valid_tick(tmp_path_factory, leaf, value):
    """Each numeric leaf of each shipped file set to a bad value: the scenario is refused
    with a typed one-line error, or it loads and its solvers tick without a traceback."""
    folder = tmp_path_factory.mktemp("fuzz")
    file, keys = leaf

    def edit(name, data):
        if name == file:
            set_leaf(data, keys, value)

    try:
        scenario = Scenario.from_yaml(shipped_copy(folder, edit))
    except DampathError as error:
        one_line(error)
        return
    for method in ("qp", "working-set"):
        solver = make_solver(scenario, method)
        q = np.array(scenario.config.start.seed)
        pose, twist = scenario.path.at(0.0)
        try:  # a seed moved far from the first pose makes it a target too far to take
            result = solver.step(q, twist, scenario.dt, target=pose)
        except InputError as error:
            one_line(error)
            assert "from the tool" in str(error)
            continue
        assert np.isfinite(result.qdot).all()


# --- the tick's contract -------------------------------------------------------------------


@pytest.fixture(scope="module")
def solvers():
    """Every backend and the working-set method, in the channel head and in free space."""
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    out = {f"qp-{b}": make_solver(scenario, "qp", b) for b in BACKENDS}
    out["working-set"] = make_solver(scenario, "working-set")
    for b in BACKENDS:
        config = IKConfig.model_validate({"solver": {"name": b}})
        out[f"free qp-{b}"] = dampath.VelocityIK(dampath.kaerot(), None, config)
    out["free working-set"] = dampath.WorkingSetIK(dampath.kaerot())
    return out


SEED = np.array(yaml.safe_load((CONFIGS / "nozzle_dam.yaml").read_text())["start"]["seed"])


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(1e-4, 0.05),
    st.sampled_from([0.0, 0.3, 3.0]),
    st.booleans(),
)
def test_step_keeps_its_contract(solvers, seed, dt, speed, with_target):
    """Finite qdot; solved means the rows hold at the predicted step (the limits and the
    distances) and the task is met; a stop is qdot = 0."""
    rng = np.random.default_rng(seed)
    near = rng.random() < 0.5  # near the demo's start (ticks solved), or anywhere
    for name, solver in solvers.items():
        robot = solver.robot
        q = robot.random_configuration(rng)
        if near:
            q = np.clip(
                SEED + rng.normal(scale=0.02, size=8), robot.limits.lower, robot.limits.upper
            )
        twist = rng.normal(scale=speed, size=6)
        target = robot.fk(q + rng.normal(scale=0.02, size=robot.n)) if with_target else None
        if isinstance(solver, dampath.WorkingSetIK):
            solver.reset()
        result = solver.step(q, twist, dt, target=target)
        p, qdot = result.problem, result.qdot
        assert np.isfinite(qdot).all() and isinstance(result.status, StepStatus)
        tolerance = ROW_TOLERANCE.get(getattr(solver, "solver", ""), 1e-9)
        slack = tolerance * (1.0 + np.abs(p.rows.h))
        moving = (StepStatus.SOLVED, StepStatus.TASK_RELAXED, StepStatus.RECOVERING)
        assert np.all(np.abs(qdot) <= solver.velocity), name  # never faster than the limits
        if result.status in moving:
            assert np.all(p.rows.G @ qdot <= p.rows.h + slack), name
        if result.status is StepStatus.SOLVED:
            assert np.all(np.abs(p.J @ qdot - p.b) <= tolerance * (1.0 + np.abs(p.b))), name
            inside = (q >= robot.limits.lower) & (q <= robot.limits.upper)
            q_next = q + dt * qdot
            margin = dt * tolerance * 10
            assert np.all(q_next[inside] >= robot.limits.lower[inside] - margin), name
            assert np.all(q_next[inside] <= robot.limits.upper[inside] + margin), name
            report = p.distances
            if report is None:  # free space: no distance rows
                continue
            ahead = report.contact_distance + dt * (report.rows @ qdot)
            safety = solver.config.distances.safety_distance
            gain = solver.config.distances.gain
            allowed = report.contact_distance + gain * (safety - report.contact_distance)
            reach = np.abs(report.rows) @ solver.velocity  # inside d_s: away at most half that
            allowed = np.minimum(allowed, report.contact_distance + dt * 0.5 * reach)
            assert np.all(
                ahead >= np.minimum(allowed, report.contact_distance) - 1e-9 - dt * tolerance
            ), name
        if result.status not in moving:
            assert np.array_equal(qdot, np.zeros(robot.n)), name


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((np.full(6, 1e155), 1e-3), "xdot_d must be at most"),
        ((np.zeros(6), 10.0), "dt must be between"),
        ((np.zeros(6), 1e-9), "dt must be between"),
        ((np.zeros(6), "fast"), "dt must be a real number"),
        (([0, 0, 0, 0, 0], 1e-3), r"xdot_d must have shape \(6,\)"),
    ],
)
@pytest.mark.parametrize("name", ["qp-daqp", "qp-osqp", "working-set"])
def test_out_of_range_tick_inputs_are_refused(solvers, name, args, message):
    if name not in solvers:
        pytest.skip(f"{name} is not installed")
    solver = solvers[name]
    with pytest.raises(InputError, match=message) as error:
        solver.step(solver.robot.neutral(), *args)
    one_line(error.value)


def test_a_backend_that_raises_gives_a_status_not_a_traceback(solvers, monkeypatch):
    solver = solvers["qp-daqp"]

    def broken(*args, **kwargs):
        raise RuntimeError("backend failure")

    monkeypatch.setattr(dampath.qp.kernels, "daqp_solve", broken)  # DAQP, from C or not
    result = solver.step(solver.robot.neutral(), np.zeros(6), 1e-3)
    assert result.status is StepStatus.INFEASIBLE and np.array_equal(result.qdot, np.zeros(8))


def test_the_working_set_restarts_when_the_carried_set_is_degenerate(kaerot):
    """Carry every joint's two limits into W: J_ew is rank deficient. The tick is solved
    from an empty W instead, and agrees with the QP."""
    qp, ws = dampath.VelocityIK(kaerot), dampath.WorkingSetIK(kaerot)
    q = kaerot.neutral()
    ws.reset(range(1, 17))
    problem = qp.build(q, np.zeros(6), 1e-3)
    a, b = qp.solve(problem), ws.solve(problem)
    assert a.status is StepStatus.SOLVED and b.status is StepStatus.SOLVED
    assert np.allclose(a.qdot, b.qdot, atol=1e-9) and list(a.active) == list(b.active)


# --- models and small misuses ---------------------------------------------------------------

URDF = """<robot name="r">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="{kind}"><parent link="base"/><child link="a"/><axis xyz="{axis}"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>{mimic}</joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <origin xyz="0.5 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


@pytest.mark.parametrize(
    ("kind", "axis", "mimic", "message"),
    [
        ("revolute", "0 0 1", '<mimic joint="j2"/>', "mimics 'j2'"),
        ("revolute", "0 0 0", "", "not a direction"),
        ("prismatic", "nan 0 1", "", "not a direction"),
        ("continuous", "0 0 1", "", "only 1-dof revolute or prismatic"),
        ("floating", "0 0 1", "", "only 1-dof revolute or prismatic"),
    ],
)
def test_urdfs_dampath_cannot_control_are_refused(tmp_path, kind, axis, mimic, message):
    path = tmp_path / "r.urdf"
    path.write_text(URDF.format(kind=kind, axis=axis, mimic=mimic))
    with pytest.raises(RobotModelError, match=message) as error:
        dampath.Robot.from_urdf(path, tool_frame="b")
    one_line(error.value)


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (
            lambda: dampath.Robot.from_urdf(5, tool_frame="tool"),
            RobotModelError,
            "must be a file name",
        ),
        (
            lambda: dampath.Robot.from_urdf(dampath.robots.KAEROT_URDF, tool_frame=None),
            RobotModelError,
            "tool_frame",
        ),
        (
            lambda: dampath.Robot.from_urdf(dampath.robots.KAEROT_URDF, tool_frame="base"),
            RobotModelError,
            "fixed to the base",
        ),
        (
            lambda: dampath.Robot.from_urdf(
                dampath.robots.KAEROT_URDF, tool_frame="tool", locked_joints=["elbow"]
            ),
            RobotModelError,
            "no joint 'elbow'",
        ),
        (lambda: KaerotOptions(tool_xyz=(NAN, 0.0, 0.25)), RobotModelError, "tool_xyz"),
        (lambda: KaerotOptions(mount_rpy=(0.0, INF, 0.0)), RobotModelError, "mount_rpy"),
        (
            lambda: KaerotOptions(link_radius={"link3": NAN}),
            RobotModelError,
            "link_radius.link3",
        ),
        (
            lambda: dampath.WorkingSetIK(dampath.kaerot()).reset(["x"]),
            InputError,
            "integer row ids",
        ),
        (
            lambda: dampath.WorkingSetIK(dampath.kaerot()).reset([1.5]),
            InputError,
            "integer row ids",
        ),
        (lambda: dampath.VelocityIK(dampath.kaerot(), limits=[object()]), InputError, "limits"),
        (lambda: dampath.VelocityIK(dampath.kaerot(), objectives=[3]), InputError, "objectives"),
        (lambda: dampath.kaerot().fk_base("eight"), InputError, "q must hold real numbers"),
        (
            lambda: dampath.kaerot().fk_base(np.ma.array(np.zeros(8), mask=[1] + [0] * 7)),
            InputError,
            "q has masked entries",
        ),
        (
            lambda: dampath.kaerot().check_within_limits(["0.25"] * 8, "field 'robot.home'"),
            ConfigError,
            "robot.home' must hold real numbers",
        ),
        (
            lambda: dampath.WorkingSetIK(dampath.kaerot()).second_order(np.zeros(8), [2.7]),
            InputError,
            "integer row ids",
        ),
        (
            lambda: pose_error(np.eye(4), np.full((4, 4), np.nan)),
            InputError,
            "target must be a finite 4x4 pose",
        ),
        (lambda: pose_error([[1, 0], [0, 1]], np.eye(4)), InputError, "pose"),
        (
            lambda: make(dampath.kaerot(), None, IKConfig(), "working_set"),
            ConfigError,
            "method 'working_set' is not one of qp, working-set",
        ),
    ],
)
def test_small_misuses_give_dampath_errors(call, error, message):
    with pytest.raises(error, match=message) as raised:
        call()
    one_line(raised.value)


def test_a_one_joint_urdf_ticks(tmp_path):
    path = tmp_path / "one.urdf"
    path.write_text(
        URDF.format(kind="revolute", axis="0 0 1", mimic="").replace(
            '<joint name="j2" type="revolute">', '<joint name="j2" type="fixed">'
        )
    )
    robot = dampath.Robot.from_urdf(path, tool_frame="b")
    assert robot.n == 1 and robot.jacobian_base(np.zeros(1)).shape == (6, 1)
    for solver in (dampath.VelocityIK(robot), dampath.WorkingSetIK(robot)):
        result = solver.step(np.zeros(1), np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0]), 1e-3)
        assert np.isfinite(result.qdot).all() and result.qdot.shape == (1,)


# --- the command line -------------------------------------------------------------------------


def run_cli(*args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "dampath.cli", *args], capture_output=True, text=True, **kwargs
    )


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize(
    "kind", ["not UTF-8 in a comment", "alias bomb", "a repeated key", "empty"]
)
def test_a_bad_file_on_the_command_line_is_one_line_and_no_results(tmp_path, kind):
    scenario = shipped_copy(tmp_path)
    (tmp_path / "ik.yaml").write_bytes(BAD_FILES[kind])
    out = tmp_path / "out"
    done = run_cli("simulate", str(scenario), "--out", str(out), "--quiet", timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert not out.exists() and not list(tmp_path.glob(".out.*"))


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_leaves_the_earlier_results_as_they_were(tmp_path, signum, code):
    """Ctrl-C or SIGTERM while the run is under way (its staging folder exists): one line,
    exit 130 or 143, the earlier run's folder byte for byte as it was, no staging left."""
    out = tmp_path / "out"
    with result_folder(out, "simulate") as staging:
        (staging / "summary.json").write_text('{"ok": true, "earlier": true}\n')
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    args = [
        sys.executable,
        "-m",
        "dampath.cli",
        "simulate",
        str(CONFIGS / "nozzle_dam.yaml"),
        "--out",
        str(out),
        "--quiet",
        "--no-figures",
    ]
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(out.glob(f"{STAGING}*")):
        time.sleep(0.05)  # polled: the run has begun once its staging folder exists
    assert process.poll() is None, "the run ended before it could be interrupted"
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    assert process.returncode == code and err.count("\n") == 1, err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert json.loads((out / "summary.json").read_text()) == {"ok": True, "earlier": True}
    assert not list(tmp_path.rglob(f"{STAGING}*")) and not list(tmp_path.glob(".out*"))


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("where", ["/proc/dampath-out", "file", "foreign"])
def test_an_output_that_cannot_hold_a_run_is_refused_before_it(tmp_path, where):
    out = {
        "/proc/dampath-out": "/proc/dampath-out",
        "file": str(tmp_path / "f"),
        "foreign": str(tmp_path / "mine"),
    }[where]
    (tmp_path / "f").write_text("a file")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("not a run")
    start = time.perf_counter()
    done = run_cli(
        "simulate", str(CONFIGS / "nozzle_dam.yaml"), "--out", out, "--quiet", timeout=60
    )
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert time.perf_counter() - start < 20  # refused before the run, not after
    assert (tmp_path / "mine" / "notes.txt").read_text() == "not a run"


def test_json_holds_no_infinite_values():
    summary = {"a": 1.0, "second_order": math.inf, "nested": {"x": -math.inf, "y": [math.nan, 2.0]}}
    clean = finite(summary)
    assert clean == {
        "a": 1.0,
        "second_order": None,
        "second_order_note": "+inf",
        "nested": {"x": None, "x_note": "-inf", "y": [None, 2.0]},
    }
    json.dumps(clean, allow_nan=False)


def test_shipped_scenario_still_loads(tmp_path):
    assert Scenario.from_yaml(shipped_copy(tmp_path)).ticks == 8000
    assert shutil.which(sys.executable)
    assert os.path.exists(CONFIGS / "table_shelf.yaml")


SHAPED = """<robot name="r">
  <link name="base"/>
  <link name="a"><collision>{origin}<geometry>{shape}</geometry></collision></link>
  <link name="b"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="{upper}" effort="1" velocity="{velocity}"/></joint>
  <joint name="j2" type="revolute"><parent link="{parent}"/><child link="b"/><axis xyz="0 0 1"/>
    <origin xyz="0.5 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  {extra}
</robot>"""
SECOND_PARENT = '<joint name="j3" type="fixed"><parent link="base"/><child link="b"/></joint>'
GOOD = {
    "origin": "",
    "shape": '<box size="0.1 0.1 0.1"/>',
    "lower": "-1",
    "upper": "1",
    "velocity": "1",
    "parent": "a",
    "extra": "",
}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"shape": '<box size="0 0.1 0.1"/>'}, "link 'a' has a collision box of size='0 0.1 0.1'"),
        ({"shape": '<box size="-0.1 0.1 0.1"/>'}, "link 'a' has a collision box"),
        ({"shape": '<box size="nan 0.1 0.1"/>'}, "link 'a' has a collision box"),
        ({"shape": '<cylinder radius="inf" length="1"/>'}, "collision cylinder of radius='inf'"),
        ({"shape": '<cylinder radius="0.1" length="0"/>'}, "collision cylinder of length='0'"),
        ({"shape": '<sphere radius="-0.1"/>'}, "collision sphere of radius='-0.1'"),
        ({"shape": "<sphere/>"}, "collision sphere of radius=None"),
        ({"shape": '<mesh filename="m.stl" scale="0 1 1"/>'}, "collision mesh of scale='0 1 1'"),
        ({"origin": '<origin xyz="nan 0 0"/>'}, "link 'a', its collision has origin xyz='nan 0 0'"),
        ({"lower": "-inf"}, "joint 'j1' has limit lower='-inf': not a finite number"),
        ({"upper": "inf"}, "joint 'j1' has limit upper='inf': not a finite number"),
        ({"upper": "nan"}, "joint 'j1' has limit upper='nan'"),
        ({"lower": "2"}, "joint 'j1' has limits lower=2 >= upper=1"),
        ({"velocity": "-1"}, "joint 'j1' has limit velocity='-1': negative"),
        ({"velocity": "inf"}, "joint 'j1' has limit velocity='inf'"),
        ({"extra": SECOND_PARENT}, "link 'b' is the child of two joints, 'j2' and 'j3'"),
    ],
    ids=lambda v: next(iter(v.values())) if isinstance(v, dict) else None,
)
def test_urdf_sizes_limits_and_links_that_cannot_be_used_are_refused_naming_them(
    tmp_path, change, message
):
    path = tmp_path / "r.urdf"
    path.write_text(SHAPED.format(**{**GOOD, **change}))
    with pytest.raises(RobotModelError) as error:
        dampath.Robot.from_urdf(path, tool_frame="b")
    assert message in str(error.value), str(error.value)
    one_line(error.value)
    path.write_text(SHAPED.format(**GOOD))  # the control: the same file, as it should be
    assert dampath.Robot.from_urdf(path, tool_frame="b").n == 2


def test_a_robot_without_collision_geometry_in_a_scene_is_refused(tmp_path):
    """The URDF of the misuse tests has no <collision>: in a scene with obstacles no
    distance could be measured, and every tick would pass through them."""
    (tmp_path / "r.urdf").write_text(URDF.format(kind="revolute", axis="0 0 1", mimic=""))
    (tmp_path / "room.yaml").write_text((CONFIGS / "table_shelf.yaml").read_text())
    scenario = {
        "robot": {"urdf": "r.urdf", "tool_frame": "b"},
        "scene": "room.yaml",
        "ik": str(CONFIGS / "ik.yaml"),
        "start": {"seed": [0.0, 0.0]},
        "path": [{"time": 0.0, "xyz": [0.5, 0.0, 0.5]}, {"time": 1.0, "xyz": [0.5, 0.1, 0.5]}],
    }
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scenario))
    with pytest.raises(RobotModelError, match="robot 'r' has no collision geometry") as error:
        Scenario.from_yaml(tmp_path / "s.yaml")
    one_line(error.value)
