"""The tick's safeguards hold whatever a caller hands it (issue 21, sections 1 and 2;
``docs/robustness.md``, "The tick"): a call that raises changes no later answer, arrays of
any layout give the answers of their plain copies, only real numbers are taken, a solver
serves one call at a time, no answer is faster than the velocity limits, a q past its
limits is recovered at bounded speed or refused, and a target in the wrong frame is
refused."""

from __future__ import annotations

import math
import sys
import threading

import numpy as np
import pytest
import qpsolvers
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dampath
from conftest import CONFIGS
from dampath import InputError, NumericalError, StepStatus
from dampath.clearance import DistanceReport
from dampath.errors import ConcurrencyError, RobotModelError
from dampath.limits import Rows
from dampath.scenario import Scenario, make_solver

METHODS = ("qp", "working-set")
BACKENDS = [b for b in ("daqp", "proxqp", "osqp", "quadprog") if b in qpsolvers.available_solvers]
#: A platform position no good tick reaches: the user terms below fail there, after the
#: tick's distances were measured (a failure in the middle of a tick).
POISON = 0.123456789


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")


class Tripwire:
    """A user objective and limit that give 0 and no rows, except at the poisoned platform
    position, where the objective raises (``mode`` "raise") or gives NaN ("nan")."""

    names = ("tripwire",)

    def __init__(self, mode: str = "raise") -> None:
        self.mode = mode

    def evaluate(self, state):
        if state.q[0] == POISON and self.mode == "raise":
            raise RuntimeError("tripped")
        if state.q[0] == POISON and self.mode == "nan":
            return math.nan, np.zeros(state.robot.n)
        return 0.0, np.zeros(state.robot.n)

    def rows(self, state, dt):
        if state.q[0] == POISON and self.mode == "rows":
            raise ValueError("tripped in a limit")
        return Rows.empty(state.robot.n)


def solver(scenario: Scenario, method: str, mode: str = "raise") -> dampath.IKSolver:
    """A solver of the scenario with the tripwire as a user objective and a user limit."""
    wire = Tripwire(mode)
    cls = dampath.VelocityIK if method == "qp" else dampath.WorkingSetIK
    return cls(scenario.robot, scenario.scene, scenario.ik_config, limits=[wire], objectives=[wire])


