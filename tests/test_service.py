"""The IK service: every bad request answered, the client's step equal to the in-process
one, a session per connection, binding rules and CURVE, faults (a client killed
mid-request, a tick that raises, a restart), simulate --via bit for bit, the load test (the
array format alone: tests/test_protocol.py)."""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

zmq = pytest.importorskip("zmq", reason="the service extra (dampath[service]) is not installed")
msgpack = pytest.importorskip("msgpack")

from conftest import CONFIGS, scenario_copy  # noqa: E402
from dampath import InputError, ServiceError  # noqa: E402
from dampath import protocol as wire  # noqa: E402
from dampath.cli import main  # noqa: E402
from dampath.client import Client  # noqa: E402
from dampath.scenario import Scenario, make_solver  # noqa: E402
from dampath.service import keygen  # noqa: E402
from dampath.start import optimal_start  # noqa: E402
from service_helpers import (  # noqa: E402
    answer,
    request,
    serve_process,
    server_of,
    serving,
    step_frame,
)

NOZZLE = CONFIGS / "nozzle_dam.yaml"


# -- the wire format ---------------------------------------------------------------------------


# -- every bad request answered ----------------------------------------------------------------


@pytest.fixture(scope="module")
def bare(nozzle, tmp_path_factory):
    """A server whose handle() is called directly, without a socket loop."""
    address = f"ipc://{tmp_path_factory.mktemp('bare') / 'ik.ipc'}"
    server = server_of(nozzle, "qp", address)
    assert answer(server, request("open"))["result"]["created"] is True
    yield server
    server.close()


def _frame(version=wire.VERSION, flags=0, n=8, size=None) -> bytes:
    """A step frame's header and zeros, ``size`` bytes in all (default: the right size)."""
    size = 16 + 8 * (n + 7 + 16 * (flags & 1)) if size is None else size
    return (wire.STEP_HEAD.pack(1, version, flags, n, 5) + bytes(size))[:size]


@pytest.mark.parametrize(
    ("payload", "code", "message"),
    [
        (b"\xc1", "malformed", "not msgpack"),
        (msgpack.packb({"v": 4, "id": 1, "method": "info"})[:-3], "malformed", "truncated"),
        (b"hello", "malformed", "not one msgpack object"),
        (msgpack.packb([1, 2]), "malformed", "a request is a map"),
        (request("info", v=1), "version", "protocol version 1"),
        (request("info", v=True), "version", "protocol version True"),
        (request("info", v=3), "version", "protocol version 3"),
        (request("info", v=4.0), "version", "protocol version 4.0"),
        (request("info", v="4"), "version", "protocol version '4'"),
        (request("info", v=None), "version", "protocol version None"),
        (request("info", ident=-1), "bad_field", "'id'"),
        (request("jump"), "unknown_method", "unknown method 'jump'"),
        (request("step"), "malformed", "a step is sent as a step frame"),
        (msgpack.packb({"v": 4, "id": 1, "method": "fk", "params": [1]}), "bad_field", "map"),
        (b"\x00" * (wire.MAX_REQUEST + 1), "too_large", "at most 1048576"),
        (_frame(size=10), "malformed", "a step frame of 10 bytes: its header is 16"),
        (_frame(version=3), "version", "step frame of protocol version 3"),
        (_frame(flags=2), "bad_field", "flags 0x2"),
        (_frame(n=7), "bad_field", "field 'q': the frame gives n = 7; this robot has 8"),
        (_frame(size=200), "bad_field", "n = 8 without a target is 136 bytes, got 200"),
        (_frame(flags=1, size=136), "bad_field", "with a target is 264 bytes, got 136"),
    ],
)
def test_a_malformed_request_gets_an_error_naming_it_and_the_server_goes_on(
    bare, nozzle, payload, code, message
):
    reply = answer(bare, payload)
    assert reply["ok"] is False and reply["error"]["code"] == code
    assert message in reply["error"]["message"], reply["error"]["message"]
    if payload[:1] == wire.STEP and len(payload) >= 16:
        assert reply["id"] == 5  # a frame's id is read with its header
    good = answer(bare, step_frame(nozzle, ident=8))
    assert good["ok"] is True and good["id"] == 8