def good_ticks(scenario: Scenario, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(q, xdot_d) of ``count`` ticks near the demo's start, without a target."""
    rng = np.random.default_rng(3)
    seed = np.array(scenario.config.start.seed)
    lower, upper = scenario.robot.limits.lower, scenario.robot.limits.upper
    return [
        (np.clip(seed + rng.normal(scale=0.01, size=8), lower, upper), rng.normal(0, 0.02, 6))
        for _ in range(count)
    ]


def bad_calls(robot: dampath.Robot):
    """Calls that every solver must refuse (or answer without changing what it carries),
    each ``call(ik, q)`` with a good q at hand: bad q, twists, periods, targets, reset ids,
    a poisoned tick that fails after its distances, and queries at other configurations."""
    q_of = {
        "1e155": lambda q: np.where(np.arange(8) == 0, 1e155, q),
        "nan": lambda q: np.where(np.arange(8) == 3, np.nan, q),
        "inf": lambda q: np.where(np.arange(8) == 5, -np.inf, q),
        "past the band": lambda q: np.where(np.arange(8) == 0, 0.6, q),
        "short": lambda q: q[:7],
        "complex": lambda q: q.astype(complex),
        "strings": lambda q: [str(x) for x in q],
        "booleans": lambda q: q > 0.5,
        "poisoned": lambda q: np.where(np.arange(8) == 0, POISON, q),
    }

    def stepped(f):
        return lambda ik, q: ik.step(f(q), np.zeros(6), 1e-3)

    def measured(f):
        return lambda ik, q: ik.distances(f(q))

    calls = {f"step, q {name}": stepped(f) for name, f in q_of.items()}
    calls |= {f"distances, q {name}": measured(f) for name, f in q_of.items() if name != "poisoned"}
    calls |= {
        "twist 1e4": lambda ik, q: ik.step(q, np.full(6, 1e4), 1e-3),
        "twist nan": lambda ik, q: ik.step(q, np.full(6, np.nan), 1e-3),
        "dt 0": lambda ik, q: ik.step(q, np.zeros(6), 0.0),
        "dt True": lambda ik, q: ik.step(q, np.zeros(6), True),
        "dt '0.001'": lambda ik, q: ik.step(q, np.zeros(6), "0.001"),
        "dt 1e9": lambda ik, q: ik.step(q, np.zeros(6), 1e9),
        "target in the base frame": lambda ik, q: ik.step(q, np.zeros(6), 1e-3, robot.fk_base(q)),
        "target nan": lambda ik, q: ik.step(q, np.zeros(6), 1e-3, np.full((4, 4), np.nan)),
        "target sheared": lambda ik, q: ik.step(q, np.zeros(6), 1e-3, np.diag([2.0, 1, 1, 1])),
        "reset 999": lambda ik, q: ik.reset([999_999]),
        "reset -5": lambda ik, q: ik.reset([-5]),
        "reset 2**63": lambda ik, q: ik.reset([2**63]),
        "reset True": lambda ik, q: ik.reset([True]),
        "reset 'x'": lambda ik, q: ik.reset(["x"]),
        "distances elsewhere": lambda ik, q: ik.distances(robot.neutral()),
        "objective elsewhere": lambda ik, q: ik.objective(robot.neutral()),
        "gradient elsewhere": lambda ik, q: ik.gradient(robot.neutral()),
        "fk elsewhere": lambda ik, q: ik.fk(robot.neutral()),
    }
    return calls


def same_answer(a: dampath.StepResult, b: dampath.StepResult) -> bool:
    return (
        a.status == b.status
        and np.array_equal(a.qdot, b.qdot)
        and np.array_equal(a.active, b.active)
        and a.active_names == b.active_names
        and np.array_equal(a.multipliers, b.multipliers)
        and np.array_equal(a.duals, b.duals)
    )


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_bad_inputs_between_good_ticks_change_no_answer(scenario, method, data):
    """Random bad inputs and queries interleaved with good ticks: every good tick is
    answered bit for bit as a fresh solver answers the good ticks alone."""
    calls = bad_calls(scenario.robot.placed(scenario.scene.base_pose))
    names = sorted(calls)
    fresh, used = solver(scenario, method), solver(scenario, method)
    for q, xdot in good_ticks(scenario, 8):
        for name in data.draw(st.lists(st.sampled_from(names), max_size=3), label="between"):
            try:
                calls[name](used, q)
            except dampath.DampathError:
                pass  # refused: the point is that nothing changes
            except RuntimeError as exc:  # the tripwire
                assert "tripped" in str(exc)
        assert same_answer(used.step(q, xdot, 1e-3), fresh.step(q, xdot, 1e-3))


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("mode", ["raise", "nan", "rows"])
def test_a_tick_that_fails_after_its_distances_leaves_the_next_ones_as_they_were(scenario, mode):
    """The issue's case: a failure once the distances are measured (here a user term at a
    poisoned q; before, a huge q's non-finite distances) used to leave the engine's cache
    without obstacle rows; now the next ticks are a fresh solver's, 300 of them."""
    fresh, used = solver(scenario, "qp", mode), solver(scenario, "qp", mode)
    ticks = good_ticks(scenario, 300)
    bad = ticks[0][0].copy()
    bad[0] = POISON
    with pytest.raises((RuntimeError, NumericalError, ValueError)):
        used.step(bad, np.zeros(6), 1e-3)
    for q, xdot in ticks:
        a, b = used.step(q, xdot, 1e-3), fresh.step(q, xdot, 1e-3)
        assert same_answer(a, b)
    assert "carriage/tube_sheet" in a.active_names  # the obstacle rows are there


def test_a_measurement_that_fails_drops_the_engine_cache(scenario, monkeypatch):
    """A distance that comes out NaN is a NumericalError naming its pair, and the engine
    forgets what its looks proved: no bound that does not hold stays behind."""
    fresh, used = solver(scenario, "qp"), solver(scenario, "qp")
    ticks = good_ticks(scenario, 20)
    for q, xdot in ticks[:5]:
        used.step(q, xdot, 1e-3)
    narrow = used.engine.narrow
    real = narrow.measure
    monkeypatch.setattr(narrow, "measure", lambda pairs: np.full(len(pairs), np.nan))
    with pytest.raises(NumericalError, match="the distance of .* is nan"):
        used.step(ticks[5][0], np.zeros(6), 1e-3)
    # nothing proved any more: the bounds of a new engine (only those of pairs out of reach)
    assert np.array_equal(used.engine.coherence.lower, fresh.engine.coherence.lower)
    assert not used.engine.coherence.near.any()
    monkeypatch.setattr(narrow, "measure", real)
    for q, xdot in ticks:
        assert same_answer(used.step(q, xdot, 1e-3), fresh.step(q, xdot, 1e-3))


# --- arrays of any layout ----------------------------------------------------------------


def laid_out(values: np.ndarray, layout: dict) -> np.ndarray:
    """``values`` (1-D or 2-D) in an array of the given layout: dtype and byte order,
    Fortran order, a step between items, a byte offset (alignment), a field of a packed
    record array, reversed (negative strides)."""
    dtype = np.dtype(layout["dtype"]).newbyteorder(">" if layout["swapped"] else "<")
    shape = values.shape
    if layout["record"]:
        record = np.zeros(shape, dtype=np.dtype([("pad", "u1"), ("x", dtype)], align=False))
        out = record["x"]  # stride = itemsize + 1 bytes: no multiple of the item, unaligned
    else:
        step, offset, size = layout["step"], layout["offset"], dtype.itemsize
        count = values.size
        buffer = np.zeros(count * step * size + offset + 8, dtype=np.uint8)
        if values.ndim == 1:
            strides: tuple[int, ...] = (step * size,)
        elif layout["fortran"]:
            strides = (step * size, shape[0] * step * size)
        else:
            strides = (shape[1] * step * size, step * size)
        out = np.ndarray(shape, dtype=dtype, buffer=buffer, offset=offset, strides=strides)
    if layout["reversed"]:
        out = out[::-1]
        out[...] = values[::-1]
    else:
        out[...] = values
    return out


layouts = st.fixed_dictionaries(
    {
        "dtype": st.sampled_from(["f8", "f4", "f2", "i8", "i4"]),
        "swapped": st.booleans(),
        "fortran": st.booleans(),
        "step": st.integers(1, 3),
        "offset": st.integers(0, 7),
        "record": st.booleans(),
        "reversed": st.booleans(),
    }
)


def outcome(call, *args):
    """``call(*args)``'s answer, or its error's type and message."""
    try:
        return call(*args)
    except dampath.DampathError as exc:
        return (type(exc), str(exc))


def equal(a, b) -> bool:
    """Answers of any of the entry points compared exactly."""
    if isinstance(a, dampath.StepResult):
        return isinstance(b, dampath.StepResult) and same_answer(a, b)
    if isinstance(a, dampath.TickProblem):
        return (
            all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("q", "c", "J", "b"))
            and np.array_equal(a.rows.G, b.rows.G)
            and np.array_equal(a.rows.h, b.rows.h)
        )
    if isinstance(a, DistanceReport):  # the contacts: exact (bounds elsewhere)
        return all(
            np.array_equal(getattr(a, f), getattr(b, f))
            for f in ("contact_pair", "contact_distance", "contact_normal", "rows")
        )
    if isinstance(a, tuple) and isinstance(b, tuple):
        return a == b
    return np.array_equal(np.asarray(a), np.asarray(b))