@pytest.mark.parametrize(
    ("field", "value", "code", "message"),
    [
        ("q", np.zeros(7), "bad_field", "this robot has 8 joints"),
        ("q", np.full(8, np.nan), "tick_error", "must be finite"),
        ("dt", math.nan, "tick_error", "dt must be a finite number"),
        ("dt", math.inf, "tick_error", "dt must be a finite number"),
        ("dt", -1.0, "tick_error", "dt"),
        ("xdot_d", np.full(6, 1e9), "tick_error", "at most 1000"),
        ("target", np.eye(3), "bad_field", "with a target is 264 bytes, got 208"),
        ("target", 2 * np.eye(4), "tick_error", "target"),
    ],
)
def test_a_bad_field_is_named_and_typed_as_the_library_types_it(
    bare, nozzle, field, value, code, message
):
    reply = answer(bare, step_frame(nozzle, **{field: value}))
    assert reply["ok"] is False and reply["id"] == 7
    assert reply["error"]["code"] == code and reply["error"]["type"] == "InputError"
    assert message in reply["error"]["message"] and "\n" not in reply["error"]["message"]


def test_a_tick_that_raises_becomes_an_error_reply(bare, nozzle, monkeypatch, capsys):
    session = bare.sessions[b"peer"]
    monkeypatch.setattr(session.solver, "step", lambda *a: 1 / 0)
    reply = answer(bare, step_frame(nozzle))
    assert reply["error"]["code"] == "internal" and reply["error"]["type"] == "ZeroDivisionError"
    assert "service.py" in reply["error"]["message"]
    assert "request failed" in capsys.readouterr().err
    monkeypatch.undo()
    assert answer(bare, step_frame(nozzle))["ok"] is True


def test_a_result_that_a_reply_cannot_hold_becomes_an_internal_error(bare, nozzle, monkeypatch):
    """A result whose active rows, multipliers and names differ in number (a solver's bug)
    is refused by the reply's writer, never sent as bytes that a client would misread."""
    session = bare.sessions[b"peer"]
    real = session.solver.step

    def odd(*args):
        result = real(*args)
        result.active_names = (*result.active_names, "extra")
        return result

    monkeypatch.setattr(session.solver, "step", odd)
    reply = answer(bare, step_frame(nozzle))
    assert reply["error"]["code"] == "internal" and "names" in reply["error"]["message"]
    monkeypatch.undo()
    assert answer(bare, step_frame(nozzle))["ok"] is True


@pytest.mark.parametrize(
    "ids",
    [
        [999, -5],
        [10**6],
        [2**63],
        [2**64 - 1],
        [-(2**63)],
        [0],
        [True],
        [1.5],
        [[1]],
        "x",
        None,
        np.array([1, 10**6], "<i8").tobytes(),
        b"\0" * 12,
        {"dtype": "<i8", "shape": [1], "data": b"\0" * 8},
        list(range(1, 5000)),
    ],
)
def test_reset_refuses_every_bad_id_cleanly_and_leaves_the_session_as_it_was(
    working_set_server, ids
):
    server = working_set_server
    good = answer(server, request("reset", {"working_set": [2, 33]}))
    assert good["result"] == {"working_set": [2, 33]}
    solver = server.sessions[b"peer"].solver
    before = solver.working_set
    reply = answer(server, request("reset", {"working_set": ids}, ident=9))
    assert reply["ok"] is False and reply["id"] == 9
    assert reply["error"]["code"] in ("bad_field", "tick_error")
    assert reply["error"]["type"] == "InputError"
    message = reply["error"]["message"]
    assert "working_set" in message and "\n" not in message and len(message) <= 240
    assert solver.working_set == before