def as_given(values: np.ndarray, layout: dict, plain: bool) -> np.ndarray:
    """``values`` in ``layout``, or (``plain``) numpy's float64 copy of that array."""
    odd = laid_out(values, layout)
    return np.array(odd, dtype=np.float64) if plain else odd


class Floor:
    """A user limit whose rows come in the layout under test: link 4 above a plane."""

    names = ("link4/floor",)

    def __init__(self) -> None:
        self.layout: dict | None = None
        self.plain = False  # the layout's values as a plain float64 copy (the oracle)

    def rows(self, state, dt):
        point = state.frame_pose("link4")[:3, 3]
        joint = state.model.getFrameId("link4")
        joint = state.model.frames[joint].parentJoint
        G = -state.point_rows(np.array([joint]), point[None], np.array([[0.0, 0.0, 1.0]]))
        h = np.array([(point[2] + 10.0) / dt])
        if self.layout is not None:
            G, h = as_given(G, self.layout, self.plain), as_given(h, self.layout, self.plain)
        return Rows(np.array([0]), self.names, G, h, np.zeros(1), np.zeros(1), self.names)


class Lopsided:
    """A user objective whose gradient comes in the layout under test."""

    def __init__(self) -> None:
        self.layout: dict | None = None
        self.plain = False

    def evaluate(self, state):
        grad = 0.01 * np.arange(1.0, state.robot.n + 1.0)
        return 0.0, grad if self.layout is None else as_given(grad, self.layout, self.plain)