@pytest.fixture(scope="module")
def working_set_server(nozzle, tmp_path_factory):
    address = f"ipc://{tmp_path_factory.mktemp('ws') / 'ik.ipc'}"
    server = server_of(nozzle, "working-set", address)
    answer(server, request("open"))
    yield server
    server.close()


def test_a_step_frame_and_its_reply_are_laid_out_as_documented(nozzle, tmp_path):
    """A step frame packed by hand and its reply read by hand, byte offsets as
    docs/service.md gives them (as a C++ client would), against the in-process tick."""
    import struct

    server = server_of(nozzle, "qp", f"ipc://{tmp_path / 'ik.ipc'}")
    try:
        answer(server, request("open"))
        q = np.array(nozzle.config.start.seed)
        xdot_d, target = nozzle.reference(0.0)
        frame = struct.pack("<BBHIQ", 1, 4, 1, 8, 2**64 - 1)
        frame += struct.pack("<8d6dd16d", *q, *xdot_d, nozzle.dt, *target.ravel())
        reply = server.handle(b"peer", frame)
        here = make_solver(nozzle, "qp").step(q, xdot_d, nozzle.dt, target)
    finally:
        server.close()
    kind, version, status, n, ident, a, k, t, m = struct.unpack_from("<BBHIQIIII", reply)
    assert (kind, version, n, ident, t, m) == (2, 4, 8, 2**64 - 1, 6, 7)
    assert [s.value for s in wire.STATUSES][status] == here.status
    floats = struct.unpack_from(f"<{n + a + k + t + 1 + m}d", reply, 32)
    ints = struct.unpack_from(f"<{a + k}q", reply, 32 + 8 * len(floats))
    names = reply[32 + 8 * (len(floats) + len(ints)) :].split(b"\0")
    assert floats[:n] == tuple(here.qdot) and floats[n : n + a] == tuple(here.multipliers)
    assert floats[n + a : n + a + k] == tuple(here.duals)
    assert floats[n + a + k : n + a + k + t] == tuple(here.task_duals)
    assert floats[n + a + k + t] == here.task_residual
    assert all(0 < s < 1 for s in floats[-m:])  # the timings (s), in wire.TIMINGS order
    assert ints[:a] == tuple(here.active) and ints[a:] == tuple(here.problem.rows.ids)
    assert a == len(here.active) > 0 and names == [*map(str.encode, here.active_names), b""]


def test_info_and_fk_give_what_a_remote_client_needs_to_build_targets(nozzle, address):
    local = make_solver(nozzle, "qp")
    with serving(nozzle, address) as server, Client(address, timeout=5) as client:
        info = client.server
        assert np.array_equal(info["home"], nozzle.scene.home(8))
        assert np.array_equal(info["base_pose"], local.robot.base_pose)
        limits = info["limits"]
        assert np.array_equal(limits["lower"], local.robot.limits.lower)
        assert np.array_equal(limits["upper"], local.robot.limits.upper)
        assert np.array_equal(limits["velocity"], local.velocity)
        assert np.array_equal(limits["recovery_band"], local.band)
        assert set(info["frames"]) == set(nozzle.scene.frames) >= {"world", "nozzle"}
        for name, pose in info["frames"].items():
            assert np.array_equal(pose, nozzle.scene.frame(name))
        q = info["home"]
        assert np.array_equal(client.fk(q), local.fk(q))
        assert server.sessions == {}  # info and fk open no session
        target = client.fk(q)
        target[:3, 3] += [0.0, 0.0, 0.001]  # 1 mm up, in the world frame
        remote, here = (
            client.step(q, np.zeros(6), info["dt"], target),
            local.step(q, np.zeros(6), info["dt"], target),
        )
        assert remote.status == here.status == "solved"
        assert np.array_equal(remote.qdot, here.qdot)
        assert np.array_equal(remote.row_ids, here.problem.rows.ids)