@pytest.fixture(scope="module")
def layout_solvers(scenario):
    floor, lopsided = Floor(), Lopsided()
    made = {}
    for method in METHODS:
        cls = dampath.VelocityIK if method == "qp" else dampath.WorkingSetIK
        made[method] = cls(
            scenario.robot,
            scenario.scene,
            scenario.ik_config,
            limits=[floor],
            objectives=[lopsided],
        )
    return made, floor, lopsided


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(layout=layouts, which=st.sampled_from(["q", "xdot_d", "target", "rows", "gradient"]),
       method=st.sampled_from(METHODS))  # fmt: skip
def test_every_entry_point_answers_any_layout_as_its_plain_copy(
    layout_solvers, scenario, layout, which, method
):
    """dtype x byte order x order x stride x alignment x record fields x reversal, for the
    tick (step, build), the kinematics (fk, jacobian, the robot's base-frame ones), the
    distances, the objective and its gradient, a user limit's rows and a user objective's
    gradient: each answer equals that of the plain float64 copy of the same values, bit
    for bit (a float32 input means its float32 values). Before, a record array's field
    was read at the wrong addresses and answered `solved`, 13 m/s off."""
    solvers, floor, lopsided = layout_solvers
    ik = solvers[method]
    q = np.array(scenario.config.start.seed)
    if layout["dtype"].startswith("i"):  # integers: a configuration of whole radians
        q = np.clip(np.round(q), scenario.robot.limits.lower, scenario.robot.limits.upper)
    xdot, target = np.array([0.01, 0.0, -0.02, 0.0, 0.01, 0.0]), ik.fk(q)
    if layout["dtype"].startswith("i"):
        xdot, target = np.round(xdot), np.eye(4)
    values = {"q": q, "xdot_d": xdot, "target": target}
    odd = {k: laid_out(v, layout) if k == which else v for k, v in values.items()}
    plain = {k: np.array(v, dtype=np.float64) for k, v in odd.items()}  # numpy's copy
    floor.layout = lopsided.layout = None
    if which in ("rows", "gradient"):
        user = {"rows": floor, "gradient": lopsided}[which]
        user.layout = layout
        odd["target"] = plain["target"] = None
    checks = [
        lambda v: ik.step(v["q"], v["xdot_d"], 1e-3, v["target"]),
        lambda v: ik.build(v["q"], v["xdot_d"], 1e-3, v["target"]),
    ]
    if which == "q":
        checks += [
            lambda v: ik.fk(v["q"]),
            lambda v: ik.jacobian(v["q"]),
            lambda v: scenario.robot.fk_base(v["q"]),
            lambda v: scenario.robot.jacobian_base(v["q"]),
            lambda v: ik.distances(v["q"]),
            lambda v: ik.objective(v["q"]),
            lambda v: ik.gradient(v["q"]),
        ]
    for check in checks:
        ik.reset()
        floor.plain = lopsided.plain = True
        want = outcome(check, plain)
        ik.reset()
        floor.plain = lopsided.plain = False
        got = outcome(check, odd)
        assert equal(got, want), (which, layout)
    floor.layout = lopsided.layout = None


@pytest.mark.parametrize(
    ("q", "xdot_d", "dt", "message"),
    [
        ("complex", None, 1e-3, "q must hold real numbers, got complex"),
        ("strings", None, 1e-3, "q must hold real numbers"),
        ("a True", None, 1e-3, "q must hold real numbers only"),
        ("booleans", None, 1e-3, "q must hold real numbers, got booleans"),
        ("objects", None, 1e-3, "q must hold real numbers"),
        (None, "complex", 1e-3, "xdot_d must hold real numbers, got complex"),
        (None, None, True, "dt must be a real number of seconds, got True"),
        (None, None, np.True_, "dt must be a real number of seconds"),
        (None, None, "0.001", "dt must be a real number of seconds, got '0.001'"),
        (None, None, 1e-3 + 0j, "dt must be a real number of seconds"),
        (None, None, np.array([1e-3]), "dt must be a real number of seconds"),
    ],
)
@pytest.mark.parametrize("method", METHODS)
def test_only_real_numbers_are_taken(scenario, method, q, xdot_d, dt, message):
    """Complex values, strings, booleans and objects are refused, never converted (numpy
    would drop an imaginary part with a warning, and read "0.94" or True as numbers)."""
    ik = make_solver(scenario, method)
    good = np.array(scenario.config.start.seed)
    variants = {
        "complex": lambda v: v + 1e-3j,
        "strings": lambda v: [str(x) for x in v],
        "a True": lambda v: [*v[:-1].tolist(), True],
        "booleans": lambda v: np.ones(v.shape, dtype=bool),
        "objects": lambda v: np.array([*v.tolist()[:-1], None], dtype=object),
        None: lambda v: v,
    }
    args = (variants[q](good), variants[xdot_d](np.zeros(6)), dt)
    with pytest.raises(InputError, match=message):
        ik.step(*args)


def test_the_kernels_refuse_a_layout_they_cannot_read():
    """Behind the boundary's copies, a compiled kernel handed an unaligned, byte-swapped
    or oddly strided array refuses it (TypeError) rather than read the wrong addresses."""
    from dampath import kernels

    if not kernels.NATIVE:
        pytest.skip("the numpy reference reads any layout")
    record = np.zeros(8, dtype=[("pad", "u1"), ("x", "<f8")])["x"]
    swapped = np.zeros(8, dtype=">f8")
    unaligned = np.frombuffer(bytes(72), dtype=np.float64, offset=1, count=8)
    for bad in (record, swapped, unaligned):
        with pytest.raises(TypeError):
            kernels.bounded(bad, 1.0)
        assert not kernels.plain(bad, 8, 1.0)  # not the tick's fast path: it gets copied


# --- threads -------------------------------------------------------------------------------


class Gate:
    """A user objective that, on the ticks it is armed for, waits inside the tick until
    the test opens it: a call that is running, for as long as the test likes."""

    def __init__(self) -> None:
        self.armed = False
        self.inside, self.open = threading.Event(), threading.Event()

    def evaluate(self, state):
        if self.armed:
            self.inside.set()
            assert self.open.wait(60), "the test never opened the gate"
        return 0.0, np.zeros(state.robot.n)


@pytest.mark.parametrize("method", METHODS)
def test_a_second_thread_gets_a_clear_error_and_the_first_its_answer(scenario, method):
    """While a tick runs, every call of the same solver from another thread raises
    ConcurrencyError at once; the running tick's answer is a fresh solver's."""
    gate = Gate()
    cls = dampath.VelocityIK if method == "qp" else dampath.WorkingSetIK
    shared = cls(scenario.robot, scenario.scene, scenario.ik_config, objectives=[gate])
    fresh = cls(scenario.robot, scenario.scene, scenario.ik_config, objectives=[Gate()])
    q, xdot = good_ticks(scenario, 1)[0]
    answer: list[dampath.StepResult] = []
    gate.armed = True
    worker = threading.Thread(target=lambda: answer.append(shared.step(q, xdot, 1e-3)))
    worker.start()
    assert gate.inside.wait(60)
    others = [
        lambda: shared.step(q, xdot, 1e-3),
        lambda: shared.build(q, xdot, 1e-3),
        lambda: shared.reset(),
        lambda: shared.distances(q),
        lambda: shared.objective(q),
        lambda: shared.gradient(q),
    ]
    for call in others:
        with pytest.raises(ConcurrencyError, match="one call at a time"):
            call()
    gate.open.set()
    worker.join(60)
    gate.armed = False
    assert same_answer(answer[0], fresh.step(q, xdot, 1e-3))
    assert same_answer(shared.step(q, xdot, 1e-3), fresh.step(q, xdot, 1e-3))  # free again


def test_a_call_from_inside_a_tick_is_refused(scenario):
    """An objective that calls its own solver (re-entry) gets the same error."""

    class Reentrant:
        solver: dampath.IKSolver | None = None

        def evaluate(self, state):
            if self.solver is not None:
                self.solver.distances(state.q)
            return 0.0, np.zeros(state.robot.n)

    term = Reentrant()
    ik = dampath.VelocityIK(scenario.robot, scenario.scene, objectives=[term])
    term.solver = ik
    with pytest.raises(ConcurrencyError):
        ik.step(np.array(scenario.config.start.seed), np.zeros(6), 1e-3)