@pytest.mark.parametrize("method", ["qp", "working-set"])
def test_q_outside_its_limits_is_the_same_in_process_and_through_the_service(
    nozzle, address, method
):
    """Each joint past each limit by half its recovery band: the same status (recovering
    where the tick can move back) and qdot bit for bit; past the band: the same InputError
    naming the joint."""
    local = make_solver(nozzle, method)
    lower, upper, band = local.robot.limits.lower, local.robot.limits.upper, local.band
    seed = np.array(nozzle.config.start.seed)
    xdot_d, _ = nozzle.reference(0.0)
    statuses = set()
    with serving(nozzle, address, method), Client(address, timeout=5) as client:
        for k in range(8):
            for limit, side in ((lower, -1.0), (upper, 1.0)):
                q = seed.copy()
                q[k] = limit[k] + side * 0.5 * band[k]
                client.reset()
                local.reset()
                remote, here = client.step(q, xdot_d, nozzle.dt), local.step(q, xdot_d, nozzle.dt)
                assert remote.status == here.status and np.array_equal(remote.qdot, here.qdot)
                statuses.add(str(here.status))
                q[k] = limit[k] + side * 1.5 * band[k]
                with pytest.raises(InputError) as there:
                    client.step(q, xdot_d, nozzle.dt)
                with pytest.raises(InputError) as inside:
                    local.step(q, xdot_d, nozzle.dt)
                assert str(there.value) == str(inside.value)
                assert local.robot.joint_names[k] in str(inside.value)
    if method == "qp":
        assert "recovering" in statuses


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("method", ["qp", "working-set"])
def test_a_huge_q_through_the_service_leaves_the_session_as_it_was(nozzle, address, method):
    """The issue's case through the service: a step and a distances request at q = 1e155
    (a sensor glitch) are refused, and the session's next ticks are a fresh solver's bit
    for bit, the obstacle rows there (before, the session lost them for good)."""
    local = make_solver(nozzle, method)
    seed = np.array(nozzle.config.start.seed)
    glitch = seed.copy()
    glitch[0] = 1e155
    with serving(nozzle, address, method), Client(address, timeout=5) as client:
        client.step(seed, np.zeros(6), nozzle.dt)  # the session ticks, then the glitch
        local.step(seed, np.zeros(6), nozzle.dt)
        for bad in (
            lambda: client.step(glitch, np.zeros(6), nozzle.dt),
            lambda: client.distances(glitch),
        ):
            with pytest.raises(InputError, match="platform = 1e\\+155 m"):
                bad()
        q, seen = seed.copy(), set()
        for _ in range(200):
            remote, here = (
                client.step(q, np.zeros(6), nozzle.dt),
                local.step(q, np.zeros(6), nozzle.dt),
            )
            assert remote.status == here.status and np.array_equal(remote.qdot, here.qdot)
            assert remote.active_names == here.active_names
            seen |= set(here.active_names)
            q = q + nozzle.dt * here.qdot
        assert seen & set(client.server["distance_pairs"])  # obstacle rows held, there


# -- over the socket ---------------------------------------------------------------------------


def test_client_step_equals_the_in_process_step_bit_for_bit(nozzle, address):
    local = make_solver(nozzle, "qp")
    q = np.array(nozzle.config.start.seed)
    with serving(nozzle, address), Client(address, timeout=5) as client:
        info = client.server
        assert info["method"] == "qp" and info["backend"] == "daqp"
        assert info["protocol"] == wire.VERSION == 4
        assert info["statuses"] == [s.value for s in wire.STATUSES]
        assert info["timings"] == list(wire.TIMINGS)
        assert info["robot"]["joints"] == list(local.robot.joint_names)
        assert np.array_equal(info["limits"]["lower"], local.robot.limits.lower)
        assert info["rows"][:2] == ["joint1/min", "joint1/max"] and info["first_distance_id"] == 33
        assert local.row_name(33) == info["distance_pairs"][0]  # after 16 joint, 16 velocity rows
        assert info["distance_pairs"] == list(local.engine.names)
        for k in range(40):
            xdot_d, target = nozzle.reference(k * nozzle.dt)
            remote, here = (
                client.step(q, xdot_d, nozzle.dt, target),
                local.step(q, xdot_d, nozzle.dt, target),
            )
            assert np.array_equal(remote.qdot, here.qdot)
            assert remote.active.tolist() == here.active.tolist()
            assert remote.active_names == here.active_names and remote.status == here.status
            assert np.array_equal(remote.multipliers, here.multipliers)
            assert np.array_equal(remote.duals, here.duals) and remote.problem is None
            assert remote.task_residual == here.task_residual
            assert {"kinematics", "distances", "solve", "total"} <= set(remote.timings)
            q = q + nozzle.dt * here.qdot
        clearance, report = client.distances(q), local.distances(q)
        assert (clearance.pair, clearance.minimum) == report.minimum()
        assert np.array_equal(clearance.distance, report.distance)
        assert clearance.per_part == report.per_part(nozzle.scene.part_names)
        with pytest.raises(InputError, match=r"q must have shape \(8,\)"):  # before sending
            client.step(q[:5], np.zeros(6), nozzle.dt)
        assert client.step(q, np.zeros(6), nozzle.dt).status  # still serving


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_each_connection_has_its_own_working_set(nozzle, address):
    """Two clients drive the working-set method along the path from different starts,
    interleaved; each follows, bit for bit, its own in-process run."""
    qp, ws = make_solver(nozzle, "qp"), make_solver(nozzle, "working-set")
    start = optimal_start(nozzle, qp, ws)
    starts = {"a": (start.q, start.working_set), "b": (np.array(nozzle.config.start.seed), ())}
    with serving(nozzle, address, "working-set") as server:
        clients = {name: Client(address, timeout=5) for name in starts}
        local = {name: make_solver(nozzle, "working-set") for name in starts}
        q = {}
        for name, (q0, w0) in starts.items():
            clients[name].reset(w0)
            local[name].reset(w0)
            q[name] = q0.copy()
        for k in range(60):
            xdot_d, target = nozzle.reference(k * nozzle.dt)
            for name in starts:
                remote = clients[name].step(q[name], xdot_d, nozzle.dt, target)
                here = local[name].step(q[name], xdot_d, nozzle.dt, target)
                assert np.array_equal(remote.qdot, here.qdot), (name, k)
                q[name] = q[name] + nozzle.dt * here.qdot
        assert len(server.sessions) == 2
        sets = {s.solver.working_set for s in server.sessions.values()}
        assert sets == {local["a"].working_set, local["b"].working_set}
        for client in clients.values():
            client.close()


# -- binding -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("address", "options", "message"),
    [
        ("tcp://0.0.0.0:5601", {}, "not a loopback address"),
        ("tcp://*:5601", {}, "not a loopback address"),
        ("tcp://192.168.1.5:5601", {}, "not a loopback address"),
        ("tcp://127.0.0.1:5601", {"allow_remote": True}, "--allow-remote needs CURVE keys"),
        ("tcp://127.0.0.1", {}, "needs a host and a port"),
        ("udp://127.0.0.1:5601", {}, "must be ipc://PATH or tcp://HOST:PORT"),
    ],
)
def test_binding_is_loopback_only_unless_remote_with_keys(nozzle, address, options, message):
    with pytest.raises(ServiceError, match=message):
        server_of(nozzle, "qp", address, **options)


@pytest.mark.parametrize("rate", [0.0, -1.0, math.nan, math.inf, "1000", True])
def test_a_server_of_a_rate_that_is_no_rate_is_refused_before_it_binds(nozzle, address, rate):
    with pytest.raises(InputError, match="rate_hz must be"):
        server_of(nozzle, "qp", address, rate_hz=rate)
    assert not Path(address[6:]).exists()