def test_a_robot_answers_many_threads_right(kaerot):
    """Robot.fk_base and jacobian_base share one Pinocchio data: they take turns. Two
    threads with their own configurations, the interpreter switching threads every
    microsecond, get their own answers every time."""
    rng = np.random.default_rng(2)
    qs = [kaerot.random_configuration(rng) for _ in range(2)]
    want = [(kaerot.fk_base(q), kaerot.jacobian_base(q)) for q in qs]
    wrong: list[int] = []

    def hammer(k: int) -> None:
        for _ in range(1500):
            pose, jac = kaerot.fk_base(qs[k]), kaerot.jacobian_base(qs[k])
            if not (np.array_equal(pose, want[k][0]) and np.array_equal(jac, want[k][1])):
                wrong.append(k)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=hammer, args=(k,)) for k in range(2)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    finally:
        sys.setswitchinterval(interval)
    assert not wrong


# --- velocities a robot can follow -----------------------------------------------------------


def test_the_velocity_limits_come_from_the_model(tmp_path, kaerot):
    """The KAEROT's estimates (docs/robot.md), a URDF's <limit velocity>, and a
    configuration that may lower them but never raise them."""
    assert np.array_equal(kaerot.velocity_limits, [0.5, 1.5, 1.5, 1.5, 1.5, 2.0, 2.0, 2.0])
    loaded = dampath.Robot.from_urdf(dampath.robots.KAEROT_URDF, tool_frame="tool")
    assert np.array_equal(loaded.velocity_limits, kaerot.velocity_limits)
    ik = dampath.VelocityIK(kaerot)
    assert np.array_equal(ik.velocity, kaerot.velocity_limits)
    slower = dampath.IKConfig.model_validate({"joint_limits": {"velocity": [0.1] * 8}})
    assert np.array_equal(dampath.VelocityIK(kaerot, None, slower).velocity, [0.1] * 8)
    faster = dampath.IKConfig.model_validate({"joint_limits": {"velocity": [0.1] * 7 + [9.0]}})
    with pytest.raises(dampath.ConfigError, match=r"velocity\[7\]'.*above joint7's limit 2"):
        dampath.VelocityIK(kaerot, None, faster)
    text = dampath.robots.KAEROT_URDF.read_text().replace('velocity="2.0"', 'velocity="0.0"')
    (tmp_path / "slow.urdf").write_text(text)
    with pytest.raises(RobotModelError, match="joint5.*velocity limit > 0 rad/s"):
        dampath.Robot.from_urdf(tmp_path / "slow.urdf", tool_frame="tool")


#: Solvers per (method, backend), made once for the examples of a test.
SOLVERS: dict[tuple[str, str], dampath.IKSolver] = {}


def speeds_ok(result: dampath.StepResult, velocity: np.ndarray) -> bool:
    return bool(np.all(np.abs(result.qdot) <= velocity))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    speed=st.sampled_from([0.01, 1.0, 100.0, 1000.0]),
    outside=st.floats(-0.05, 0.05),
    dt=st.sampled_from([1e-6, 1e-3, 0.05, 1.0]),
)
def test_no_answer_is_faster_than_the_velocity_limits(
    scenario, backend, method, seed, speed, outside, dt
):
    """Any twist up to 1000 m/s, any period, q anywhere in the limits or past one by up
    to 0.05 rad (the platform 0.01 m), every backend and both methods: whatever the
    status (solved, task relaxed, recovering, infeasible, a loop guard), |qdot| <= v.
    Before, a q past its limit gave 507 rad/s and 2,250 m/s, `task relaxed`."""
    if method == "working-set" and backend != "daqp":
        return  # the working-set method has no backend: one run is enough
    key = (method, backend)
    if key not in SOLVERS:
        SOLVERS[key] = make_solver(scenario, method, backend)
    ik = SOLVERS[key]
    ik.reset()
    rng = np.random.default_rng(seed)
    robot = ik.robot
    q = robot.random_configuration(rng)
    k = int(rng.integers(0, 8))
    past = outside if not robot.is_prismatic[k] else outside / 5
    q[k] = (robot.limits.upper[k] if past > 0 else robot.limits.lower[k]) + past
    result = ik.step(q, rng.normal(scale=speed, size=6).clip(-1000, 1000), dt)
    assert speeds_ok(result, ik.velocity), (result.status, result.qdot)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("joint", "past"), [(0, 0.008), (4, 0.04), (7, -0.03), (2, 0.02)])