@pytest.mark.parametrize("kind", ["ipc", "tcp"])
def test_a_second_server_on_the_same_address_is_refused(nozzle, tmp_path, kind):
    address = f"ipc://{tmp_path / 'one.ipc'}" if kind == "ipc" else "tcp://127.0.0.1:5602"
    with serving(nozzle, address):
        with pytest.raises(ServiceError, match="is in use"):
            server_of(nozzle, "qp", address)
        with Client(address, timeout=5) as client:  # the refused one left the first alone
            assert client.info()["requests"] == 1


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_curve_lets_in_the_key_holder_only(nozzle, tmp_path):
    keys = tmp_path / "keys"
    written = keygen(keys)
    assert {p.name for p in written} >= {"server.key", "server.key_secret", "client.key"}
    assert (keys / "server.key_secret").stat().st_mode & 0o077 == 0
    with pytest.raises(ServiceError, match="never overwritten"):
        keygen(keys)
    address = "tcp://127.0.0.1:5603"
    with serving(nozzle, address, allow_remote=True, keys=keys):
        with Client(address, timeout=5, keys=keys) as trusted:
            assert trusted.info()["method"] == "qp"
        with Client(address, timeout=0.5) as stranger, pytest.raises(ServiceError):
            stranger.info()


# -- the command line --------------------------------------------------------------------------


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize(("sent", "name"), [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_serve_stops_cleanly_on_a_signal_with_one_line(address, sent, name):
    process = serve_process(NOZZLE, address)
    with Client(address, timeout=5) as client:
        client.info()
    process.send_signal(sent)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 0, err
    assert (
        out.strip()
        .splitlines()[-1]
        .startswith(f"dampath serve: stopped by {name} after 1 requests")
    )
    assert not Path(address[6:]).exists()


def test_serve_refuses_a_remote_address_in_one_line(capsys):
    code = main(["serve", str(NOZZLE), "--bind", "tcp://0.0.0.0:5604"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "not a loopback address" in err


# -- faults ------------------------------------------------------------------------------------


def _send_and_die(address: str, payload: bytes) -> None:
    sock = zmq.Context.instance().socket(zmq.DEALER)
    sock.connect(address)
    sock.send_multipart([b"", payload])
    time.sleep(0.05)
    os.kill(os.getpid(), signal.SIGKILL)  # before the reply comes


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_client_killed_mid_request_does_not_block_the_others(nozzle, address):
    with serving(nozzle, address) as server, Client(address, timeout=5) as other:
        other.info()
        payload = step_frame(nozzle)
        context = multiprocessing.get_context("spawn")
        for _ in range(3):
            victim = context.Process(target=_send_and_die, args=(address, payload))
            victim.start()
            victim.join(20)
            assert victim.exitcode == -signal.SIGKILL
            assert other.step(np.array(nozzle.config.start.seed), np.zeros(6), nozzle.dt).status
        assert server.requests >= 7 and other.discarded == 0


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_client_retrying_through_a_server_restart_gets_through(address):
    client = Client(address, timeout=2)
    process = serve_process(NOZZLE, address)
    assert client.info()["method"] == "qp"
    process.send_signal(signal.SIGTERM)
    process.communicate(timeout=120)
    with pytest.raises(ServiceError):
        client.info()
    process = serve_process(NOZZLE, address)
    try:
        deadline = time.monotonic() + 60  # the controller's retry loop, on a loaded machine
        while True:
            try:
                assert client.info()["requests"] == 1  # a new server, a new session
                break
            except ServiceError:
                if time.monotonic() > deadline:
                    pytest.fail("no answer within 60 s of the restart")
                time.sleep(0.05)  # then ask again (each call waits its own timeout too)
    finally:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=120)
        client.close()


# -- simulate --via ----------------------------------------------------------------------------


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("method", ["qp", "working-set"])
def test_simulate_via_the_service_gives_the_in_process_trajectory_bit_for_bit(
    tmp_path, method, address
):
    config = Path(scenario_copy(tmp_path, rate_hz=50))
    here, there = tmp_path / "here", tmp_path / "there"
    common = ["--method", method, "--quiet", "--no-figures"]
    main(["simulate", str(config), "--out", str(here), *common])
    process = serve_process(config, address, "--method", method)
    try:
        main(["simulate", str(config), "--out", str(there), "--via", address, *common])
    finally:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=120)
    a, b = np.load(here / "trajectory.npz"), np.load(there / "trajectory.npz")
    key = method.replace("-", "_")
    assert a[f"{key}_q"].shape == (401, 8)
    for name in ("q", "qdot", "position_error", "clearance"):
        assert np.array_equal(a[f"{key}_{name}"], b[f"{key}_{name}"]), name
    transitions = [
        json.loads((d / "summary.json").read_text())["working_set_transitions"]
        for d in (here, there)
    ]
    assert transitions[0] == transitions[1]


def test_simulate_via_refuses_another_scene_or_method(tmp_path, address, capsys):
    config = Path(scenario_copy(tmp_path, rate_hz=50))
    scene = yaml.safe_load((tmp_path / "channel_head.yaml").read_text())
    scene["geometry"]["bowl"]["inner_radius"] = 1.7
    (tmp_path / "channel_head.yaml").write_text(yaml.safe_dump(scene))
    out = ["--out", str(tmp_path / "o")]
    with serving(Scenario.from_yaml(NOZZLE), address):
        code = main(["simulate", str(config), "--via", address, *out])
        assert code == 2 and "serves another robot, scene or IK settings" in capsys.readouterr().err
        code = main(["simulate", str(NOZZLE), "--via", address, "--method", "both", *out])
        assert code == 2 and "runs qp only" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# -- the load test -----------------------------------------------------------------------------


@pytest.mark.slow
def test_load_four_clients_100000_ticks_none_lost_none_twice(tmp_path):
    """benchmarks/bench_service.load, as make bench runs it: every reply its request's,
    once, and the server's count of requests the clients' count."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench_service import load

    result = load(CONFIGS / "free_space.yaml", tmp_path, clients=4, ticks=25_000)
    assert result["ticks"] == 100_000 and result["answered"] == 100_000
    assert result["late_replies"] == 0 and result["served"] == result["expected_served"]
    print(f"\nload: {result}")


@pytest.mark.slow
def test_the_latency_benchmark_runs_and_reports_its_ratio(tmp_path):
    """benchmarks/bench_service.overhead on a few ticks (nothing timed is asserted)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench_service import TARGET, overhead

    rows = overhead(20, tmp_path)
    assert [(r["transport"], r["server"]) for r in rows] == [
        ("ipc", "blocking"),
        ("ipc", "spin 2 ms"),
        ("tcp", "blocking"),
        ("tcp", "spin 2 ms"),
    ]
    for row in rows:
        assert set(row["ratio"]) == {"median", "p95", "p99"} and row["ratio"]["median"] > 0
        assert row["bytes"]["request"] == 16 + 8 * (8 + 7 + 16)  # a step frame with a target
        assert row["bytes"]["reply"] > 500
    assert TARGET == 1.5


def test_req_and_single_frame_dealer_clients_are_answered_in_their_envelope(nozzle, address):
    context = zmq.Context.instance()
    with serving(nozzle, address):
        req = context.socket(zmq.REQ)
        req.connect(address)
        req.send(request("info", ident=11))
        assert req.poll(5000) and msgpack.unpackb(req.recv())["id"] == 11
        bare = context.socket(zmq.DEALER)
        bare.connect(address)
        bare.send(request("info", ident=12))  # no empty frame: the reply comes alone
        assert bare.poll(5000)
        frames = bare.recv_multipart()
        assert len(frames) == 1 and msgpack.unpackb(frames[0])["result"]["protocol"] == wire.VERSION
        bare.send_multipart([b"", b"extra", request("info", ident=13)])
        assert bare.poll(5000)
        reply = msgpack.unpackb(bare.recv_multipart()[-1])
        assert reply["ok"] is False and reply["error"]["code"] == "malformed"
        req.close(0)
        bare.close(0)