def test_a_q_past_a_limit_is_recovered_at_bounded_speed(kaerot, method, joint, past):
    """Within the recovery band, a tick moves the joint back at the recovery speed (half
    its velocity limit) or faster with status `recovering`, and a loop is inside its
    limits again in about |excess| / (v / 2). The QP relaxes the task where the return
    needs it; the working-set method has no relaxation, so where the QP had to relax, it
    stops with its loop guard and qdot = 0 (docs/working_set.md)."""
    ik = (dampath.VelocityIK if method == "qp" else dampath.WorkingSetIK)(kaerot)
    q = kaerot.neutral()
    bound = kaerot.limits.upper[joint] if past > 0 else kaerot.limits.lower[joint]
    q[joint] = bound + past
    dt, v = 1e-3, kaerot.velocity_limits[joint]
    result = ik.step(q, np.zeros(6), dt)
    if method == "working-set":
        qp = dampath.VelocityIK(kaerot).step(q, np.zeros(6), dt)
        if qp.task_residual > 1e-9:  # the hard problem has no answer: a stop
            assert result.status in (StepStatus.CYCLED, StepStatus.DEGENERATE)
            assert not result.qdot.any()
            return
    assert result.status is StepStatus.RECOVERING
    assert 0.5 * v * (1 - 1e-9) <= -np.sign(past) * result.qdot[joint] <= v
    ticks = 0
    while result.status is StepStatus.RECOVERING:
        assert speeds_ok(result, ik.velocity)
        q = q + dt * result.qdot
        result = ik.step(q, np.zeros(6), dt)
        ticks += 1
    assert result.status is StepStatus.SOLVED
    # at least |excess| / v, at most |excess| / (v / 2) and the last few ticks closing half
    # the gap each (the row's gain) down to 1e-6
    assert abs(past) / (v * dt) - 1 <= ticks <= abs(past) / (0.5 * v * dt) + 12
    assert kaerot.limits.lower[joint] - 1e-6 <= q[joint] <= kaerot.limits.upper[joint] + 1e-6


@pytest.mark.parametrize("method", METHODS)
def test_a_q_beyond_the_recovery_band_is_refused_naming_the_joint(kaerot, method):
    """Farther out than the band (0.05 rad, 0.01 m) the robot is not where its limits say
    it can be: an InputError naming the joint, and the solver as it was."""
    ik = (dampath.VelocityIK if method == "qp" else dampath.WorkingSetIK)(kaerot)
    for joint, value, message in (
        (0, 0.6, r"platform = 0\.6 m is 0\.1 m outside its limits \[0, 0\.5\]"),
        (0, 5.0, "platform = 5 m"),
        (4, math.radians(91.0) + 0.05, r"joint4 = 1\.638\d* rad is 0\.0675 rad outside"),
    ):
        q = kaerot.neutral()
        q[joint] = value
        with pytest.raises(InputError, match=message):
            ik.step(q, np.zeros(6), 1e-3)
        with pytest.raises(InputError, match="beyond the recovery band"):
            ik.distances(q)


def test_a_robot_inside_the_safety_distance_moves_out_at_bounded_speed(scenario):
    """At the scene's home the carriage is 15 mm under the tube sheet, 5 mm inside d_s:
    the damper asks it away at no more than half of what the joints could give, so the
    tick is feasible (before velocity limits it asked 2.5 m/s of a 0.5 m/s platform)."""
    for method in METHODS:
        ik = make_solver(scenario, method)
        q = scenario.scene.home(8)
        result = ik.step(q, np.zeros(6), 1e-3)
        assert result.status is StepStatus.SOLVED and speeds_ok(result, ik.velocity)
        assert "carriage/tube_sheet" in result.active_names
        for _ in range(200):
            q = q + 1e-3 * result.qdot
            result = ik.step(q, np.zeros(6), 1e-3)
        assert ik.distances(q).per_part(["tube_sheet"])["tube_sheet"][1] >= 0.02 - 1e-6


# --- one frame convention -------------------------------------------------------------------


def test_targets_have_one_frame_and_the_base_frame_is_named(scenario, kaerot):
    """``ik.fk`` is in the world frame, the frame of ``target``; ``robot.fk_base`` in the
    robot's base frame, the same for a robot wherever it is placed; an unplaced robot has
    no world fk; a target in the base frame is refused, naming the frames."""
    ik = make_solver(scenario, "qp")
    q = np.array(scenario.config.start.seed)
    base = scenario.scene.base_pose
    assert np.allclose(ik.fk(q), base @ kaerot.fk_base(q), atol=1e-12)
    assert np.allclose(ik.robot.fk_base(q), kaerot.fk_base(q), atol=1e-12)
    world_j, base_j = ik.jacobian(q), kaerot.jacobian_base(q)
    assert np.allclose(world_j[:3], base[:3, :3] @ base_j[:3], atol=1e-12)
    with pytest.raises(RobotModelError, match=r"fk_base\(q\) gives it in the robot's base"):
        kaerot.fk(q)
    with pytest.raises(RobotModelError, match="not placed"):
        kaerot.jacobian(q)
    taken = (StepStatus.SOLVED, StepStatus.TASK_RELAXED)  # the seed is a tight spot
    assert ik.step(q, np.zeros(6), 1e-3, target=ik.fk(q)).status in taken
    with pytest.raises(InputError, match=r"targets are in the world frame \(ik.fk\(q\)\)"):
        ik.step(q, np.zeros(6), 1e-3, target=kaerot.fk_base(q))
    near = ik.fk(q)
    near[:3, 3] += [0.0, 0.0, 0.45]  # 45 cm (a tool held back while its target went on)
    assert ik.step(q, np.zeros(6), 1e-3, target=near).status in taken
    near[:3, 3] += [0.0, 0.0, 0.1]  # 55 cm: refused
    with pytest.raises(InputError, match=r"target is 0\.55 m and [0-9.e-]+ rad from the tool"):
        ik.step(q, np.zeros(6), 1e-3, target=near)
    turned = ik.fk(q) @ np.diag([1.0, -1.0, -1.0, 1.0])  # half a turn about x: refused
    with pytest.raises(InputError, match=r"and 3\.14 rad from the tool"):
        ik.step(q, np.zeros(6), 1e-3, target=turned)


def test_reset_takes_only_the_solvers_own_rows(scenario):
    """Ids 1..4n of the joint and velocity limits, then the distance rows by monitored
    pair and rank: anything else is refused, and what the solver carried stays."""
    ik = make_solver(scenario, "working-set")
    ik.reset([8, 18])
    first = 4 * 8 + 1
    pair = ik.engine.names.index("carriage/tube_sheet")
    assert ik.row_name(8) == "joint4/max" and ik.row_name(24) == "joint4/+v"
    assert ik.row_name(first + pair) == "carriage/tube_sheet"
    assert ik.row_name(first + pair + len(ik.engine.names)) == "carriage/tube_sheet~2"
    for bad in ([0], [999_999], [-5], [2**63], [True], ["x"], [1.5]):
        with pytest.raises(InputError, match="working_set"):
            ik.reset(bad)
        assert ik.working_set == frozenset({8, 18})
    ik.reset(i for i in [3, 5])  # an iterator, read once
    assert ik.working_set == frozenset({3, 5})
    ik.reset(np.array([8, 18]))  # numpy integers
    assert ik.working_set == frozenset({8, 18}) and ik.row_name(np.int64(8)) == "joint4/max"
    for bad in (3, None, [np.True_]):
        with pytest.raises(InputError, match="working_set"):
            ik.reset(bad)
        assert ik.working_set == frozenset({8, 18})


@pytest.mark.parametrize("method", METHODS)
def test_a_problem_changed_after_build_is_checked_again(scenario, method):
    """``solve`` takes a problem changed since ``build``: a non-finite or wrongly shaped
    field is refused naming it, the next answers as a fresh solver's; another layout is
    copied and answered as its plain copy."""
    from dataclasses import replace

    fresh, ik = make_solver(scenario, method), make_solver(scenario, method)
    q = scenario.scene.home(ik.robot.n)
    problem = ik.build(q, np.zeros(6), scenario.dt)
    bad_rows = replace(problem.rows, h=np.full(len(problem.rows), np.nan))
    for field, changed in (
        ("problem.c", replace(problem, c=np.full(ik.robot.n, np.nan))),
        ("problem.M", replace(problem, M=np.eye(3))),
        ("problem.b", replace(problem, b=np.array([0.0, 0, 0, 0, 0, np.inf]))),
        ("problem.J", replace(problem, J=problem.J.astype(complex))),
        ("problem.rows.h", replace(problem, rows=bad_rows)),
    ):
        with pytest.raises(InputError, match=field.replace(".", r"\.")):
            ik.solve(changed)
    with pytest.raises(InputError, match="TickProblem"):
        ik.solve("problem")
    other = replace(problem, M=np.asfortranarray(problem.M), c=problem.c.astype(">f8"))
    answers = [ik.solve(other), ik.solve(problem)]
    for mine, theirs in zip(answers, [fresh.solve(problem), fresh.solve(problem)], strict=True):
        assert np.array_equal(mine.qdot, theirs.qdot) and mine.status == theirs.status
